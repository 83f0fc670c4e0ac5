// Output files are written to a temporary file in the target folder and renamed into place on success, so a
// failed run never leaves a partial output behind (README "Exit status").
#pragma once

#include <cstdio>
#include <string>

namespace sieve {

// A file written under a temporary name beside its target and renamed onto it on commit(): readers never
// see it half written, and a failed run leaves nothing behind.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path);  // throws InputError when the folder cannot be written
  ~AtomicFile();                          // removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::FILE* stream() { return file_; }  // the temporary file, for writers that take a FILE*
  // Throws InputError naming the target when the disk refuses the bytes.
  void write(const void* data, std::size_t bytes);
  void write(const std::string& text) { write(text.data(), text.size()); }
  // Flushes, closes and renames onto the target path.
  void commit();
  const std::string& path() const { return path_; }

 private:
  std::string path_, tempPath_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Writes `bytes` to `path` through an AtomicFile: the file appears whole or not at all.
void writeWholeFile(const std::string& path, const std::string& bytes);
// Reads a whole file into memory; throws InputError naming the file for a missing file, a folder, or a read
// failure.
std::string readWholeFile(const std::string& path);
// Size in bytes of a regular file; throws InputError as above.
std::size_t regularFileSize(const std::string& path);

}  // namespace sieve

#include "atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "errors.h"
#include "memory_limit.h"

namespace sieve {

namespace fs = std::filesystem;

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  fs::path target(path_);
  fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(path_, "output folder does not exist");
  if (fs::is_directory(target, ec)) throw InputError(path_, "output path is a folder");
  std::string pattern = (folder / ("." + target.filename().string() + ".tmpXXXXXX")).string();
  int fd = ::mkstemp(pattern.data());
  if (fd < 0) throw InputError(path_, std::string("cannot create output file: ") + std::strerror(errno));
  tempPath_ = pattern;
  file_ = ::fdopen(fd, "wb");
  if (!file_) {
    ::close(fd);
    ::unlink(tempPath_.c_str());
    throw InputError(path_, "cannot open output file");
  }
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_ && !tempPath_.empty()) ::unlink(tempPath_.c_str());
}

void AtomicFile::write(const void* data, std::size_t bytes) {
  if (bytes == 0) return;
  if (std::fwrite(data, 1, bytes, file_) != bytes)
    throw InputError(path_, std::string("write failed: ") + std::strerror(errno));
}

void AtomicFile::commit() {
  if (std::fflush(file_) != 0 || std::fclose(file_) != 0) {
    file_ = nullptr;
    throw InputError(path_, std::string("write failed: ") + std::strerror(errno));
  }
  file_ = nullptr;
  // mkstemp creates 0600; outputs get the usual 0666 & ~umask.
  mode_t mask = ::umask(0);
  ::umask(mask);
  ::chmod(tempPath_.c_str(), 0666 & ~mask);
  if (std::rename(tempPath_.c_str(), path_.c_str()) != 0)
    throw InputError(path_, std::string("cannot rename into place: ") + std::strerror(errno));
  committed_ = true;
}

std::size_t regularFileSize(const std::string& path) {
  std::error_code ec;
  auto status = fs::status(path, ec);
  if (ec || !fs::exists(status)) throw InputError(path, "no such file");
  if (fs::is_directory(status)) throw InputError(path, "is a folder, not a file");
  auto size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot read file size: " + ec.message());
  return static_cast<std::size_t>(size);
}

void writeWholeFile(const std::string& path, const std::string& bytes) {
  AtomicFile file(path);
  file.write(bytes);
  file.commit();
}

std::string readWholeFile(const std::string& path) {
  std::size_t size = regularFileSize(path);
  // The file's bytes and what a reader decodes from them: a binary cloud's points take about as much again
  // (KITTI: 16 bytes a point in the file, 24 decoded), an ASCII one's less.
  constexpr std::size_t kSmall = 1 << 20;
  if (size > kSmall) reserveMemory(3 * std::uint64_t(size), path, "reading it");
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) throw InputError(path, std::string("cannot open: ") + std::strerror(errno));
  std::string data(size, '\0');
  std::size_t got = size ? std::fread(data.data(), 1, size, f) : 0;
  std::fclose(f);
  if (got != size) throw InputError(path, "read failed");
  return data;
}

}  // namespace sieve

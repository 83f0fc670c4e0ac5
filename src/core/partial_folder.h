// An output folder built as TARGET.partial/ and renamed to TARGET once every file in it is complete, so a
// folder named TARGET is always whole and a failed run leaves nothing behind (README "Exit status").
#pragma once

#include <string>

namespace sieve {

// TARGET.partial ("out/" names the folder out).
std::string partialFolderPath(const std::string& target);

class PartialFolder {
 public:
  // Creates TARGET.partial/ (removing a stale one, all but its subfolder `keep` when one is named: sieve
  // map's checkpoint); throws InputError when it cannot.
  explicit PartialFolder(const std::string& target, const std::string& keep = "");
  ~PartialFolder();  // removes TARGET.partial/ unless commit() succeeded
  PartialFolder(const PartialFolder&) = delete;
  PartialFolder& operator=(const PartialFolder&) = delete;

  const std::string& path() const { return partial_; }  // where to write
  const std::string& target() const { return target_; }
  // Renames the folder into place; an existing TARGET (the caller decided it may go) is replaced by two
  // renames (TARGET -> TARGET.old, the new one -> TARGET) and then removed.
  void commit();

 private:
  std::string target_, partial_;
  bool committed_ = false;
};

}  // namespace sieve

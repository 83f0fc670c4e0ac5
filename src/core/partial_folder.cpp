#include "partial_folder.h"

#include <filesystem>
#include <vector>

#include "errors.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

std::string folderTarget(const std::string& target) {
  fs::path t(target);
  if (t.filename().empty()) t = t.parent_path();  // "out/" names the folder out
  return t.string();
}

}  // namespace

std::string partialFolderPath(const std::string& target) {
  return folderTarget(target) + ".partial";
}

PartialFolder::PartialFolder(const std::string& target, const std::string& keep) {
  target_ = folderTarget(target);
  partial_ = partialFolderPath(target);
  std::error_code ec;
  if (keep.empty() || !fs::is_directory(partial_, ec)) {
    fs::remove_all(partial_, ec);
  } else {
    std::vector<fs::path> stale;
    for (const auto& entry : fs::directory_iterator(partial_, ec))
      if (entry.path().filename() != keep) stale.push_back(entry.path());
    for (const auto& path : stale) fs::remove_all(path, ec);
  }
  ec.clear();
  fs::create_directories(partial_, ec);
  if (ec || !fs::is_directory(partial_)) throw InputError(partial_, "cannot create the output folder");
}

PartialFolder::~PartialFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(partial_, ec);
}

void PartialFolder::commit() {
  std::error_code ec;
  const std::string old = target_ + ".old";
  fs::remove_all(old, ec);
  if (fs::exists(target_, ec)) fs::rename(target_, old, ec);
  ec.clear();
  fs::rename(partial_, target_, ec);
  if (ec) throw InputError(target_, "cannot rename " + partial_ + " into place: " + ec.message());
  committed_ = true;
  fs::remove_all(old, ec);
}

}  // namespace sieve

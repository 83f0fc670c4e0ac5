#include "partial_folder.h"

#include <filesystem>

#include "errors.h"

namespace sieve {

namespace fs = std::filesystem;

PartialFolder::PartialFolder(const std::string& target) {
  fs::path t(target);
  if (t.filename().empty()) t = t.parent_path();  // "out/" names the folder out
  target_ = t.string();
  partial_ = target_ + ".partial";
  std::error_code ec;
  fs::remove_all(partial_, ec);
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

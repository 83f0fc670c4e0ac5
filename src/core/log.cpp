#include "log.h"

#include <unistd.h>
#include <cstdio>

namespace sieve {

namespace {
Verbosity gVerbosity = Verbosity::Normal;
}

void setVerbosity(Verbosity level) {
  gVerbosity = level;
}
Verbosity verbosity() {
  return gVerbosity;
}

void logWarning(const std::string& message) {
  if (gVerbosity >= Verbosity::Normal) std::fprintf(stderr, "warning: %s\n", message.c_str());
}
void logInfo(const std::string& message) {
  if (gVerbosity >= Verbosity::Normal) std::fprintf(stderr, "%s\n", message.c_str());
}
void logDebug(const std::string& message) {
  if (gVerbosity >= Verbosity::Verbose) std::fprintf(stderr, "%s\n", message.c_str());
}

Progress::Progress(std::string label, std::size_t total)
    : label_(std::move(label)),
      total_(total),
      start_(Clock::now()),
      lastPrint_(start_),
      terminal_(::isatty(2) == 1) {}

Progress::~Progress() {
  finish();
}

void Progress::update(std::size_t done) {
  if (gVerbosity == Verbosity::Quiet || finished_) return;
  auto now = Clock::now();
  double elapsed = std::chrono::duration<double>(now - start_).count();
  if (elapsed < 2.0) return;
  double sinceLast = std::chrono::duration<double>(now - lastPrint_).count();
  double fraction = total_ ? double(done) / double(total_) : 0.0;
  if (terminal_) {
    if (shown_ && sinceLast < 0.1) return;
    constexpr int kWidth = 30;
    int filled = int(fraction * kWidth + 0.5);
    std::string bar(std::size_t(filled), '#');
    bar.resize(kWidth, '.');
    double eta = fraction > 0 ? elapsed * (1 - fraction) / fraction : 0;
    std::fprintf(stderr, "\r%s [%s] %3.0f%% %zu/%zu  %.0fs left ", label_.c_str(), bar.c_str(),
                 fraction * 100, done, total_, eta);
  } else {
    if (shown_ && sinceLast < 5.0) return;
    std::fprintf(stderr, "%s: %zu/%zu (%.0f%%) after %.1fs\n", label_.c_str(), done, total_, fraction * 100,
                 elapsed);
  }
  std::fflush(stderr);
  shown_ = true;
  lastPrint_ = now;
}

void Progress::finish() {
  if (finished_) return;
  finished_ = true;
  if (shown_ && terminal_) std::fprintf(stderr, "\n");
}

}  // namespace sieve

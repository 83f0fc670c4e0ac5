// Messages on stderr, filtered by the -q / -v level the CLI sets; progress for long work.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace sieve {

enum class Verbosity { Quiet = 0, Normal = 1, Verbose = 2 };

// The process-wide level, set once by the CLI before any work starts.
void setVerbosity(Verbosity level);
Verbosity verbosity();

void logWarning(const std::string& message);  // "warning: ..." unless quiet
void logInfo(const std::string& message);     // normal and verbose
void logDebug(const std::string& message);    // verbose only

// Progress over `total` units. Silent for the first ~2 s so short work prints nothing; then a bar redrawn in
// place when stderr is a terminal, or a plain line every few seconds otherwise.
class Progress {
 public:
  Progress(std::string label, std::size_t total);
  ~Progress();
  void update(std::size_t done);
  void finish();

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  std::size_t total_;
  Clock::time_point start_, lastPrint_;
  bool terminal_, shown_ = false, finished_ = false;
};

}  // namespace sieve

// Stage timings for `--timing` (README, global options): one JSON object, the last line of stderr.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace sieve {

// What a command spent its time on (timings.json, and --timing's last line of stderr).
struct RunTiming {
  std::string command;                                 // the subcommand's path (map, evaluate ground, ...)
  std::vector<std::pair<std::string, double>> stages;  // seconds, in the order first seen
  std::size_t points = 0;                              // points processed
  std::vector<double> frameMilliseconds;               // per-frame work; empty otherwise
  double totalSeconds = 0;                             // wall clock of the whole run

  void addStage(const std::string& stage, double seconds);  // accumulates repeated stages
  std::string toJson() const;                               // one line of JSON
};

// Adds the time between construction and destruction to one stage.
class ScopedStage {
 public:
  ScopedStage(RunTiming& timing, std::string stage)
      : timing_(timing), stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}
  ~ScopedStage() {
    timing_.addStage(stage_,
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count());
  }

 private:
  RunTiming& timing_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

// text as a JSON string's contents: quotes, backslashes and control characters escaped.
std::string jsonEscape(const std::string& text);

}  // namespace sieve

// Stage timings for `--timing` (README, global options): one JSON object, the last line of stderr.
#pragma once

#include <chrono>
#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace sieve {

struct RunTiming {
  std::string command;
  std::vector<std::pair<std::string, double>> stages;  // seconds, in the order first seen
  std::size_t points = 0;
  std::vector<double> frameMilliseconds;  // per-frame work; empty otherwise
  double totalSeconds = 0;

  void addStage(const std::string& stage, double seconds);  // accumulates repeated stages
  std::string toJson() const;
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

std::string jsonEscape(const std::string& text);

}  // namespace sieve

#include "timing.h"

#include <algorithm>
#include <cstdio>

namespace sieve {

void RunTiming::addStage(const std::string& stage, double seconds) {
  for (auto& entry : stages)
    if (entry.first == stage) {
      entry.second += seconds;
      return;
    }
  stages.emplace_back(stage, seconds);
}

std::string jsonEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '"':
        out += "\\\"";
        break;
      case '\\':
        out += "\\\\";
        break;
      case '\n':
        out += "\\n";
        break;
      case '\t':
        out += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string RunTiming::toJson() const {
  char buf[64];
  std::string json = "{\"command\": \"" + jsonEscape(command) + "\", \"stages\": {";
  for (std::size_t i = 0; i < stages.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.6f", stages[i].second);
    json += (i ? ", \"" : "\"") + jsonEscape(stages[i].first) + "\": " + buf;
  }
  std::snprintf(buf, sizeof buf, "%.6f", totalSeconds);
  json += std::string("}, \"total_s\": ") + buf + ", \"points\": " + std::to_string(points);
  if (!frameMilliseconds.empty()) {
    std::vector<double> sorted = frameMilliseconds;
    std::sort(sorted.begin(), sorted.end());
    std::size_t n = sorted.size();
    double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
    std::snprintf(buf, sizeof buf, "%.4f", median);
    json += ", \"frames\": " + std::to_string(n) + ", \"median_ms_per_frame\": " + buf;
  }
  return json + "}";
}

}  // namespace sieve

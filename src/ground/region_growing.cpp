// Stage 2 of [A]: region growing from seeds. The ground is seen around the sensor, so the seeds are the
// longest run of consecutive points on the lowest ring with returns whose gradient is below the threshold
// (and, ours, the other long flat runs of that ring at its height: see seed-height-tolerance); the region
// grows over the graph's edges to points below the threshold, with an explicit stack ([A] notes recursion
// overflows on full scans).
#include <cmath>

#include "range_ground.h"

namespace sieve {

void RangeGroundSegmenter::growRegion(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  ground_.assign(n, 0);
  groundSumsBuilt_ = false;
  const int columns = image_.columns;
  // The lowest ring where at least a tenth of the columns hold a flat point (ring 0 may be mostly self-hits).
  int seedRing = -1;
  for (int ring = 0; ring < image_.rings && seedRing < 0; ++ring) {
    int flat = 0;
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = image_.cellPoint[std::size_t(ring) * columns + c];
      flat += p >= 0 && flat_[std::size_t(p)];
    }
    if (flat * 10 >= columns) seedRing = ring;
  }
  stats_.seeds = 0;
  if (seedRing < 0) return;
  const std::int32_t* row = &image_.cellPoint[std::size_t(seedRing) * columns];
  auto flatAt = [&](int c) {
    const std::int32_t p = row[((c % columns) + columns) % columns];
    return p >= 0 && flat_[std::size_t(p)];
  };
  // The ring's cyclic runs of flat points (start column, length), one pass; the longest is [A]'s seed run.
  seedRuns_.clear();
  for (int c = 0; c < columns; ++c) {
    if (!flatAt(c) || flatAt(c - 1)) continue;  // runs start after a non-flat column
    int length = 0;
    while (length < columns && flatAt(c + length)) ++length;
    seedRuns_.emplace_back(c, length);
  }
  if (seedRuns_.empty() && flatAt(0)) seedRuns_.emplace_back(0, columns);  // the whole ring is flat
  stack_.clear();
  if (seedRuns_.empty()) return;
  auto seedRun = [&](int start, int length) {
    for (int k = 0; k < length; ++k) {
      const std::int32_t p = row[(start + k) % columns];
      if (ground_[std::size_t(p)]) continue;
      ground_[std::size_t(p)] = 1;
      stack_.push_back(p);
    }
  };
  auto meanHeight = [&](int start, int length) {
    double sum = 0;
    for (int k = 0; k < length; ++k) sum += cloud.points[std::size_t(row[(start + k) % columns])].z;
    return sum / length;
  };
  std::size_t longest = 0;  // the first of equally long runs
  for (std::size_t k = 1; k < seedRuns_.size(); ++k)
    if (seedRuns_[k].second > seedRuns_[longest].second) longest = k;
  seedRun(seedRuns_[longest].first, seedRuns_[longest].second);
  if (params_.seedHeightTolerance > 0) {
    const double longestHeight = meanHeight(seedRuns_[longest].first, seedRuns_[longest].second);
    for (std::size_t k = 0; k < seedRuns_.size(); ++k) {
      const auto [start, length] = seedRuns_[k];
      if (k != longest && length >= params_.seedMinRun &&
          std::abs(meanHeight(start, length) - longestHeight) <= params_.seedHeightTolerance)
        seedRun(start, length);
    }
  }
  stats_.seeds = stack_.size();
  stats_.grown = stack_.size() + growFromStack();
}

std::size_t RangeGroundSegmenter::growFromStack(std::vector<std::int32_t>* grownPoints) {
  std::size_t grown = 0;
  while (!stack_.empty()) {
    const std::int32_t p = stack_.back();
    stack_.pop_back();
    for (int d = 0; d < 4; ++d) {
      const std::int32_t q = image_.neighbourOf(p, Direction(d));
      if (q < 0 || ground_[std::size_t(q)] || !flat_[std::size_t(q)]) continue;
      ground_[std::size_t(q)] = 1;
      stack_.push_back(q);
      if (grownPoints) grownPoints->push_back(q);
      ++grown;
    }
  }
  return grown;
}

}  // namespace sieve

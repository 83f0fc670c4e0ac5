// Stage 4 of [A]: mean height evaluation for sparse far regions. A point whose gradient is below the
// threshold but that is still not ground joins when |z - mean z of the ground points in its window| is below
// mean-height-threshold; the window (its "indirect neighbours") spans window-columns x window-rings cells
// around it. Repeated to a fixed point, at most mean-height-iterations times. Window sums come from a Fenwick
// tree per ring over the columns, built once after region growing and updated as points join or leave.
#include <cmath>

#include "range_ground.h"

namespace sieve {

void RangeGroundSegmenter::buildGroundSums(const PointCloud& cloud) {
  if (groundSumsBuilt_) return;
  groundSumsBuilt_ = true;
  const int rings = image_.rings, columns = image_.columns;
  const std::size_t width = std::size_t(columns) + 1;
  fenwickSum_.assign(std::size_t(rings) * width, 0.0);
  fenwickCount_.assign(std::size_t(rings) * width, 0);
  ringSum_.assign(std::size_t(rings), 0.0);
  ringCount_.assign(std::size_t(rings), 0);
  inSums_.assign(cloud.size(), 0);
  for (int r = 0; r < rings; ++r) {
    double* sum = &fenwickSum_[std::size_t(r) * width];
    std::int32_t* count = &fenwickCount_[std::size_t(r) * width];
    const std::int32_t* row = &image_.cellPoint[std::size_t(r) * std::size_t(columns)];
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = row[c];
      if (p < 0 || !ground_[std::size_t(p)]) continue;
      inSums_[std::size_t(p)] = 1;
      sum[c + 1] += cloud.points[std::size_t(p)].z;
      count[c + 1] += 1;
      ringSum_[std::size_t(r)] += cloud.points[std::size_t(p)].z;
      ++ringCount_[std::size_t(r)];
    }
    // Linear-time Fenwick construction: each node passes its total to its parent.
    for (int i = 1; i <= columns; ++i) {
      const int parent = i + (i & -i);
      if (parent <= columns) {
        sum[parent] += sum[i];
        count[parent] += count[i];
      }
    }
  }
}

void RangeGroundSegmenter::syncGroundSums(const PointCloud& cloud, std::int32_t point) {
  if (!groundSumsBuilt_) return;  // built from ground_ when next needed
  const std::uint8_t now = ground_[std::size_t(point)];
  if (inSums_[std::size_t(point)] == now) return;
  inSums_[std::size_t(point)] = now;
  const int r = image_.pointRing[std::size_t(point)], columns = image_.columns;
  const double z =
      now ? double(cloud.points[std::size_t(point)].z) : -double(cloud.points[std::size_t(point)].z);
  const std::int32_t one = now ? 1 : -1;
  double* sum = &fenwickSum_[std::size_t(r) * (std::size_t(columns) + 1)];
  std::int32_t* count = &fenwickCount_[std::size_t(r) * (std::size_t(columns) + 1)];
  for (int i = image_.pointColumn[std::size_t(point)] + 1; i <= columns; i += i & -i) {
    sum[i] += z;
    count[i] += one;
  }
  ringSum_[std::size_t(r)] += z;
  ringCount_[std::size_t(r)] += one;
}

bool RangeGroundSegmenter::groundMeanAround(int r, int c, double& mean) const {
  const int rings = image_.rings, columns = image_.columns;
  const int halfColumns = std::min(params_.windowColumns / 2, columns / 2 - 1),
            halfRings = params_.windowRings / 2;
  const std::size_t width = std::size_t(columns) + 1;
  const int start = c - halfColumns, end = c + halfColumns + 1;  // columns [start, end), may wrap
  double sum = 0;
  std::int32_t count = 0;
  for (int rr = std::max(0, r - halfRings); rr <= std::min(rings - 1, r + halfRings); ++rr) {
    const double* fs = &fenwickSum_[std::size_t(rr) * width];
    const std::int32_t* fc = &fenwickCount_[std::size_t(rr) * width];
    // Sum over columns [0, upTo).
    auto prefix = [&](int upTo, double& s, std::int32_t& n) {
      s = 0;
      n = 0;
      for (int i = upTo; i > 0; i -= i & -i) {
        s += fs[i];
        n += fc[i];
      }
    };
    double a, b;
    std::int32_t na, nb;
    if (start < 0) {  // [start + columns, columns) and [0, end)
      prefix(start + columns, a, na);
      prefix(end, b, nb);
      sum += ringSum_[std::size_t(rr)] - a + b;
      count += ringCount_[std::size_t(rr)] - na + nb;
    } else if (end > columns) {  // [start, columns) and [0, end - columns)
      prefix(start, a, na);
      prefix(end - columns, b, nb);
      sum += ringSum_[std::size_t(rr)] - a + b;
      count += ringCount_[std::size_t(rr)] - na + nb;
    } else {
      prefix(start, a, na);
      prefix(end, b, nb);
      sum += b - a;
      count += nb - na;
    }
  }
  if (count == 0) return false;
  mean = sum / count;
  return true;
}

void RangeGroundSegmenter::evaluateMeanHeight(const PointCloud& cloud) {
  const int rings = image_.rings, columns = image_.columns;
  std::vector<std::int32_t>& joined = joined_;
  // Candidates: flat points the earlier stages left out.
  candidates_.clear();
  for (int r = 0; r < rings; ++r)
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = image_.cellPoint[std::size_t(r) * columns + c];
      if (p >= 0 && !ground_[std::size_t(p)] && flat_[std::size_t(p)]) candidates_.push_back(p);
    }
  for (int pass = 0; pass < params_.meanHeightIterations; ++pass) {
    buildGroundSums(cloud);
    joined.clear();
    for (const std::int32_t p : candidates_) {
      double mean;
      if (ground_[std::size_t(p)] ||
          !groundMeanAround(image_.pointRing[std::size_t(p)], image_.pointColumn[std::size_t(p)], mean))
        continue;
      if (std::abs(cloud.points[std::size_t(p)].z - mean) < params_.meanHeightThreshold) joined.push_back(p);
    }
    stack_.clear();
    changed_.clear();
    for (std::int32_t p : joined) {
      ground_[std::size_t(p)] = 1;
      stack_.push_back(p);
      changed_.push_back(p);
    }
    stats_.joinedByMeanHeight += joined.size() + growFromStack(&changed_);
    for (std::int32_t p : changed_) syncGroundSums(cloud, p);
    if (joined.empty()) break;
  }
}

}  // namespace sieve

// Stage 4 of [A]: mean height evaluation for sparse far regions. A point whose gradient is below the
// threshold but that is still not ground joins when |z - mean z of the ground points in its window| is below
// mean-height-threshold; the window (its "indirect neighbours") spans window-columns x window-rings cells
// around it. Repeated to a fixed point, at most mean-height-iterations times. Window sums come from a Fenwick
// tree per ring over the columns, built once after region growing and updated as points join or leave.
#include <cmath>

#include "range_ground.h"
#include "range_ground_workspace.h"

namespace sieve {

void RangeGroundSegmenter::buildGroundSums(const PointCloud& cloud) {
  if (w_->groundSumsBuilt) return;
  w_->groundSumsBuilt = true;
  const int rings = w_->image.rings, columns = w_->image.columns;
  const std::size_t width = std::size_t(columns) + 1;
  w_->fenwickSum.assign(std::size_t(rings) * width, 0.0);
  w_->fenwickCount.assign(std::size_t(rings) * width, 0);
  w_->ringSum.assign(std::size_t(rings), 0.0);
  w_->ringCount.assign(std::size_t(rings), 0);
  w_->inSums.assign(cloud.size(), 0);
  for (int r = 0; r < rings; ++r) {
    double* sum = &w_->fenwickSum[std::size_t(r) * width];
    std::int32_t* count = &w_->fenwickCount[std::size_t(r) * width];
    const std::int32_t* row = &w_->image.cellPoint[std::size_t(r) * std::size_t(columns)];
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = row[c];
      if (p < 0 || !w_->ground[std::size_t(p)]) continue;
      w_->inSums[std::size_t(p)] = 1;
      sum[c + 1] += cloud.points[std::size_t(p)].z;
      count[c + 1] += 1;
      w_->ringSum[std::size_t(r)] += cloud.points[std::size_t(p)].z;
      ++w_->ringCount[std::size_t(r)];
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
  if (!w_->groundSumsBuilt) return;  // built from w_->ground when next needed
  const std::uint8_t now = w_->ground[std::size_t(point)];
  if (w_->inSums[std::size_t(point)] == now) return;
  w_->inSums[std::size_t(point)] = now;
  const int r = w_->image.pointRing[std::size_t(point)], columns = w_->image.columns;
  const double z =
      now ? double(cloud.points[std::size_t(point)].z) : -double(cloud.points[std::size_t(point)].z);
  const std::int32_t one = now ? 1 : -1;
  double* sum = &w_->fenwickSum[std::size_t(r) * (std::size_t(columns) + 1)];
  std::int32_t* count = &w_->fenwickCount[std::size_t(r) * (std::size_t(columns) + 1)];
  for (int i = w_->image.pointColumn[std::size_t(point)] + 1; i <= columns; i += i & -i) {
    sum[i] += z;
    count[i] += one;
  }
  w_->ringSum[std::size_t(r)] += z;
  w_->ringCount[std::size_t(r)] += one;
}

bool RangeGroundSegmenter::groundMeanAround(int r, int c, double& mean) const {
  const int rings = w_->image.rings, columns = w_->image.columns;
  const int halfColumns = std::min(params_.windowColumns / 2, columns / 2 - 1),
            halfRings = params_.windowRings / 2;
  const std::size_t width = std::size_t(columns) + 1;
  const int start = c - halfColumns, end = c + halfColumns + 1;  // columns [start, end), may wrap
  double sum = 0;
  std::int32_t count = 0;
  for (int rr = std::max(0, r - halfRings); rr <= std::min(rings - 1, r + halfRings); ++rr) {
    const double* fs = &w_->fenwickSum[std::size_t(rr) * width];
    const std::int32_t* fc = &w_->fenwickCount[std::size_t(rr) * width];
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
      sum += w_->ringSum[std::size_t(rr)] - a + b;
      count += w_->ringCount[std::size_t(rr)] - na + nb;
    } else if (end > columns) {  // [start, columns) and [0, end - columns)
      prefix(start, a, na);
      prefix(end - columns, b, nb);
      sum += w_->ringSum[std::size_t(rr)] - a + b;
      count += w_->ringCount[std::size_t(rr)] - na + nb;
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
  const int rings = w_->image.rings, columns = w_->image.columns;
  std::vector<std::int32_t>& joined = w_->joined;
  // Candidates: flat points the earlier stages left out.
  w_->candidates.clear();
  for (int r = 0; r < rings; ++r)
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = w_->image.cellPoint[std::size_t(r) * columns + c];
      if (p >= 0 && !w_->ground[std::size_t(p)] && w_->flat[std::size_t(p)]) w_->candidates.push_back(p);
    }
  for (int pass = 0; pass < params_.meanHeightIterations; ++pass) {
    buildGroundSums(cloud);
    joined.clear();
    for (const std::int32_t p : w_->candidates) {
      double mean;
      if (w_->ground[std::size_t(p)] ||
          !groundMeanAround(w_->image.pointRing[std::size_t(p)], w_->image.pointColumn[std::size_t(p)], mean))
        continue;
      if (std::abs(cloud.points[std::size_t(p)].z - mean) < params_.meanHeightThreshold) joined.push_back(p);
    }
    w_->stack.clear();
    w_->changed.clear();
    for (std::int32_t p : joined) {
      w_->ground[std::size_t(p)] = 1;
      w_->stack.push_back(p);
      w_->changed.push_back(p);
    }
    stats_.joinedByMeanHeight += joined.size() + growFromStack(&w_->changed);
    for (std::int32_t p : w_->changed) syncGroundSums(cloud, p);
    if (joined.empty()) break;
  }
}

}  // namespace sieve

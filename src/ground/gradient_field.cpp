// Stage 1 of [A]: the gradient field. For each point and each of its 4 directions, |dz| over the horizontal
// distance to the neighbour in that direction; where the next pair along that direction is steeper, the
// larger (so one missing or noisy neighbour does not hide a step). The point's gradient is the maximum over
// the directions with an edge. Neighbours closer than gradient-baseline are stepped over: at 5 m an HDL-32E's
// ring neighbours are 1.5 cm apart, and 1 cm of range noise alone would read as a slope of 0.7.
#include <cmath>
#include <limits>

#include "range_ground.h"

namespace sieve {

void RangeGroundSegmenter::computeGradients(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  gradient_.assign(n, std::numeric_limits<float>::infinity());
  const float baseline = float(params_.gradientBaseline);
  constexpr int kMaxSteps = 8;
  // The next point along direction d at least `baseline` away horizontally, or -1.
  auto stepAlong = [&](std::int32_t from, Direction d) -> std::int32_t {
    const Point3f& p = cloud.points[std::size_t(from)];
    std::int32_t at = from;
    for (int k = 0; k < kMaxSteps; ++k) {
      const std::int32_t next = image_.neighbourOf(at, d);
      // The chain ends (no edge): the farthest point reached counts, so a short object still shows its side.
      if (next < 0) return at == from ? -1 : at;
      at = next;
      const Point3f& q = cloud.points[std::size_t(at)];
      if ((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y) >= baseline * baseline) return at;
    }
    return at;  // the farthest reached within the step budget
  };
  auto slope = [&](std::int32_t a, std::int32_t b) {
    const Point3f &p = cloud.points[std::size_t(a)], &q = cloud.points[std::size_t(b)];
    const float h = std::sqrt((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y));
    return h > 1e-6f ? std::abs(q.z - p.z) / h : std::numeric_limits<float>::infinity();
  };
  // One walk per point and direction: the slope of that first segment, and where it ends. The "next pair" of
  // a point is then the first segment of the point its own segment ends at.
  segmentSlope_.assign(n * 4, -1.0f);
  segmentEnd_.assign(n * 4, -1);
  for (std::size_t i = 0; i < n; ++i) {
    if (!image_.holds(std::int32_t(i))) continue;
    for (int d = 0; d < 4; ++d) {
      const std::int32_t end = stepAlong(std::int32_t(i), Direction(d));
      if (end < 0) continue;
      segmentEnd_[i * 4 + std::size_t(d)] = end;
      segmentSlope_[i * 4 + std::size_t(d)] = slope(std::int32_t(i), end);
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!image_.holds(std::int32_t(i))) continue;
    float best = -1.0f;
    for (int d = 0; d < 4; ++d) {
      const std::int32_t first = segmentEnd_[i * 4 + std::size_t(d)];
      if (first < 0) continue;
      const float next = segmentSlope_[std::size_t(first) * 4 + std::size_t(d)];
      best = std::max(best, std::max(segmentSlope_[i * 4 + std::size_t(d)], next));
    }
    if (best >= 0) gradient_[i] = best;  // no edge at all: stays infinite (an isolated return)
  }
}

}  // namespace sieve

// The ring runs of a range image (line_runs.h).
#include "line_runs.h"

#include <algorithm>
#include <cmath>

#include "depth_clustering.h"

namespace sieve {

void RingRuns::reset(const RangeImage& image, int maxColumnGap, double tanTheta) {
  image_ = &image;
  maxGap_ = std::clamp(maxColumnGap + 1, 1, 65);
  tanTheta_ = tanTheta;
  for (int gap = 0; gap <= maxGap_; ++gap) {
    sines_[gap] = std::sin(gap * image.azimuthStep);
    cosines_[gap] = std::cos(gap * image.azimuthStep);
  }
  runs_.assign(image.pointCell.size(), LineRun{});
}

const LineRun& RingRuns::of(std::int32_t point) {
  LineRun& found = runs_[std::size_t(point)];
  if (found.width > 0) return found;
  const RangeImage& image = *image_;
  const int columns = image.columns;
  const std::int32_t* row =
      &image.cellPoint[std::size_t(image.pointRing[std::size_t(point)]) * std::size_t(columns)];
  // The next return from column c along the ring (step +1 or -1) within the gap, and its distance in columns.
  auto next = [&](int c, int step, int& gap) -> std::int32_t {
    for (gap = 1; gap <= maxGap_; ++gap) {
      const std::int32_t q = row[image.wrapColumn(c + step * gap)];
      if (q >= 0) return q;
    }
    return -1;
  };
  auto joins = [&](std::int32_t a, std::int32_t b, int gap) {
    return depthClusteringJoins(image.range[std::size_t(a)], image.range[std::size_t(b)], sines_[gap],
                                cosines_[gap], tanTheta_);
  };
  auto occludes = [&](std::int32_t outside, std::int32_t inside) {
    const float a = image.range[std::size_t(outside)], b = image.range[std::size_t(inside)];
    return a < b - (0.3f + 0.05f * std::min(a, b));
  };
  members_.assign(1, point);
  const int start = image.pointColumn[std::size_t(point)];
  // Right from the point, then left, to where the surface breaks; around the whole turn: one open run.
  int rightColumn = start, leftColumn = start, span = 1;
  bool closedRight = true, closedLeft = true, wholeTurn = false;
  for (std::int32_t at = point;;) {
    int gap = 0;
    const std::int32_t q = next(rightColumn, 1, gap);
    if (q < 0) break;
    if (q == point) {
      wholeTurn = true;
      break;
    }
    if (!joins(at, q, gap)) {
      closedRight = !occludes(q, at);
      break;
    }
    rightColumn = image.wrapColumn(rightColumn + gap);
    span += gap;
    members_.push_back(q);
    at = q;
  }
  for (std::int32_t at = point; !wholeTurn;) {
    int gap = 0;
    const std::int32_t q = next(leftColumn, -1, gap);
    if (q < 0) break;
    if (!joins(at, q, gap)) {
      closedLeft = !occludes(q, at);
      break;
    }
    leftColumn = image.wrapColumn(leftColumn - gap);
    span += gap;
    members_.push_back(q);
    at = q;
  }
  LineRun run;
  if (wholeTurn || span >= columns) {
    run = {0, columns, false};
  } else {
    run = {leftColumn, span, closedLeft && closedRight};
  }
  for (const std::int32_t member : members_) runs_[std::size_t(member)] = run;
  return runs_[std::size_t(point)];
}

}  // namespace sieve

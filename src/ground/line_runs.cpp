// The ring runs of a range image (line_runs.h).
#include "line_runs.h"

#include <algorithm>
#include <cmath>

#include "depth_clustering.h"

namespace sieve {

void RingRuns::reset(const RangeImage& image, const NeighbourAngles& angles, double tanTheta) {
  image_ = &image;
  angles_ = &angles;
  tanTheta_ = tanTheta;
  runs_.assign(image.pointCell.size(), LineRun{});
}

const LineRun& RingRuns::of(std::int32_t point) {
  LineRun& found = runs_[std::size_t(point)];
  if (found.width > 0) return found;
  const RangeImage& image = *image_;
  const std::int32_t* row =
      &image.cellPoint[std::size_t(image.pointRing[std::size_t(point)]) * std::size_t(image.columns)];
  // The ring edge's reach (NeighbourAngles holds the angle of each gap up to it), within the turn.
  const int reach = std::min(int(angles_->sinAlong.size()) - 1, image.columns - 1);
  auto next = [&](int at, int step, int& gap) -> int {
    const int column = image.pointColumn[std::size_t(at)];
    for (gap = 1; gap <= reach; ++gap) {
      const std::int32_t q = row[image.wrapColumn(column + step * gap)];
      if (q >= 0) return q;
    }
    return -1;
  };
  auto joins = [&](int a, int b, int gap) {
    return depthClusteringJoins(image.range[std::size_t(a)], image.range[std::size_t(b)],
                                angles_->sinAlong[std::size_t(gap)], angles_->cosAlong[std::size_t(gap)],
                                tanTheta_);
  };
  auto range = [&](int at) { return image.range[std::size_t(at)]; };
  const LineRun run =
      walkLineRun(point, image.pointColumn[std::size_t(point)], image.columns, next, joins, range, members_);
  for (const int member : members_) runs_[std::size_t(member)] = run;
  return runs_[std::size_t(point)];
}

}  // namespace sieve

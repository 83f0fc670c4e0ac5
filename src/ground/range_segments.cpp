// Objects on the range image: non-ground points joined with their graph neighbours by depth_clustering's
// angle criterion (Bogoslavskyi & Stachniss): for neighbouring returns at ranges d1 >= d2 separated by the
// angle alpha between their beams, beta = atan2(d2 sin alpha, d1 - d2 cos alpha); they belong together when
// beta exceeds segment-angle; along a ring, also when they and the returns beside both lie evenly spaced on
// one line (ours, segment-collinear-tolerance: a surface seen at a grazing angle; depth_clustering.h; one
// side lost 0.009 IoU on the HDL-32E sample here, docs/ground.md). Components smaller than min-segment-points
// stay unsegmented (0). Ids follow the order of each component's first point, so they are deterministic.
#include <algorithm>
#include <cmath>

#include "../core/angles.h"
#include "../core/union_find.h"
#include "line_runs.h"
#include "range_ground.h"
#include "range_ground_workspace.h"

namespace sieve {

void RangeGroundSegmenter::labelSegments(const PointCloud& cloud, const SensorModel& sensor,
                                         std::vector<std::uint32_t>& segment) {
  const std::size_t n = cloud.size();
  segment.assign(n, 0);
  const double tanTheta = std::tan(params_.segmentAngleDeg * kPi / 180.0);
  w_->angles.compute(w_->image, sensor, params_.image.maxColumnGap);
  // Components over the graph's edges, not the image's adjacent cells: a ring edge skips up to
  // max-column-gap empty cells, and the measured column step leaves a column empty every few hundred (2005
  // columns for the HDL-64E sample's 2000 firings: adjacent cells cut every wall there). Edges are not all
  // symmetric (the cell below may point elsewhere up), so the components come from a union-find over every
  // edge, which does not depend on the order edges are seen in; ids follow each component's first point.
  OneSurfaceTests tests;  // line_runs.h
  tests.tanTheta = tanTheta;
  tests.collinear2 = float(params_.segmentCollinearTolerance * params_.segmentCollinearTolerance);
  tests.spacingRatio = float(params_.segmentSpacingRatio);
  tests.eitherSide = false;  // see above
  tests.setback = float(params_.segmentSetback);
  if (tests.setback > 0) w_->segmentRuns.reset(w_->image, w_->angles, tanTheta);
  std::vector<std::uint32_t>& parent = w_->segmentParent;
  resetUnionFind(parent, n);
  // Per point: it holds its cell and is not ground (edges only join points that hold their cells).
  std::vector<std::uint8_t>& isObject = w_->segmentObject;
  isObject.resize(n);
  for (std::size_t i = 0; i < n; ++i) isObject[i] = w_->image.holds(std::int32_t(i)) && !w_->ground[i];
  auto object = [&](std::int32_t p) { return p >= 0 && isObject[std::size_t(p)]; };
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t p = std::int32_t(i);
    if (!object(p)) continue;
    // Left edges are the right edges reversed (buildRangeImage sets the two together): right, down, up.
    for (int d = kRight; d < 4; ++d) {
      const std::int32_t q = w_->image.neighbourOf(p, Direction(d));
      if (!object(q)) continue;
      if (onOneSurface(cloud, w_->image, w_->angles, w_->segmentRuns, p, q, Direction(d), tests))
        unite(parent, std::uint32_t(p), std::uint32_t(q));  // the root is the component's first point
    }
  }
  std::vector<std::uint32_t>& label = segment;
  std::vector<std::uint32_t>& sizes = w_->segmentSizes;
  std::vector<std::uint32_t>& idOfRoot = w_->segmentIdOfRoot;
  idOfRoot.assign(n, 0);
  sizes.assign(1, 0);
  std::uint32_t next = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!object(std::int32_t(i))) continue;
    std::uint32_t& id = idOfRoot[findRoot(parent, std::uint32_t(i))];
    if (id == 0) {
      id = ++next;
      sizes.push_back(0);
    }
    label[i] = id;
    ++sizes[id];
  }
  // Points that lost their cell to a nearer return take that return's segment when they are near it.
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t cell = w_->image.pointCell[i];
    if (cell < 0 || w_->image.holds(std::int32_t(i)) || w_->ground[i]) continue;
    const std::int32_t owner = w_->image.cellPoint[std::size_t(cell)];
    if (owner >= 0 && std::abs(w_->image.range[i] - w_->image.range[std::size_t(owner)]) < 0.5f) {
      label[i] = label[std::size_t(owner)];
      if (label[i]) ++sizes[label[i]];
    }
  }
  // Drop small components and number the rest 1, 2, ... (already in order of their first points).
  std::vector<std::uint32_t>& renumber = w_->segmentRenumber;
  renumber.assign(sizes.size(), 0);
  std::uint32_t kept = 0;
  for (std::uint32_t id = 1; id < sizes.size(); ++id)
    if (sizes[id] >= std::uint32_t(params_.minSegmentPoints)) renumber[id] = ++kept;
  for (auto& l : label) l = renumber[l];
  stats_.segments = kept;
}

}  // namespace sieve

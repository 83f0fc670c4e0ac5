// Objects on the range image: non-ground points joined with their image neighbours by depth_clustering's
// angle criterion (Bogoslavskyi & Stachniss): for neighbouring returns at ranges d1 >= d2 separated by the
// angle alpha between their beams, beta = atan2(d2 sin alpha, d1 - d2 cos alpha); they belong together when
// beta exceeds segment-angle. Components smaller than min-segment-points stay unsegmented (0). Ids follow the
// order of each component's first point, so they are deterministic.
#include <algorithm>
#include <cmath>

#include "depth_clustering.h"
#include "range_ground.h"

namespace sieve {

void RangeGroundSegmenter::labelSegments(const PointCloud& cloud, const SensorModel& sensor,
                                         std::vector<std::uint32_t>& segment) {
  const std::size_t n = cloud.size();
  const int rings = image_.rings, columns = image_.columns;
  segment.assign(n, 0);
  // Elevation step between rings: the preset's beams when they match the image, else uniform over 40 degrees.
  std::vector<double>& ringElevation = ringElevation_;
  ringElevation.assign(std::size_t(rings), 0.0);
  const bool beams = int(sensor.elevationDeg.size()) == rings;
  for (int r = 0; r < rings; ++r)
    ringElevation[std::size_t(r)] =
        (beams ? sensor.elevationDeg[std::size_t(r)] : -25.0 + 40.0 * r / std::max(1, rings - 1)) *
        3.14159265358979323846 / 180.0;
  const double theta = params_.segmentAngleDeg * 3.14159265358979323846 / 180.0;
  const double tanTheta = std::tan(theta);
  // sin and cos of the angle between neighbouring beams: one pair along the rings, one per ring pair across.
  const double sinAzimuth = std::sin(image_.azimuthStep), cosAzimuth = std::cos(image_.azimuthStep);
  std::vector<double>&sinUp = sinUp_, &cosUp = cosUp_;
  sinUp.assign(std::size_t(std::max(1, rings)), 0.0);
  cosUp.assign(std::size_t(std::max(1, rings)), 1.0);
  for (int r = 0; r + 1 < rings; ++r) {
    const double alpha = std::abs(ringElevation[std::size_t(r + 1)] - ringElevation[std::size_t(r)]);
    sinUp[std::size_t(r)] = std::sin(alpha);
    cosUp[std::size_t(r)] = std::cos(alpha);
  }
  auto together = [&](std::int32_t a, std::int32_t b, double sine, double cosine) {
    return depthClusteringJoins(image_.range[std::size_t(a)], image_.range[std::size_t(b)], sine, cosine,
                                tanTheta);
  };
  // Components over the cells, in cell order (cells are read in order; a component's points are not).
  // `together` is symmetric, so the components do not depend on the order they are found in; the ids are
  // then put in order of each component's first point.
  const std::size_t cells = std::size_t(rings) * std::size_t(columns);
  const std::int32_t* cellPoint = image_.cellPoint.data();
  const std::uint8_t* ground = ground_.data();
  std::vector<std::uint32_t>& cellLabel = cellLabel_;
  cellLabel.assign(cells, 0);
  std::vector<std::uint32_t>& sizes = segmentSizes_;
  std::vector<std::int32_t>& firstPoint = segmentFirstPoint_;
  sizes.assign(1, 0);
  firstPoint.assign(1, -1);
  std::uint32_t next = 0;
  auto open = [&](std::size_t cell) {
    const std::int32_t p = cellPoint[cell];
    return p >= 0 && !ground[std::size_t(p)] && cellLabel[cell] == 0;
  };
  for (std::size_t seed = 0; seed < cells; ++seed) {
    if (!open(seed)) continue;
    ++next;
    sizes.push_back(0);
    firstPoint.push_back(cellPoint[seed]);
    stack_.clear();
    stack_.push_back(std::int32_t(seed));
    cellLabel[seed] = next;
    while (!stack_.empty()) {
      const std::size_t cell = std::size_t(stack_.back());
      stack_.pop_back();
      const std::int32_t p = cellPoint[cell];
      ++sizes[next];
      firstPoint[next] = std::min(firstPoint[next], p);
      const int r = image_.pointRing[std::size_t(p)], c = image_.pointColumn[std::size_t(p)];
      const std::size_t rowStart = cell - std::size_t(c);
      const std::size_t beside[4] = {rowStart + std::size_t(image_.wrapColumn(c - 1)),
                                     rowStart + std::size_t(image_.wrapColumn(c + 1)),
                                     cell - std::size_t(columns), cell + std::size_t(columns)};
      for (int k = 0; k < 4; ++k) {
        if ((k == 2 && r == 0) || (k == 3 && r + 1 == rings)) continue;
        const std::size_t other = beside[k];
        if (!open(other)) continue;
        const bool along = k < 2;
        const std::size_t lower = std::size_t(k == 2 ? r - 1 : r);
        if (!together(p, cellPoint[other], along ? sinAzimuth : sinUp[lower],
                      along ? cosAzimuth : cosUp[lower]))
          continue;
        cellLabel[other] = next;
        stack_.push_back(std::int32_t(other));
      }
    }
  }
  std::vector<std::uint32_t>& label = segment;
  for (std::size_t cell = 0; cell < cells; ++cell)
    if (cellLabel[cell]) label[std::size_t(cellPoint[cell])] = cellLabel[cell];
  // Points that lost their cell to a nearer return take that return's segment when they are near it.
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t cell = image_.pointCell[i];
    if (cell < 0 || image_.holds(std::int32_t(i)) || ground_[i]) continue;
    const std::int32_t owner = image_.cellPoint[std::size_t(cell)];
    if (owner >= 0 && std::abs(image_.range[i] - image_.range[std::size_t(owner)]) < 0.5f) {
      label[i] = label[std::size_t(owner)];
      if (label[i]) ++sizes[label[i]];
    }
  }
  // Drop small components and number the rest 1, 2, ... in order of their first points.
  std::vector<std::uint32_t>& order = segmentOrder_;
  order.resize(sizes.size() - 1);
  for (std::uint32_t id = 1; id < sizes.size(); ++id) order[id - 1] = id;
  std::sort(order.begin(), order.end(),
            [&](std::uint32_t a, std::uint32_t b) { return firstPoint[a] < firstPoint[b]; });
  std::vector<std::uint32_t>& renumber = segmentRenumber_;
  renumber.assign(sizes.size(), 0);
  std::uint32_t kept = 0;
  for (const std::uint32_t id : order)
    if (sizes[id] >= std::uint32_t(params_.minSegmentPoints)) renumber[id] = ++kept;
  for (auto& l : label) l = renumber[l];
  stats_.segments = kept;
}

}  // namespace sieve

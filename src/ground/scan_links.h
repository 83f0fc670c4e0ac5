// Links between returns that are neighbours in a single station's angular scan grid (ours, for `sieve
// segment`): a surface seen at a grazing angle, such as the side of a car along the street a terrestrial
// scanner stands in, is sampled in strips farther apart than a voxel, and voxel adjacency ([B] Algorithm 2)
// cuts it into pieces. Two neighbouring returns join when
//  - depth_clustering's angle criterion holds (Bogoslavskyi & Stachniss 2016): beta = atan2(d2 sin(alpha),
//    d1 - d2 cos(alpha)) > scan-link-angle, for ranges d1 >= d2 and the angle alpha between the beams; or
//  - along the azimuth, they continue a line with the next return on either side: the three lie within
//    scan-link-collinear-tolerance of one line and are evenly spaced (within scan-link-spacing-ratio), which
//    is how a plane is sampled at a grazing angle. A person in front of a wall, an object seen through a gap,
//    breaks the spacing or the line; or
//  - up the elevation, the upper one is set back above the lower one (scan-link-setback, line_runs.h: the
//    cabin above a car's rear face).
// Both ends must be within scan-link-distance (angle) or scan-link-line-distance (line) of each other, and a
// return that is not a candidate (ground) between them blocks the link: two cars parked a metre apart are not
// joined across the ground between them. The grid's steps are measured from consecutive returns, which
// assumes a raster scan stored line by line (a terrestrial station); a spinning sensor's firing order gives
// its firing drift instead (no links are found).
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve {

struct ScanLinkParams {
  double distance = 0;      // m, scan-link-distance: farthest link by the angle test (0 and line 0: no links)
  double lineDistance = 0;  // m, scan-link-line-distance: farthest link by the line test
  double angleDeg = 10;     // deg, scan-link-angle: depth_clustering's theta
  double collinearTolerance = 0.03;  // m, scan-link-collinear-tolerance
  double spacingRatio = 1.5;         // scan-link-spacing-ratio: most uneven spacing of a grazing line
  int maxCellGap = 1;                // scan-link-cell-gap: empty grid cells (no return) a link may skip
  // m, scan-link-setback: neighbours up the elevation that fail the angle test still join when the upper one
  // lies at most this much farther on a run along its row no wider than the lower one's (line_runs.h; 0: off)
  double setback = 2.0;
  std::array<double, 3> origin{0, 0, 0};  // m, the station in the cloud's frame (extrinsic-translation)
};

struct ScanLinkStats {
  double azimuthStepDeg = 0, elevationStepDeg = 0;              // the grid's steps, measured from the data
  std::size_t angleLinks = 0, lineLinks = 0, setBackLinks = 0;  // links found by each test (between groups)
};

// The angular steps of a single-station scan, measured from consecutive returns: along each angle the median
// of the changes between 1e-5 rad and 2 deg (smaller changes are the drift of a rotating head within a line,
// larger ones the jumps between lines). Returns false when either cannot be measured.
bool measureScanSteps(const PointCloud& cloud, const std::array<double, 3>& origin, double& azimuthStep,
                      double& elevationStep);

// For each pair of scan-grid neighbours that belong together, both with group >= 0 and in different groups,
// appends (group of one, group of the other) to links. Points with group < 0 still occupy their cells (and
// block links across them). Does nothing when the steps cannot be measured.
void findScanLinks(const PointCloud& cloud, const std::vector<std::int32_t>& group,
                   const ScanLinkParams& params, std::vector<std::pair<std::int32_t, std::int32_t>>& links,
                   ScanLinkStats& stats);

}  // namespace sieve

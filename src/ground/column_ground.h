// Ground by voxel columns and 3D segments of the rest, paper [B] Algorithms 1-2 (docs/ground.md, voxel
// columns), for any cloud: single spinning scans, dense terrestrial stations, merged maps.
#pragma once

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "../core/parameters.h"
#include "../core/point_cloud.h"
#include "../core/segments.h"
#include "scan_links.h"
#include "surface_densification.h"
#include "tree_separation.h"

namespace sieve {

// Paper [B]'s ground by voxel columns and its 3D segments, with ours (docs/ground.md, voxel columns).
struct ColumnGroundParams {
  double resolution = 0.2;   // m, res: voxel edge (0.2 for Velodyne and terrestrial, ~1 for airborne data)
  double sdThreshold = 0.1;  // m, sd-threshold: max vertical std dev of a flat column's lowest run
  double heightThreshold = 0.2;  // m, height-threshold: max height step between joined flat cells/partitions
  int maxRunVoxels = 2;          // max-run-voxels: a thicker lowest run is not flat ([B] A2.3)
  double groundBand =
      0.15;  // m, ground-band: points of a ground column within this of its elevation are ground
  // m, edge-band (ours; 0 = off): in a column that is not ground but has ground columns among its 8
  // neighbours, the lowest run's points within this of their mean elevation are ground (an object's foot)
  double edgeBand = 0.02;
  double joinMaxGap = 40.0;  // m, join-max-gap: partitions farther than this from the ground never join
  // m, join-slope-radius (ours; 0 = off, [B]'s test alone): a partition also joins when one of its cells is
  // within height-threshold of the plane through the ground columns around it, in the blocks within this
  // radius (terrain keeps its slope across a gap)
  double joinSlopeRadius = 0;
  // Surface test of the ground columns (surface-tolerance 0 = off): a ground column more than
  // surface-tolerance above the plane through the other ground columns within surface-radius is not ground;
  // repeated up to surface-passes times, each pass fitting to the columns the last one kept.
  double surfaceTolerance = 0;  // m, surface-tolerance
  double surfaceRadius = 1.5;   // m, surface-radius
  int surfacePasses = 3;        // surface-passes
  // surface-noise-factor (ours; 0 = off): the tolerance is the larger of surface-tolerance and this many
  // times the robust spread of the ground columns below their planes (the terrain's noise and curvature)
  double surfaceNoiseFactor = 0;
  bool fast =
      false;  // fast: keep only partitions of min-partition-cells cells, no joining ([B]: ~34x faster)
  int minPartitionCells = 50;  // min-partition-cells
  int minSegmentPoints = 10;   // min-segment-points: smaller segments stay unclassified with segment 0
  // no-ground: skip Algorithm 1 and cluster every point (the input has no ground left, e.g. objects cut from
  // a map, or the non-ground points of another method)
  bool noGround = false;
  // link-radius: voxels (on each axis) within which non-ground voxels join one segment; 1 = [B]'s
  // 26-adjacency
  int linkRadius = 1;
  // Links between neighbours in a single station's scan grid, besides voxel adjacency (scan_links.h; off
  // unless scan-link-distance or scan-link-line-distance > 0; origin = the sensor's extrinsic-translation).
  ScanLinkParams scanLinks;
  // Airborne ground by progressive densification in place of Algorithm 1 (surface_densification.h; off unless
  // densify.seedCell > 0): its ground is given to the segments as another method's would be.
  DensificationParams densify;
  // Segments holding several tree stems split at them (tree_separation.h; off unless trees.separate).
  TreeSeparationParams trees;
};

// The column method's parameters (core/parameters.h), the densification's and the trees' under their own
// headings. prefix: "" for a scan's (with its scan links); "map-" for the merged map's, which has none.
// withSegmentPoints: min-segment-points too (`ground --method column` has its own for both methods).
ParameterList columnGroundParameters(ColumnGroundParams& params, bool withSegmentPoints,
                                     const std::string& prefix = "");

// What one cloud's segmentation did.
struct ColumnGroundStats {
  // voxels and columns of the grid, flat columns, their partitions, ground columns, partitions joined by
  // Algorithm 1's nearest-first sweep, columns the surface test took out of the ground
  std::size_t voxels = 0, columns = 0, flatColumns = 0, partitions = 0, groundColumns = 0,
              joinedPartitions = 0, surfaceRemovedColumns = 0;
  double surfaceTolerance = 0;  // m, the surface test's tolerance (surface-noise-factor's when it is on)
  std::size_t groundPoints = 0, segments = 0;
  ScanLinkStats scanLinks;     // a station's scan-grid links (scan_links.h)
  TreeSeparationStats trees;   // tree separation (tree_separation.h)
  DensificationStats densify;  // ground densification (surface_densification.h)
};

// Per point its class and segment, and per segment its summary.
struct ColumnGroundResult {
  std::vector<std::uint8_t> classification;  // 2 ground, 1 non-ground, 7 invalid
  std::vector<std::uint32_t> segment;        // 0 none
  std::vector<SegmentSummary> segments;      // by id, ids 1..n
  ColumnGroundStats stats;                   // what the run did
};

// Throws UsageError for a resolution out of range or a cloud wider than the voxel keys reach.
// pointLinks, when given: pairs of points whose segments join when both are object points (ring_links.h).
// givenClasses, when given: per point 2 ground, 7 noise, anything else an object point, from another ground
// method (the range image's, for a spinning sensor's scan): Algorithm 1 is skipped, noise stays out of the
// voxels, and the object points are segmented (a column's ground elevation is the mean of its ground points).
void segmentByColumns(const PointCloud& cloud, const ColumnGroundParams& params, ColumnGroundResult& result,
                      const std::vector<std::pair<std::uint32_t, std::uint32_t>>* pointLinks = nullptr,
                      const std::vector<std::uint8_t>* givenClasses = nullptr);

}  // namespace sieve

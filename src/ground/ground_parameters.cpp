// The ground stages' parameters as lists (core/parameters.h): what `sieve ground`, `segment` and `map` offer
// as options and what presets and config files set, one entry per field of the stages' parameter structs.
#include "column_ground.h"
#include "range_ground.h"
#include "ring_links.h"
#include "scan_segmenter.h"
#include "surface_densification.h"
#include "tree_separation.h"

namespace sieve {

namespace {

// The line test of ring neighbours (depth_clustering.h continuesLine), which the ring links and the range
// image's segments both offer: PREFIX collinear-tolerance and spacing-ratio.
void listRingLineTest(ParameterList& list, const std::string& prefix, double& collinearTolerance,
                      double& spacingRatio) {
  list.add(prefix + "collinear-tolerance", collinearTolerance,
           "m: ring neighbours that fail the angle test join when they and the returns beside "
           "them lie on one evenly spaced line within this (0: off)",
           0.0, 10.0);
  list.add(prefix + "spacing-ratio", spacingRatio, "Most uneven spacing of such a line", 1.0, 100.0);
}

}  // namespace

void listTreeSeparationParameters(ParameterList& list, TreeSeparationParams& p) {
  list.addFlag("separate-trees", p.separate,
               "Split a segment holding several tree stems: each voxel goes to the stem nearest along the "
               "segment (forest plots; on in the tls preset)");
  list.add("stem-slice-low", p.sliceLow, "m: bottom of the stem slice above the ground", 0.0, 50.0);
  list.add("stem-slice-high", p.sliceHigh, "m: top of the stem slice above the ground", 0.0, 50.0);
  list.add("stem-max-width", p.stemMaxWidth, "m: widest a stem's slice may be on x and on y", 0.01, 20.0);
  list.add("stem-min-points", p.stemMinPoints, "Fewest points of a stem's slice", 1, 100000000);
  list.add("crown-min-width", p.crownMinWidth,
           "m: a stem splits its segment only when its share 1 m and more above the slice is this wide "
           "(twice the standard deviation across its narrower axis), as a crown is",
           0.0, 100.0);
  list.add("crown-reach", p.crownReach,
           "m: a piece of crown apart from its stem (no stem, wholly above the slice) joins the tree of the "
           "crowned stem nearest to it within this (0: off)",
           0.0, 100.0);
}

void listDensificationParameters(ParameterList& list, DensificationParams& p) {
  list.add("densify-seed-cell", p.seedCell,
           "m: the lowest point of each cell of this size seeds the ground, which grows by the points "
           "near the plane through the ground about them (0: off, [B]'s flat columns)",
           0.0, 10000.0);
  list.add("densify-radius", p.radius,
           "m: the local plane fits the ground within this (twice, four times where sparse)", 0.01, 1000.0);
  list.add("densify-tolerance", p.tolerance, "m: a point joins within this of the local plane", 0.001, 100.0);
  list.add("densify-angle", p.angleDeg, "deg: ...and within this angle of the nearest ground point", 0.1,
           89.0);
  list.add("densify-passes", p.passes, "Densification passes at most", 0, 1000);
  list.add("densify-noise-factor", p.noiseFactor,
           "The last surface keeps points within this many times the ground's robust spread about it", 0.0,
           100.0);
  list.add("densify-min-band", p.minBand, "m: ...and within this at least", 0.0, 100.0);
  list.add("densify-slope-allowance", p.slopeAllowance,
           "m: the bands grow by the local slope times this (a return's horizontal uncertainty)", 0.0, 100.0);
  list.add("densify-patch-slope", p.patchSlope,
           "Steepest rise (m/m) between two ground points of one patch; a wall is steeper", 0.0, 1000.0);
  list.add("densify-patch-rise", p.patchRise,
           "m: a ground patch this far above the largest one's plane is a roof, not ground (0: off)", 0.0,
           1000.0);
}

namespace {

// The scan links of a single station's angular grid (scan_links.h): a station's, not a merged map's.
void listScanLinkParameters(ParameterList& list, ScanLinkParams& p) {
  list.add("scan-link-distance", p.distance,
           "m: join neighbours in a single station's scan grid up to this far apart by depth_clustering's "
           "angle (0: off)",
           0.0, 100.0);
  list.add("scan-link-line-distance", p.lineDistance,
           "m: join neighbours in a single station's scan grid up to this far apart when they continue an "
           "evenly spaced line (0: off)",
           0.0, 100.0);
  list.add("scan-link-angle", p.angleDeg, "deg: depth_clustering's theta for scan links", 0.0, 90.0);
  list.add("scan-link-collinear-tolerance", p.collinearTolerance,
           "m: a return continues the line of its scan neighbours within this", 0.0, 10.0);
  list.add("scan-link-spacing-ratio", p.spacingRatio,
           "Most uneven spacing of three returns on a grazing line", 1.0, 100.0);
  list.add("scan-link-setback", p.setback,
           "m: scan-grid neighbours up the elevation join when the upper one lies at most this much "
           "farther on a run along its row no wider than the lower one's (0: off)",
           0.0, 100.0);
  list.add("scan-link-cell-gap", p.maxCellGap, "Empty scan-grid cells a scan link may skip", 0, 16);
}

}  // namespace

ParameterList columnGroundParameters(ColumnGroundParams& p, bool withSegmentPoints,
                                     const std::string& prefix) {
  ParameterList list(prefix);
  list.add("res", p.resolution, "m: voxel edge (0.2 Velodyne/terrestrial, ~1 airborne)", 0.001, 100.0);
  list.add("sd-threshold", p.sdThreshold, "m: max vertical std dev of a flat column", 0.0, 10.0);
  list.add("height-threshold", p.heightThreshold, "m: max height step between joined flat cells", 0.0, 10.0);
  list.add("max-run-voxels", p.maxRunVoxels, "A thicker lowest run is not flat", 1, 100);
  list.add("ground-band", p.groundBand, "m: ground points lie within this of their column's elevation", 0.0,
           10.0);
  list.add("edge-band", p.edgeBand,
           "m: in a column beside the ground that is not ground, points within this of the ground's "
           "elevation are ground (0: off)",
           0.0, 10.0);
  list.add("join-max-gap", p.joinMaxGap, "m: partitions farther than this from the ground never join", 0.0,
           10000.0);
  list.add("join-slope-radius", p.joinSlopeRadius,
           "m: a partition also joins when one of its cells is within height-threshold of the plane "
           "through the ground columns around it within this radius (terrain keeps its slope across a gap; "
           "0: off)",
           0.0, 100.0);
  list.add("surface-tolerance", p.surfaceTolerance,
           "m: a ground column more than this above the plane through the ground columns around it is "
           "not ground (0: off)",
           0.0, 100.0);
  list.add("surface-radius", p.surfaceRadius, "m: reach of the surface test's plane", 0.0, 1000.0);
  list.add("surface-passes", p.surfacePasses, "Passes of the surface test at most", 1, 100);
  list.add("surface-noise-factor", p.surfaceNoiseFactor,
           "The surface test's tolerance is the larger of surface-tolerance and this many times the "
           "robust spread of the ground columns below their planes (0: surface-tolerance alone)",
           0.0, 100.0);
  list.add("link-radius", p.linkRadius,
           "Voxels on each axis within which object voxels join one segment (1 = [B]'s 26-adjacency; 2 "
           "bridges the gaps of sparse far returns)",
           1, 4);
  if (prefix.empty()) listScanLinkParameters(list, p.scanLinks);  // a single station's grid, not a map's
  list.heading("Airborne ground by densification (in place of [B]'s ground; the als preset)");
  listDensificationParameters(list, p.densify);
  list.heading("Trees (segments of several stems split at them)");
  listTreeSeparationParameters(list, p.trees);
  list.heading("");
  list.addFlag("no-ground", p.noGround,
               "Cluster every point, without extracting ground first (the input has no ground left)");
  list.addFlag("fast", p.fast,
               "Keep only large flat partitions, no nearest-first joining ([B]: ~34x faster)");
  list.add("min-partition-cells", p.minPartitionCells, "Cells of a partition kept by --fast", 1, 100000000);
  if (withSegmentPoints)
    list.add("min-segment-points", p.minSegmentPoints, "Smaller segments stay unsegmented", 1, 100000000);
  return list;
}

ParameterList ringLinkParameters(RingLinkParams& p) {
  ParameterList list;
  list.add("ring-link-distance", p.distance,
           "m: spinning sensors: range-image neighbours this near that pass the angle test join "
           "(0: off)",
           0.0, 100.0);
  list.add("ring-link-beam-gap-factor", p.beamGapFactor,
           "Spinning sensors: across the rings a link may also reach this times the gap between "
           "the two beams on a vertical surface at the pair's range (0: off)",
           0.0, 100.0);
  list.add("ring-link-setback", p.setback,
           "m: spinning sensors: ring neighbours across the rings join when the upper one lies at "
           "most this much farther on a run along its ring no wider than the lower one's (0: off)",
           0.0, 100.0);
  list.add("shadow-link-distance", p.shadowDistance,
           "m: spinning sensors: the two sides of an object's shadow on a ring this near that "
           "pass the angle test join (0: off)",
           0.0, 100.0);
  list.add("ring-link-angle", p.angleDeg, "deg: depth_clustering's theta for ring links", 0.1, 89.0);
  listRingLineTest(list, "ring-link-", p.collinearTolerance, p.spacingRatio);
  return list;
}

ParameterList rangeGroundParameters(RangeGroundParams& p) {
  ParameterList list;
  list.add("gradient-threshold", p.gradientThreshold, "Max ground gradient |dz|/horizontal distance", 0.01,
           10.0);
  list.add("gradient-baseline", p.gradientBaseline, "m: min horizontal span of a gradient", 0.0, 5.0);
  list.add("grazing-face-slope", p.grazingFaceSlopeDeg,
           "deg: ring and cross-ring walks nearly parallel spanning a steeper plane are not flat "
           "(0: off)",
           0.0, 89.0);
  list.add("foot-level-slope", p.footLevelSlopeDeg,
           "deg: ground at the foot of an object: a steep walk up from a point does not count when "
           "the walk down is within this slope of level (0: off)",
           0.0, 45.0);
  list.add("foot-max-step", p.footMaxStep, "m: and when that walk down rises or falls at most this much", 0.0,
           10.0);
  list.add("occluder-margin", p.occluderMargin,
           "m: a return whose walk down the rings lands farther from the sensor than this stands in "
           "front of the beam below and is not flat (0: off)",
           0.0, 10.0);
  list.add("max-edge-length", p.image.maxEdgeLength, "m: edge limit at zero range", 0.01, 100.0);
  list.add("ring-spacing-factor", p.image.ringSpacingFactor,
           "Up edges may reach this times the ring spacing on flat ground (0: off)", 0.0, 10.0);
  list.add("max-edge-growth", p.image.maxEdgeGrowth, "m/m: growth of the edge limit with range", 0.0, 10.0);
  list.add("max-column-gap", p.image.maxColumnGap, "Columns a ring edge may skip over missing returns", 1,
           64);
  list.add("seed-height-tolerance", p.seedHeightTolerance,
           "m: other flat runs of the seed ring within this height of the longest seed too (0: "
           "the longest only)",
           0.0, 10.0);
  list.add("seed-min-run", p.seedMinRun, "points: shortest extra seed run", 1, 100000);
  list.add("plane-seed-tolerance", p.planeSeedTolerance,
           "m: unreached flat runs of the higher rings within this of the grown ground's plane "
           "seed too (0: off)",
           0.0, 10.0);
  list.add("plane-seed-sectors", p.planeSeedSectors,
           "Azimuth sectors whose own ground planes the plane seeds may also lie on (0: the scan's only)", 0,
           360);
  list.add("far-seed-slope", p.farSeedSlope,
           "Unreached flat runs whose nearest return below is ground, nearer, and within this slope "
           "(rise / horizontal distance) seed too (0: off)",
           0.0, 10.0);
  list.add("break-lambda", p.breakLambdaDeg, "deg: Borges-Aldon lambda of the break-point test", 0.5, 89.0);
  list.add("range-sigma", p.rangeSigma, "m: range noise of the break-point test (<0: the sensor's)");
  list.add("break-max-step", p.breakMaxStep,
           "m: max height step to a ground neighbour for a break-point join", 0.0, 10.0);
  list.add("break-max-face-slope", p.breakMaxFaceSlopeDeg,
           "deg: a break-point join needs a segment to the ring below less steep than this", 1.0, 90.0);
  list.add("break-max-foot-slope", p.breakMaxFootSlopeDeg,
           "deg: a break-point join needs a segment to the ring above less steep than this", 1.0, 90.0);
  list.add("max-obstacle-run-points", p.maxObstacleRunPoints,
           "Longest ring run that break points remove as an obstacle", 0, 100000);
  list.add("obstacle-min-rise", p.obstacleMinRise,
           "m: an obstacle run rises at least this far above the returns beside it", 0.0, 10.0);
  list.add("break-iterations", p.breakIterations, "Passes of the break-point stage", 0, 100);
  list.add("mean-height-threshold", p.meanHeightThreshold, "m: max |z - window mean| to join the ground", 0.0,
           10.0);
  list.add("window-columns", p.windowColumns, "Columns of the mean-height window", 1, 1001);
  list.add("window-rings", p.windowRings, "Rings of the mean-height window", 1, 65);
  list.add("mean-height-iterations", p.meanHeightIterations, "Passes of the mean-height stage", 0, 100);
  list.add("bank-max-slope", p.bankMaxSlopeDeg,
           "deg: non-ground returns of a column between two ground returns join when the chain "
           "recedes, steps no steeper than this, and does not rise then fall (0: off)",
           0.0, 89.0);
  list.add("bank-max-rings", p.bankMaxRings, "Most returns such a bank may hold", 1, 1000);

  list.inheritGroundTable();  // `segment` and `map` run this ground too: a preset's [ground] values reach
                              // them
  return list;
}

ParameterList rangeSegmentParameters(RangeGroundParams& p) {
  ParameterList list;
  list.add("segment-angle", p.segmentAngleDeg, "deg: depth_clustering angle for joining neighbours", 0.1,
           89.0);
  listRingLineTest(list, "segment-", p.segmentCollinearTolerance, p.segmentSpacingRatio);
  list.add("segment-setback", p.segmentSetback,
           "m: range-image neighbours across the rings join when the upper one lies at most this much "
           "farther on a ring run no wider than the lower one's (0: off)",
           0.0, 100.0);
  list.add("min-segment-points", p.minSegmentPoints, "Smaller components stay unsegmented", 1, 1000000);
  return list;
}

ParameterList scanSegmentationParameters(ScanSegmentationParams& p) {
  ParameterList list;
  list.addChoice("ground-method", p.groundMethod,
                 "Ground under the segments: range (the range image's, [A]: spinning sensors), column "
                 "([B]'s voxel columns), or auto (range when a spinning sensor's preset applies, named "
                 "or detected, and the scan has its rings; else column)",
                 {"auto", "range", "column"});
  list.heading("Voxel columns and segments ([B] Algorithms 1-2)");
  list.append(columnGroundParameters(p.columns, true));
  list.heading("Range-image ground ([A]; --ground-method range)");
  list.append(rangeGroundParameters(p.rangeGround));
  list.heading("Ring links (segments across a spinning sensor's range image)");
  list.append(ringLinkParameters(p.ringLinks));
  return list;
}

ScanSegmentationParams scanSegmentationParamsFor(const SensorModel* preset, const ConfigFile* config) {
  ScanSegmentationParams params;
  configureParameters(scanSegmentationParameters(params), "segment", preset, config);
  return params;
}

}  // namespace sieve

// Ground segmentation on the range image, paper [A] (docs/ground.md), its naive baseline, and range-image
// segments of the non-ground points. One RangeGroundSegmenter per stream of frames: its buffers are reused.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "../core/config.h"
#include "../core/parameters.h"
#include "../core/plane_fit.h"
#include "../core/point_cloud.h"
#include "../range/range_image.h"
#include "line_runs.h"

namespace sieve {

// Paper [A]'s ground by the range image: its four stages' parameters and ours (docs/ground.md).
struct RangeGroundParams {
  RangeImageParams image;  // how the scan becomes a range image and its neighbour graph (range_image.h)
  bool adaptiveBreakPoints = true;   // stage 3; off in the naive baseline
  bool meanHeightEvaluation = true;  // stage 4; off in the naive baseline
  double gradientThreshold = 0.4;    // gradient-threshold: |dz| / horizontal distance (0.4 ~ 22 deg)
  double gradientBaseline = 0.15;  // m, gradient-baseline: a gradient spans at least this horizontal distance
  // deg, grazing-face-slope (ours; 0 = off): a point whose ring walk and walk across the rings run within 30
  // deg of each other horizontally and span a plane steeper than this is not flat (a wall seen at a grazing
  // angle by a dense sensor). On in the hdl64e and vls128 presets (docs/ground.md).
  double grazingFaceSlopeDeg = 0.0;
  // deg, foot-level-slope (ours; 0 = off): a steep walk up to the next rings does not make a point steep when
  // it spans at least gradient-baseline horizontally and the walk down is within this slope of level and
  // foot-max-step of the point's height: ground at the foot of a wall, a car or a curb (gradient_field.cpp).
  double footLevelSlopeDeg = 6.0;
  double footMaxStep = 0.1;  // m, foot-max-step: and the walk down rises or falls at most this much
  // m, occluder-margin (ours; 0 = off): a point whose walk down to the rings below lands on a return farther
  // from the sensor than it by more than this is not flat: it stands in front of the beam below (the side of
  // a car, a grass blade over the ground; gradient_field.cpp).
  double occluderMargin = 0.1;
  // m, seed-height-tolerance: besides [A]'s longest flat run on the seed ring, every flat run of at least
  // seed-min-run points whose mean height is within this of the longest run's seeds too (0: the longest
  // only). The longest run may lie in a pocket the growth cannot leave (between the robot's own body, whose
  // returns are noise, and a car parked beside it): the other runs around the sensor reach the rest.
  double seedHeightTolerance = 0.3;
  int seedMinRun = 8;  // points, seed-min-run: shortest extra seed run
  // m, plane-seed-tolerance (ours; 0 = off): after growth, flat runs of seed-min-run points on the higher
  // rings that growth did not reach seed too when they lie within this of the plane through the grown ground
  // (ground behind a car parked beside the sensor; region_growing.cpp).
  double planeSeedTolerance = 0.3;
  // plane-seed-sectors: ... or of the ground plane of their azimuth sector, one of this many (0: the scan's
  // plane only)
  int planeSeedSectors = 8;
  // far-seed-slope (ours; 0 = off): ... or when the nearest return below each of their points in its column
  // is ground, nearer the sensor, and within this slope (rise over horizontal distance) of it: hillsides
  // whose rings land farther apart than the edge limit (region_growing.cpp)
  double farSeedSlope = 0.3;
  double breakLambdaDeg = 10.0;  // deg, break-lambda: Borges-Aldon's lambda
  double rangeSigma = -1;        // m, range-sigma: sigma_r of the break-point test; < 0 = the preset's
  // break-iterations: passes of stage 3 at most. Each pass moves the ground one point further along a ring
  // past the boundary region growing stopped at (ground beside walls and under parked cars is reached so;
  // measured in docs/ground.md, tuning step 5).
  int breakIterations = 64;
  // m, break-max-step: a point joins by stage 3 only within this height of the ground around it
  double breakMaxStep = 0.2;
  // deg, break-max-face-slope: a point joins by stage 3 only when its segment to the ring below is less steep
  // than this. Along a wall the rings of a dense sensor are level lines a few cm apart, each within
  // break-max-step of the ring below it once that one joined: without this the joins climb the wall.
  double breakMaxFaceSlopeDeg = 45.0;
  // deg, break-max-foot-slope: ... and its segment to the ring above less steep than this. Where a ring meets
  // a wall it runs along the wall's foot, within break-max-step of the ground in front; the wall above is
  // what tells it apart (docs/ground.md, the foot test).
  double breakMaxFootSlopeDeg = 75.0;
  int maxObstacleRunPoints =
      64;  // max-obstacle-run-points: longest ring run stage 3 may take out as an obstacle
  // m, obstacle-min-rise (ours): ... whose highest return stands at least this far above the returns beside
  // it
  double obstacleMinRise = 0.2;
  double meanHeightThreshold = 0.15;  // m, mean-height-threshold
  int windowColumns = 41;             // window-columns of the mean-height window (odd)
  int windowRings = 3;                // window-rings of the mean-height window (odd)
  int meanHeightIterations = 8;       // mean-height-iterations: passes of stage 4 at most
  // deg, bank-max-slope (ours; 0 = off): after stage 4, up to bank-max-rings non-ground returns of a column
  // between two ground returns join when each lies farther out than the one below, no step is steeper than
  // this, and the chain does not rise and then fall: the sides of ditches and embankments (steep_banks.cpp)
  double bankMaxSlopeDeg = 45.0;
  int bankMaxRings = 8;           // bank-max-rings: returns (one per ring) a bank holds at most
  double segmentAngleDeg = 10.0;  // deg, segment-angle: depth_clustering's theta for joining neighbours
  // m, segment-collinear-tolerance (ours; 0 = off): ring neighbours that fail the angle test join when they
  // and the returns beside them lie evenly spaced on one line within this (a surface seen at a grazing angle)
  double segmentCollinearTolerance = 0.03;
  double segmentSpacingRatio = 1.5;  // segment-spacing-ratio: most uneven spacing of such a line
  // m, segment-setback (ours; 0 = off): neighbours across the rings that fail the angle test still join when
  // the upper one lies at most this much farther, set back above the lower one (line_runs.h: a car's cabin)
  double segmentSetback = 2.0;
  int minSegmentPoints = 10;  // min-segment-points: smaller components stay unsegmented (0)
};

// The range-image ground's parameters ([A] stages 1-4 and its graph; core/parameters.h), without its
// segments' segment-angle and min-segment-points. A preset's [ground] values reach `segment` and `map` too.
ParameterList rangeGroundParameters(RangeGroundParams& params);
// The range-image segments' parameters (`sieve ground`): depth_clustering's angle, the collinear and set-back
// joins, and the smallest segment.
ParameterList rangeSegmentParameters(RangeGroundParams& params);

// [A]'s naive baseline from the given parameters: gradient threshold and region growing from the seed ring
// only (no break points, no mean height evaluation, no plane seeds).
inline RangeGroundParams naiveBaseline(RangeGroundParams params) {
  params.adaptiveBreakPoints = false;
  params.meanHeightEvaluation = false;
  params.planeSeedTolerance = 0;
  params.farSeedSlope = 0;
  params.bankMaxSlopeDeg = 0;
  return params;
}

// What one frame's ground extraction did, stage by stage (points unless said).
struct RangeGroundStats {
  int rings = 0, columns = 0;  // the range image's size
  // seeds of stage 2, grown from them, joined and removed by stage 3's break points, joined by stage 4's
  // mean height, joined as steep banks
  std::size_t seeds = 0, grown = 0, joinedByBreakPoints = 0, removedByBreakPoints = 0, joinedByMeanHeight = 0,
              joinedByBanks = 0;
  // noise (self-hits, too near, invalid), ground, range-image segments, returns that shared a cell with a
  // nearer one
  std::size_t noise = 0, ground = 0, segments = 0, collisions = 0;
};

// How the points of a scan are organised into rings (organised cloud, ring field, KITTI order, or elevation
// angles against the sensor's beams). Throws UsageError when none applies (suggesting --method column).
ScanOrganisation organiseScan(const PointCloud& cloud, const SensorModel& sensor,
                              const std::string& fileForMessages);
// The same into `out`, reusing its buffers: the form for a stream of frames.
void organiseScan(const PointCloud& cloud, const SensorModel& sensor, const std::string& fileForMessages,
                  ScanOrganisation& out);

// The range-image ground of paper [A] for a spinning sensor's scans, one frame after another (the buffers
// are kept from frame to frame).
class RangeGroundSegmenter {
 public:
  explicit RangeGroundSegmenter(RangeGroundParams params);
  ~RangeGroundSegmenter();
  RangeGroundSegmenter(RangeGroundSegmenter&&) noexcept;
  RangeGroundSegmenter& operator=(RangeGroundSegmenter&&) noexcept;
  // classification per point: 2 ground, 1 non-ground, 7 noise (self-hits, closer than min-range, and invalid
  // points); segment per point: range-image component id (0 = none).
  void segment(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
               std::vector<std::uint8_t>& classification, std::vector<std::uint32_t>& segment);
  // The classification alone, without the range-image segments (for a caller that segments otherwise).
  void classify(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
                std::vector<std::uint8_t>& classification);
  const RangeGroundStats& stats() const { return stats_; }
  const RangeImage& image() const;
  // Per point, 1 when its gradient is below gradient-threshold (stage 1).
  const std::vector<std::uint8_t>& flat() const;
  // Every per-frame buffer, reused from frame to frame; defined in an internal header (not installed), named
  // here so that the stages' helper functions can take it.
  struct Workspace;

 private:
  void computeGradients(const PointCloud& cloud);
  void growRegion(const PointCloud& cloud);
  void seedUnreachedRuns(const PointCloud& cloud, int seedRing);
  void joinSteepBanks(const PointCloud& cloud);  // after stage 4 (ours, bank-max-slope)
  // Grows the ground from the points on the workspace's stack over edges to points below the gradient
  // threshold; the points it adds are appended to `grown` when given.
  std::size_t growFromStack(std::vector<std::int32_t>* grown = nullptr);
  void applyBreakPoints(const PointCloud& cloud, double sigma);
  void evaluateMeanHeight(const PointCloud& cloud);
  // Builds the window sums from the ground flags unless they are up to date.
  void buildGroundSums(const PointCloud& cloud);
  // Mean z of the ground points in the window-columns x window-rings window around a cell; false when none.
  bool groundMeanAround(int ring, int column, double& mean) const;
  void labelSegments(const PointCloud& cloud, const SensorModel& sensor, std::vector<std::uint32_t>& segment);

  // Syncs the window sums' Fenwick trees with ground (the workspace's) after `point` changed.
  void syncGroundSums(const PointCloud& cloud, std::int32_t point);

  RangeGroundParams params_;
  RangeGroundStats stats_;
  std::unique_ptr<Workspace> w_;
};

}  // namespace sieve

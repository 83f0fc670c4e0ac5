// The per-scan segmentation of `sieve segment` and `sieve map` as one library call: ground (the range image's
// [A] for a spinning sensor's scans with their rings, else [B]'s voxel columns), then [B]'s 3D voxel segments
// of the rest, joined across a spinning sensor's range-image neighbours (ring links, ring_links.h).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "../core/config.h"
#include "../core/parameters.h"
#include "../core/point_cloud.h"
#include "column_ground.h"
#include "range_ground.h"
#include "ring_links.h"

namespace sieve {

struct ScanSegmentationParams {
  // ground-method: auto (range when a spinning sensor's preset applies and the scan has its rings, else
  // column) | range | column
  std::string groundMethod = "auto";
  ColumnGroundParams columns;     // the voxel columns and segments (Algorithms 1-2)
  RangeGroundParams rangeGround;  // the range image's ground ([A])
  RingLinkParams ringLinks;       // links between range-image neighbours (0 distances: off)
};

// What `sieve segment` offers and a preset sets: the ground method, the columns' parameters (with
// min-segment-points), the range-image ground's and the ring links', each under its --help heading.
ParameterList scanSegmentationParameters(ScanSegmentationParams& params);
// The parameters `sieve segment` runs with under this preset and config file (either may be null): the
// defaults, then the preset's [segment] and range-ground [ground] values, then the file's; as the command
// takes them. The library caller's way to the presets' tuned values.
ScanSegmentationParams scanSegmentationParamsFor(const SensorModel* preset,
                                                 const ConfigFile* config = nullptr);

// Asks the memory limit (core/memory_limit.h) for what segmenting `cloud` takes: about 250 bytes a point at
// most (measured: 220 for a KITTI scan by the range image, 25 for a 1.1 M-point station by the columns, over
// what reading it took). Throws InputError naming the file.
void reserveForSegmentation(const PointCloud& cloud, const std::string& file);

// One per stream of frames (its buffers are reused); not shared between threads.
class ScanSegmenter {
 public:
  // `sensor`: the preset that applies (named or detected), or none. Throws UsageError for contradictory
  // parameters (--no-ground with ground-method range).
  ScanSegmenter(ScanSegmentationParams params, std::optional<SensorModel> sensor);
  ~ScanSegmenter();
  ScanSegmenter(ScanSegmenter&&) noexcept;
  ScanSegmenter& operator=(ScanSegmenter&&) noexcept;

  // Ground, noise and segments of one scan into `result` (classification 2 ground, 1 object, 7 noise or
  // invalid; segment ids 1..n with their summaries). Throws UsageError when ground-method range is asked of a
  // scan without rings.
  void segment(const PointCloud& cloud, const std::string& fileForMessages, ColumnGroundResult& result);

  // Whether the last scan's ground came from the range image.
  bool usedRangeGround() const { return usedRangeGround_; }
  const ScanSegmentationParams& params() const { return params_; }
  const std::optional<SensorModel>& sensor() const { return sensor_; }

 private:
  const SensorModel* organise(const PointCloud& cloud, const std::string& file);

  ScanSegmentationParams params_;
  std::optional<SensorModel> sensor_;
  struct Workspace;  // the per-frame buffers, reused from frame to frame (scan_segmenter.cpp)
  std::unique_ptr<Workspace> w_;
  bool usedRangeGround_ = false;
};

}  // namespace sieve

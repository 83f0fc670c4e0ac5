#include "scan_segmenter.h"

#include "../core/memory_limit.h"

#include "../core/errors.h"
#include "../core/log.h"

namespace sieve {

ScanSegmenter::ScanSegmenter(ScanSegmentationParams params, std::optional<SensorModel> sensor)
    : params_(std::move(params)), sensor_(std::move(sensor)) {
  if (params_.columns.noGround && params_.groundMethod == "range")
    throw UsageError("--no-ground clusters every point; it takes no --ground-method range");
  if (params_.groundMethod != "auto" && params_.groundMethod != "range" && params_.groundMethod != "column")
    throw UsageError("ground-method must be auto, range or column");
  // The ring links walk the same graph as the range ground, with its edge limits.
  params_.ringLinks.image = params_.rangeGround.image;
  // A single station's scan links are centred on the scanner.
  if (sensor_) params_.columns.scanLinks.origin = sensor_->extrinsicTranslation;
}

// The scan's rings, when a spinning sensor's preset applies and they can be found.
const SensorModel* ScanSegmenter::organise(const PointCloud& cloud, const std::string& file) {
  if (!sensor_ || sensor_->rings <= 0) {
    logDebug(file + ": no spinning sensor's preset fits, so no rings");
    return nullptr;
  }
  try {
    organiseScan(cloud, *sensor_, file, organisation_);
  } catch (const UsageError&) {
    logDebug(file + ": no ring structure");
    return nullptr;
  }
  return &*sensor_;
}

void reserveForSegmentation(const PointCloud& cloud, const std::string& file) {
  constexpr std::uint64_t kBytesPerPoint = 250;
  reserveMemory(kBytesPerPoint * cloud.size(), file,
                "segmenting its " + std::to_string(cloud.size()) + " points");
}

void ScanSegmenter::segment(const PointCloud& cloud, const std::string& file, ColumnGroundResult& result) {
  reserveForSegmentation(cloud, file);
  links_.clear();
  usedRangeGround_ = false;
  const RingLinkParams& ring = params_.ringLinks;
  const bool wantsLinks = ring.distance > 0 || ring.shadowDistance > 0;
  const SensorModel* sensor =
      wantsLinks || params_.groundMethod != "column" ? organise(cloud, file) : nullptr;
  if (params_.groundMethod == "range" && !sensor)
    throw UsageError(
        file +
        ": --ground-method range needs a spinning sensor's rings; give --sensor NAME|FILE, or use "
        "--ground-method column");
  // --no-ground clusters every point: no ground method runs.
  const bool byRange = sensor && params_.groundMethod != "column" && !params_.columns.noGround;
  if (byRange) {
    if (!rangeGround_) rangeGround_.emplace(params_.rangeGround);
    rangeGround_->classify(cloud, organisation_, *sensor, rangeClasses_);
    // The ground's own range image serves the ring links.
    findRingLinks(cloud, rangeGround_->image(), *sensor, ring, ringScratch_, links_);
    segmentByColumns(cloud, params_.columns, result, &links_, &rangeClasses_);
    usedRangeGround_ = true;
    return;
  }
  if (sensor && wantsLinks) findRingLinks(cloud, organisation_, *sensor, ring, ringScratch_, links_);
  segmentByColumns(cloud, params_.columns, result, &links_);
}

}  // namespace sieve

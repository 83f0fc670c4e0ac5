#include "scan_segmenter.h"

#include "../core/memory_limit.h"

#include "../core/errors.h"
#include "../core/log.h"

namespace sieve {

// The buffers one stream of frames reuses: the organisation into rings, the range ground (built at the first
// scan that needs it), the ring links and their scratch, the range ground's classes.
struct ScanSegmenter::Workspace {
  std::optional<RangeGroundSegmenter> rangeGround;
  ScanOrganisation organisation;
  RingLinkScratch ringScratch;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
  std::vector<std::uint8_t> rangeClasses;
};

ScanSegmenter::~ScanSegmenter() = default;
ScanSegmenter::ScanSegmenter(ScanSegmenter&&) noexcept = default;
ScanSegmenter& ScanSegmenter::operator=(ScanSegmenter&&) noexcept = default;

ScanSegmenter::ScanSegmenter(ScanSegmentationParams params, std::optional<SensorModel> sensor)
    : params_(std::move(params)), sensor_(std::move(sensor)), w_(std::make_unique<Workspace>()) {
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
    organiseScan(cloud, *sensor_, file, w_->organisation);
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
  w_->links.clear();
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
    if (!w_->rangeGround) w_->rangeGround.emplace(params_.rangeGround);
    w_->rangeGround->classify(cloud, w_->organisation, *sensor, w_->rangeClasses);
    // The ground's own range image serves the ring links.
    findRingLinks(cloud, w_->rangeGround->image(), *sensor, ring, w_->ringScratch, w_->links);
    segmentByColumns(cloud, params_.columns, result, &w_->links, &w_->rangeClasses);
    usedRangeGround_ = true;
    return;
  }
  if (sensor && wantsLinks) findRingLinks(cloud, w_->organisation, *sensor, ring, w_->ringScratch, w_->links);
  segmentByColumns(cloud, params_.columns, result, &w_->links);
}

}  // namespace sieve

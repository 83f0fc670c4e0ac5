// The stage order of docs/ground.md "Stages": organise, graph, gradient field, region growing, adaptive break
// points, mean height evaluation; then (ours) steep banks, labels and range-image segments.
#include "range_ground.h"
#include "range_ground_workspace.h"

#include <limits>

#include <cmath>

#include "../core/angles.h"
#include "../core/classes.h"
#include "../core/errors.h"
#include "../range/scan_structure.h"

namespace sieve {

namespace {

float sensorElevation(const Point3f& p, const SensorModel& sensor) {
  const double x = p.x - sensor.extrinsicTranslation[0], y = p.y - sensor.extrinsicTranslation[1],
               z = p.z - sensor.extrinsicTranslation[2];
  return float(std::atan2(z, std::hypot(x, y)));
}

}  // namespace

// A crop of a KITTI-ordered scan (the camera-view `velodyne_reduced` files of SECOND and OpenPCDet: the
// HDL-64E cut to the camera's field of view, its lowest beams gone) keeps whole lines of fewer rings. The
// lines still tell the rings apart; which beams they are follows from their mean elevations, matched to the
// preset's beams at the best offset. At least a quarter of the beams must remain.
namespace {
bool partialKittiOrderRings(const PointCloud& cloud, const SensorModel& sensor,
                            std::vector<std::uint16_t>& ring) {
  if (!kittiOrderRings(cloud, 0, ring)) return false;
  int lines = 0;
  for (auto r : ring) lines = std::max(lines, int(r) + 1);
  if (lines >= sensor.rings || 4 * lines < sensor.rings) return false;
  std::vector<double> sum(std::size_t(lines), 0.0);
  std::vector<std::size_t> count(std::size_t(lines), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (isValidPoint(cloud.points[i])) {
      sum[ring[i]] += double(sensorElevation(cloud.points[i], sensor)) * 180.0 / kPi;  // deg, as the beams
      ++count[ring[i]];
    }
  int bestOffset = 0;
  double bestError = std::numeric_limits<double>::infinity();
  for (int offset = 0; offset + lines <= sensor.rings; ++offset) {
    double error = 0;
    for (int r = 0; r < lines; ++r)
      if (count[std::size_t(r)])
        error += std::abs(sum[std::size_t(r)] / double(count[std::size_t(r)]) -
                          sensor.elevationDeg[std::size_t(r + offset)]);
    if (error < bestError) {
      bestError = error;
      bestOffset = offset;
    }
  }
  // The lines must sit on the beams (within half the mean beam gap on average), or this is no crop of a
  // KITTI-ordered scan but some other order that happens to cross azimuth 0 a few dozen times.
  const double meanGap = (sensor.elevationDeg.back() - sensor.elevationDeg.front()) / (sensor.rings - 1);
  if (bestError / lines > 0.5 * meanGap) return false;
  for (auto& r : ring) r = std::uint16_t(r + bestOffset);
  return true;
}
}  // namespace

void organiseScan(const PointCloud& cloud, const SensorModel& sensor, const std::string& file,
                  ScanOrganisation& o) {
  // o.ring keeps its capacity from frame to frame (assign, not a new vector).
  o.rings = 0;
  o.organised = false;
  o.width = 0;
  if (cloud.isOrganised()) {
    o.organised = true;
    o.width = cloud.width;
    o.rings = int(cloud.height);
    // Rows may be stored top beam first: compare the mean elevations of the first and the last row.
    auto meanElevation = [&](std::uint32_t row) {
      double sum = 0;
      int count = 0;
      for (std::uint32_t c = 0; c < cloud.width; ++c) {
        const Point3f& p = cloud.points[std::size_t(row) * cloud.width + c];
        if (!isValidPoint(p)) continue;
        sum += sensorElevation(p, sensor);
        ++count;
      }
      return count ? sum / count : 0.0;
    };
    const bool topFirst = meanElevation(0) > meanElevation(cloud.height - 1);
    o.ring.resize(cloud.size());
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const std::uint32_t row = std::uint32_t(i / cloud.width);
      o.ring[i] = std::uint16_t(topFirst ? cloud.height - 1 - row : row);
    }
    return;
  }
  if (!cloud.ring.empty()) {
    o.ring.assign(cloud.ring.begin(), cloud.ring.end());
    int maxRing = 0;
    for (auto r : o.ring) maxRing = std::max(maxRing, int(r));
    o.rings = std::max(maxRing + 1, sensor.rings);
    return;
  }
  if (sensor.pointOrder == "kitti") {
    if (kittiOrderRings(cloud, sensor.rings, o.ring)) {
      o.rings = sensor.rings;
      return;
    }
    if (partialKittiOrderRings(cloud, sensor, o.ring)) {
      o.rings = sensor.rings;
      return;
    }
  }
  if (sensor.rings > 0 && elevationFit(cloud, sensor) >= 0.5) {
    elevationRings(cloud, sensor, o.ring);
    o.rings = sensor.rings;
    return;
  }
  throw UsageError(file + ": no ring structure, and the points do not sit on the beams of sensor '" +
                   sensor.name + "'; use --method column for clouds without rings");
}

ScanOrganisation organiseScan(const PointCloud& cloud, const SensorModel& sensor, const std::string& file) {
  ScanOrganisation o;
  organiseScan(cloud, sensor, file, o);
  return o;
}

RangeGroundSegmenter::RangeGroundSegmenter(RangeGroundParams params)
    : params_(std::move(params)), w_(std::make_unique<Workspace>()) {}
RangeGroundSegmenter::~RangeGroundSegmenter() = default;
RangeGroundSegmenter::RangeGroundSegmenter(RangeGroundSegmenter&&) noexcept = default;
RangeGroundSegmenter& RangeGroundSegmenter::operator=(RangeGroundSegmenter&&) noexcept = default;

const RangeImage& RangeGroundSegmenter::image() const {
  return w_->image;
}
const std::vector<std::uint8_t>& RangeGroundSegmenter::flat() const {
  return w_->flat;
}

void RangeGroundSegmenter::segment(const PointCloud& cloud, const ScanOrganisation& organisation,
                                   const SensorModel& sensor, std::vector<std::uint8_t>& classification,
                                   std::vector<std::uint32_t>& segment) {
  classify(cloud, organisation, sensor, classification);
  labelSegments(cloud, sensor, segment);
}

void RangeGroundSegmenter::classify(const PointCloud& cloud, const ScanOrganisation& organisation,
                                    const SensorModel& sensor, std::vector<std::uint8_t>& classification) {
  const std::size_t n = cloud.size();
  stats_ = {};
  markUsablePoints(cloud, sensor, w_->usable, &w_->horizontal);
  buildRangeImage(cloud, organisation, w_->usable, sensor, params_.image, w_->image);
  stats_.rings = w_->image.rings;
  stats_.columns = w_->image.columns;
  stats_.collisions = w_->image.collisions;
  computeGradients(cloud);
  growRegion(cloud);
  if (params_.adaptiveBreakPoints)
    applyBreakPoints(cloud, params_.rangeSigma >= 0 ? params_.rangeSigma : sensor.rangeNoiseSigma);
  if (params_.meanHeightEvaluation) evaluateMeanHeight(cloud);
  if (params_.bankMaxSlopeDeg > 0) joinSteepBanks(cloud);
  // Points that lost their cell follow the cell's point when they are at its height.
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t cell = w_->image.pointCell[i];
    if (cell < 0 || w_->image.holds(std::int32_t(i))) continue;
    const std::int32_t owner = w_->image.cellPoint[std::size_t(cell)];
    if (owner >= 0 && w_->ground[std::size_t(owner)] &&
        std::abs(cloud.points[i].z - cloud.points[std::size_t(owner)].z) < 0.1f)
      w_->ground[i] = 1;
  }
  classification.assign(n, code(PointClass::Noise));
  for (std::size_t i = 0; i < n; ++i) {
    if (!w_->usable[i]) {
      ++stats_.noise;
      continue;
    }
    classification[i] = w_->ground[i] ? code(PointClass::Ground) : code(PointClass::Unclassified);
    stats_.ground += w_->ground[i];
  }
}

}  // namespace sieve

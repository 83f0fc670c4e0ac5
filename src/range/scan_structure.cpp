#include "scan_structure.h"

#include "range_image.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "../core/angles.h"
#include "../core/log.h"

namespace sieve {

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + long(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// Transform from the cloud's (base) frame into the sensor frame: the inverse of the preset extrinsic.
Eigen::Isometry3d baseToSensor(const SensorModel& sensor) {
  const double d = kPi / 180.0;
  Eigen::Matrix3d r = (Eigen::AngleAxisd(sensor.extrinsicRpyDeg[2] * d, Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(sensor.extrinsicRpyDeg[1] * d, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(sensor.extrinsicRpyDeg[0] * d, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
  Eigen::Isometry3d sensorToBase = Eigen::Isometry3d::Identity();
  sensorToBase.linear() = r;
  sensorToBase.translation() = Eigen::Vector3d(sensor.extrinsicTranslation[0], sensor.extrinsicTranslation[1],
                                               sensor.extrinsicTranslation[2]);
  return sensorToBase.inverse();
}

}  // namespace

const char* ringSourceName(RingSource source) {
  switch (source) {
    case RingSource::None:
      return "none";
    case RingSource::Organised:
      return "organised";
    case RingSource::RingField:
      return "ring field";
    case RingSource::KittiOrder:
      return "KITTI point order";
    case RingSource::Elevation:
      return "elevation angles";
  }
  return "none";
}

bool kittiOrderRings(const PointCloud& cloud, int expectedRings, std::vector<std::uint16_t>& ring) {
  // A line needs this many valid points before a wrap counts, so jitter around azimuth 0 at a line's start
  // does not split it.
  constexpr std::size_t kMinLinePoints = 64;
  ring.resize(cloud.size());  // line numbers first, then turned into rings (KITTI stores the top beam first)
  std::uint32_t current = 0;
  std::size_t pointsInLine = 0;
  double previous = 0;
  bool havePrevious = false;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (isValidPoint(p)) {
      const double az = fastAtan2(p.y, p.x);
      if (havePrevious && previous < 0 && az >= 0 && az - previous < kPi / 2 &&
          pointsInLine >= kMinLinePoints) {
        if (++current > 65534) return false;
        pointsInLine = 0;
      }
      previous = az;
      havePrevious = true;
      ++pointsInLine;
    }
    ring[i] = std::uint16_t(current);
  }
  const int lines = int(current) + 1;
  if (cloud.empty() || (expectedRings > 0 && lines != expectedRings)) return false;
  for (auto& r : ring) r = std::uint16_t(lines - 1 - int(r));
  return true;
}

std::vector<std::uint16_t> kittiOrderRings(const PointCloud& cloud, int expectedRings) {
  std::vector<std::uint16_t> ring;
  if (!kittiOrderRings(cloud, expectedRings, ring)) ring.clear();
  return ring;
}

double elevationFit(const PointCloud& cloud, const SensorModel& sensor) {
  const auto& beams = sensor.elevationDeg;
  if (sensor.rings <= 0 || beams.size() < 2) return 0;
  const Eigen::Isometry3d toSensor = baseToSensor(sensor);
  // A point fits when it lies within a quarter of the local beam gap of a beam. Points spread evenly in
  // elevation would fit half the time, so the same count around the midpoints between beams is subtracted:
  // a real scan of this sensor scores near 1, anything else near 0.
  std::size_t valid = 0;
  long long score = 0;
  // 10,000 points spread over the cloud: the score's standard error is then about 0.01 against the 0.5 it is
  // judged by. Detection fits every preset, and `segment` detects on every run without --sensor (50,000
  // points a preset took 35 ms of a 1.4 M-point station's run).
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 10000);
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    const auto& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    Eigen::Vector3d q = toSensor * Eigen::Vector3d(p.x, p.y, p.z);
    const double horizontal = std::hypot(q.x(), q.y());
    // Close returns are often the vehicle itself, and there the offsets of the beam origins from the sensor
    // centre bend the apparent elevations.
    constexpr double kMinHorizontalRange = 3.0;  // m
    if (horizontal < kMinHorizontalRange) continue;
    const double elevation = std::atan2(q.z(), horizontal) * 180.0 / kPi;
    ++valid;
    std::size_t k = std::size_t(std::lower_bound(beams.begin(), beams.end(), elevation) - beams.begin());
    if (k == beams.size() || (k > 0 && elevation - beams[k - 1] < beams[k] - elevation))
      k = k == 0 ? 0 : k - 1;
    const double gapBelow = k > 0 ? beams[k] - beams[k - 1] : beams[k + 1] - beams[k];
    const double gapAbove = k + 1 < beams.size() ? beams[k + 1] - beams[k] : gapBelow;
    const double offset = elevation - beams[k];
    const double gap = offset < 0 ? gapBelow : gapAbove;
    const double distance = std::abs(offset);
    if (distance > gap) continue;  // outside the sensor's field of view
    if (distance <= 0.25 * gap)
      ++score;
    else
      --score;  // the nearest beam is at most half a gap away: this is the band around the midpoint
  }
  return valid ? std::max(0.0, double(score) / double(valid)) : 0;
}

BeamCoverage beamCoverage(const PointCloud& cloud, const SensorModel& sensor) {
  BeamCoverage c;
  const auto& beams = sensor.elevationDeg;
  if (sensor.rings <= 0 || beams.size() < 2) return c;
  const Eigen::Isometry3d toSensor = baseToSensor(sensor);
  std::vector<std::size_t> onBeam(beams.size(), 0);
  std::set<std::array<std::int64_t, 3>> distinct;  // sampled points, by centimetre
  std::size_t sampled = 0;
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 10000);  // as elevationFit
  for (std::size_t i = 0; i < cloud.size(); i += stride) {
    const auto& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    distinct.insert({std::int64_t(std::floor(p.x * 100.0)), std::int64_t(std::floor(p.y * 100.0)),
                     std::int64_t(std::floor(p.z * 100.0))});
    const Eigen::Vector3d q = toSensor * Eigen::Vector3d(p.x, p.y, p.z);
    const double elevation = std::atan2(q.z(), std::hypot(q.x(), q.y())) * 180.0 / kPi;
    std::size_t k = std::size_t(std::lower_bound(beams.begin(), beams.end(), elevation) - beams.begin());
    if (k == beams.size() || (k > 0 && elevation - beams[k - 1] < beams[k] - elevation))
      k = k == 0 ? 0 : k - 1;
    const double gap = k + 1 < beams.size() ? beams[k + 1] - beams[k] : beams[k] - beams[k - 1];
    ++sampled;
    if (std::abs(elevation - beams[k]) <= 0.25 * gap) ++onBeam[k];
  }
  // A beam counts as covered with a share of the samples that a scan's emptier rings still reach: a twentieth
  // of an even share, and at least 2 points.
  const std::size_t needed = std::max<std::size_t>(2, sampled / (20 * beams.size()));
  for (std::size_t n : onBeam) c.ringsCovered += n >= needed;
  c.fraction = double(c.ringsCovered) / double(beams.size());
  c.distinctPoints = distinct.size();
  return c;
}

void elevationRings(const PointCloud& cloud, const SensorModel& sensor, std::vector<std::uint16_t>& ring) {
  const auto& beams = sensor.elevationDeg;
  ring.assign(cloud.size(), 0);
  if (beams.empty()) return;
  const Eigen::Isometry3d toSensor = baseToSensor(sensor);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    Eigen::Vector3d q = toSensor * Eigen::Vector3d(p.x, p.y, p.z);
    const double elevation = std::atan2(q.z(), std::hypot(q.x(), q.y())) * 180.0 / kPi;
    std::size_t k = std::size_t(std::lower_bound(beams.begin(), beams.end(), elevation) - beams.begin());
    if (k == beams.size() || (k > 0 && elevation - beams[k - 1] < beams[k] - elevation))
      k = k == 0 ? 0 : k - 1;
    ring[i] = std::uint16_t(k);
  }
}

std::vector<std::uint16_t> elevationRings(const PointCloud& cloud, const SensorModel& sensor) {
  std::vector<std::uint16_t> ring;
  elevationRings(cloud, sensor, ring);
  return ring;
}

ScanStructure analyseScanStructure(const PointCloud& cloud, const std::vector<SensorModel>& presets) {
  ScanStructure s;
  std::vector<std::uint16_t> ring;
  if (cloud.isOrganised()) {
    s.source = RingSource::Organised;
    s.rings = int(cloud.height);
    s.columns = int(cloud.width);
  } else if (!cloud.ring.empty()) {
    s.source = RingSource::RingField;
    ring = cloud.ring;
  } else {
    for (const auto& preset : presets)
      if (preset.pointOrder == "kitti") {
        ring = kittiOrderRings(cloud, preset.rings);
        if (!ring.empty()) {
          s.source = RingSource::KittiOrder;
          break;
        }
      }
  }
  // The sensor first when the point order told nothing: then its beams give the rings.
  auto pickSensor = [&] {
    double bestFit = 0;
    for (const auto& preset : presets) {
      if (preset.rings <= 0) continue;
      // A ring field may miss its top rings (nothing above the horizon returned): any preset with at least
      // as many beams qualifies, and its elevations decide. An equal count is strong evidence by itself
      // (organised clouds may sit in another frame).
      if (s.rings > 0 &&
          (s.source == RingSource::RingField ? preset.rings < s.rings : preset.rings != s.rings))
        continue;
      double fitValue = elevationFit(cloud, preset);
      if (s.rings > 0 && preset.rings == s.rings) fitValue = std::max(fitValue, 0.5);
      // Points on one or two beams fit them perfectly (a stem slice, a thousand copies of a point): a
      // preset is a fit only when the points cover at least a quarter of its beams (a real HDL-32E scan
      // with an inexact table covers half), and never from fewer than
      // kMinDistinctPoints distinct points. With rings known from the file, their count decides instead.
      if (fitValue <= bestFit) continue;  // coverage is a second pass over the samples: only for a better fit
      const BeamCoverage coverage = beamCoverage(cloud, preset);
      const bool covered = s.rings > 0 || coverage.fraction >= 0.25;
      if (coverage.distinctPoints < kMinDistinctPoints || !covered) continue;
      bestFit = fitValue;
      s.sensor = preset.name;
      s.ringsCovered = coverage.ringsCovered;
      s.presetRings = preset.rings;
    }
    // A score below 0.5 is no fit.
    if (bestFit < 0.5) s.sensor.clear();
    s.elevationFit = s.sensor.empty() ? 0 : bestFit;
  };
  if (s.source == RingSource::None) {
    pickSensor();
    for (const auto& preset : presets)
      if (!s.sensor.empty() && preset.name == s.sensor) {
        s.source = RingSource::Elevation;
        ring = elevationRings(cloud, preset);
      }
  }
  if (!ring.empty()) {
    std::map<std::uint16_t, int> perRing;
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if (isValidPoint(cloud.points[i])) ++perRing[ring[i]];
    std::vector<double> counts;
    for (const auto& [r, c] : perRing) counts.push_back(c);
    s.rings = perRing.empty() ? 0 : int(perRing.rbegin()->first) + 1;
    s.columns = int(median(counts));
    std::vector<float> azimuth(cloud.size(), 0.0f);
    std::vector<std::uint8_t> valid(cloud.size(), 0);
    for (std::size_t i = 0; i < cloud.size(); ++i)
      if ((valid[i] = isValidPoint(cloud.points[i])))
        azimuth[i] = fastAtan2(cloud.points[i].y, cloud.points[i].x);
    s.azimuthStepDeg = medianAzimuthStep(azimuth, ring, valid) * 180.0 / kPi;
  }
  if (s.source != RingSource::Elevation) pickSensor();
  return s;
}

namespace {

// The 99th percentile of the points per occupied 2 m cell seen from above, over their median: about 2 for an
// airborne strip (even density), hundreds for a station (density falls with the square of the range).
double densityPeakRatio(const PointCloud& cloud, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  double cell = 2.0;  // m
  while ((hi.x() - lo.x()) / cell * (hi.y() - lo.y()) / cell > 4e6) cell *= 2;
  const auto nx = std::size_t((hi.x() - lo.x()) / cell) + 1, ny = std::size_t((hi.y() - lo.y()) / cell) + 1;
  std::vector<std::uint32_t> counts(nx * ny, 0);
  for (const auto& p : cloud.points)
    if (isValidPoint(p))
      ++counts[std::size_t((p.y - lo.y()) / cell) * nx + std::size_t((p.x - lo.x()) / cell)];
  std::vector<std::uint32_t> occupied;
  for (std::uint32_t c : counts)
    if (c) occupied.push_back(c);
  if (occupied.empty()) return 0;
  const auto at = [&](double q) {
    auto nth = occupied.begin() + std::ptrdiff_t(q * double(occupied.size() - 1));
    std::nth_element(occupied.begin(), nth, occupied.end());
    return double(*nth);
  };
  const double median = at(0.5);
  return at(0.99) / median;
}

}  // namespace

StaticPresetGuess guessStaticPreset(const PointCloud& cloud) {
  StaticPresetGuess guess;
  std::size_t valid = 0;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
  for (const auto& p : cloud.points)
    if (isValidPoint(p)) {
      ++valid;
      lo = lo.cwiseMin(Eigen::Vector3d(p.x, p.y, p.z));
      hi = hi.cwiseMax(Eigen::Vector3d(p.x, p.y, p.z));
    }
  if (valid < kMinDistinctPoints) {
    // Too few to tell anything, but a trivial cloud still gets its trivial ground: the voxel columns take
    // any cloud.
    guess = {"tls", "only " + std::to_string(valid) +
                        " valid points, too few to tell the sensor: the voxel columns, which take any cloud"};
    return guess;
  }
  auto metres = [](double v) { return std::to_string(int(std::lround(v))) + " m"; };
  if (const ExtraField* angle = cloud.findExtra("scan_angle")) {
    const bool any = std::any_of(angle->values.begin(), angle->values.end(), [](double a) { return a != 0; });
    if (any) {
      guess = {"als", "the LAS scan angles are an airborne scanner's"};
      return guess;
    }
  }
  const double width = std::min(hi.x() - lo.x(), hi.y() - lo.y()), height = hi.z() - lo.z();
  const double evenness = densityPeakRatio(cloud, lo, hi);
  if (width >= kMinAirborneWidth && height <= kMaxAirborneHeightRatio * width &&
      evenness <= kMaxAirborneDensityRatio) {
    guess = {"als", "nadir geometry: " + metres(hi.x() - lo.x()) + " x " + metres(hi.y() - lo.y()) +
                        " across, " + metres(height) + " high, evenly dense from above"};
    return guess;
  }
  guess = {"tls", "no beams and no airborne geometry (" + metres(hi.x() - lo.x()) + " x " +
                      metres(hi.y() - lo.y()) + " across, " + metres(height) + " high): a station or a plot"};
  return guess;
}

std::optional<SensorModel> detectSensorPreset(const PointCloud& cloud, const std::string& file) {
  const ScanStructure s = analyseScanStructure(cloud, loadAllSensorPresets());
  std::string name = s.sensor;
  if (name.empty()) {
    // No spinning sensor's beams: the airborne or the terrestrial preset, said with the reason.
    const StaticPresetGuess guess = guessStaticPreset(cloud);
    if (guess.preset.empty()) return std::nullopt;
    name = guess.preset;
    logInfo(file + ": no spinning sensor's beams; taking the " + name + " preset (" + guess.reason +
            "); give --sensor to choose");
  } else {
    logDebug(file + ": sensor " + s.sensor + " detected");
  }
  return loadSensorPreset(name);
}

}  // namespace sieve

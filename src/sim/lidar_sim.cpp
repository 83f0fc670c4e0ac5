#include "lidar_sim.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <thread>

#include "../core/angles.h"

namespace sieve::sim {

namespace {

std::uint32_t label(std::uint16_t semantic, std::uint32_t instance) {
  return std::uint32_t(semantic) | (instance << 16);
}

// Intensity in raw units 0..255: material reflectivity times the cosine of the incidence angle, with a little
// noise, as a real return's would be.
float intensityOf(const RayHit& hit, const Eigen::Vector3d& direction, std::uint64_t key) {
  const double cosine = std::abs(hit.normal.dot(direction));
  const double value = 255.0 * hit.reflectivity * (0.3 + 0.7 * cosine) + 3.0 * gaussian(key);
  return float(std::clamp(std::round(value), 0.0, 255.0));
}

struct Return {
  bool valid = false;
  Point3f point;
  float intensity = 0;
  double time = 0;
  std::uint32_t label = 0;
  std::uint8_t asprs =
      0;  // Sieve class of the truth (bushes are 3, which the SemanticKITTI label cannot say)
};

}  // namespace

int columnsForRate(const SensorModel& sensor, double rateHz) {
  const auto& rates = sensor.simulationRatesHz;
  const auto& columns = sensor.simulationColumns;
  for (std::size_t k = 0; k < rates.size() && k < columns.size(); ++k)
    if (std::abs(rates[k] - rateHz) < 1e-9) return columns[k];
  if (!rates.empty() && !columns.empty())
    return std::max(16, int(std::lround(columns[0] * rates[0] / rateHz)));
  return std::max(16, int(std::lround(3600.0 / rateHz)));
}

namespace {

// The robot's body, slightly inside the preset's self-hit box so that its returns fall in that box.
Primitive robotBody(const SensorModel& sensor) {
  Primitive robot;
  Eigen::Vector3d lo(sensor.selfHitMin[0], sensor.selfHitMin[1], sensor.selfHitMin[2]);
  Eigen::Vector3d hi(sensor.selfHitMax[0], sensor.selfHitMax[1], sensor.selfHitMax[2]);
  robot.shape = Shape::Box;
  robot.center = 0.5 * (lo + hi);
  robot.halfSize = (0.5 * (hi - lo)).array() - 0.05;
  return robot;
}

// One beam (direction `dir` in the sensor frame, fired at `time`) into r: the robot's body first, else the
// scene; left invalid for a miss or a range the hardware does not return.
[[gnu::always_inline]] inline void fireBeam(const RayCaster& caster, const SensorModel& sensor,
                                            const Primitive* body, const Eigen::Matrix3d& rotation,
                                            const Eigen::Vector3d& origin, const Eigen::Vector3d& dir,
                                            double time, std::uint64_t key, Return& r) {
  RayHit hit;
  double t;
  Eigen::Vector3d n;
  if (body && intersectPrimitive(*body, Eigen::Vector3d::Zero(), dir, t, n)) {
    hit.hit = true;
    hit.range = t;
    hit.normal = n;
    hit.semanticId = 1;  // outlier: the robot itself
    hit.reflectivity = 0.5f;
  } else {
    hit = caster.cast(origin, rotation * dir, sensor.maxRange + 1.0, key, time);
    if (hit.hit) hit.normal = rotation.transpose() * hit.normal;
  }
  if (!hit.hit) return;
  const double range = hit.range + sensor.rangeNoiseSigma * gaussian(key ^ 0x9E3779B97F4A7C15ULL);
  // The hardware returns from 0.3 m on; the preset's min-range is a processing cut, so self-hits do appear.
  constexpr double kHardwareMinRange = 0.3;  // m
  if (range < kHardwareMinRange || range > sensor.maxRange) return;
  const Eigen::Vector3d p = range * dir;
  r.valid = true;
  r.point = {float(p.x()), float(p.y()), float(p.z())};
  r.intensity = intensityOf(hit, dir, key ^ 0x632BE59BD9B4E019ULL);
  r.label = label(hit.semanticId, hit.instanceId);
  r.asprs = hit.semanticId == 1 ? std::uint8_t(7) : hit.asprsClass;
}

// The grid's returns (ring-major) in the storage order: firing, ring (odd rings reversed when asked),
// organised (invalid returns kept as zero padding) or kitti (top ring first).
void storeReturns(const std::vector<Return>& grid, int rings, int columns, const SpinningOptions& options,
                  double start, SimulatedScan& scan) {
  PointCloud& cloud = scan.cloud;
  const bool organised = options.order == "organised";
  auto emit = [&](const Return& r, int ring) {
    if (!r.valid && !organised) return;
    cloud.points.push_back(r.valid ? r.point : Point3f{0, 0, 0});
    cloud.intensity.push_back(r.intensity);
    cloud.ring.push_back(std::uint16_t(ring));
    cloud.time.push_back(r.time - start);
    scan.labels.push_back(r.valid ? r.label : 0);
    scan.truthClass.push_back(r.valid ? r.asprs : 0);
  };
  if (options.order == "firing") {
    for (int c = 0; c < columns; ++c)
      for (int k = 0; k < rings; ++k) emit(grid[std::size_t(k) * columns + c], k);
  } else if (options.order == "ring" || options.order == "organised") {
    for (int k = 0; k < rings; ++k)
      for (int c = 0; c < columns; ++c) {
        const bool reversed = options.reverseAlternateLines && options.order == "ring" && k % 2 == 1;
        emit(grid[std::size_t(k) * columns + (reversed ? columns - 1 - c : c)], k);
      }
    if (organised) {
      cloud.width = std::uint32_t(columns);
      cloud.height = std::uint32_t(rings);
    }
  } else if (options.order == "kitti") {
    for (int k = rings - 1; k >= 0; --k)
      for (int c = 0; c < columns; ++c) emit(grid[std::size_t(k) * columns + c], k);
  } else {
    throw std::invalid_argument("point order must be firing, ring, kitti or organised");
  }
}

}  // namespace

SimulatedScan simulateSpinningScan(const Scene& scene, const RayCaster& caster,
                                   const SpinningOptions& options, int frame, std::uint64_t seed) {
  const SensorModel& sensor = options.sensor;
  const int rings = sensor.rings, columns = options.columns;
  const double period = 1.0 / options.rateHz;
  const double start = frame * period;
  const double step = 2 * kPi / columns;
  // KITTI stores each ring counter-clockwise from azimuth ~0; the firing presets turn as the preset says.
  const bool clockwise = options.order == "kitti" ? false : sensor.azimuthClockwise;
  std::vector<Return> grid(std::size_t(rings) * columns);
  std::optional<Primitive> robot;
  if (options.selfHits && sensor.hasSelfHitBox) robot = robotBody(sensor);
  for (int c = 0; c < columns; ++c) {
    const double time = start + period * c / columns;
    const double azimuth = clockwise ? -c * step : c * step;
    const Eigen::Matrix4d pose = scene.sensorPose(time);
    const Eigen::Matrix3d rotation = pose.topLeftCorner<3, 3>();
    const Eigen::Vector3d origin = pose.topRightCorner<3, 1>();
    for (int k = 0; k < rings; ++k) {
      const double e = sensor.elevationDeg[std::size_t(k)] * kDegToRad;
      // Beams of one firing fire one after another (the preset's firing table): the head turns meanwhile.
      const double delay =
          sensor.firingOffsetsUs.empty() ? 0.0 : sensor.firingOffsetsUs[std::size_t(k)] * 1e-6;
      const double beamAzimuth = azimuth + (clockwise ? -1.0 : 1.0) * 2 * kPi * options.rateHz * delay;
      const Eigen::Vector3d dir(std::cos(e) * std::cos(beamAzimuth), std::cos(e) * std::sin(beamAzimuth),
                                std::sin(e));
      const std::uint64_t key = mixBits(
          seed ^ mixBits(std::uint64_t(frame) * 1000003ULL + std::uint64_t(c) * 4099ULL + std::uint64_t(k)));
      Return& r = grid[std::size_t(k) * columns + c];
      r.time = time + delay;
      if (uniform01(key ^ 0xD1B54A32D192ED03ULL) < options.dropout) continue;
      fireBeam(caster, sensor, robot ? &*robot : nullptr, rotation, origin, dir, time + delay, key, r);
    }
  }
  SimulatedScan scan;
  scan.referenceTime = start;
  scan.referencePose = scene.sensorPose(start);
  storeReturns(grid, rings, columns, options, start, scan);
  return scan;
}

SimulatedScan simulateTerrestrialScan(const Scene& scene, const RayCaster& caster,
                                      const TerrestrialOptions& options, std::uint64_t seed) {
  return simulateTerrestrialScan(caster, options, seed, scene.sensorPose(0.0));
}

SimulatedScan simulateTerrestrialScan(const RayCaster& caster, const TerrestrialOptions& options,
                                      std::uint64_t seed, const Eigen::Matrix4d& pose) {
  SimulatedScan scan;
  scan.referencePose = pose;
  const Eigen::Matrix3d rotation = scan.referencePose.topLeftCorner<3, 3>();
  const Eigen::Vector3d origin = scan.referencePose.topRightCorner<3, 1>();
  const int columns = int(std::lround(360.0 / options.azimuthStepDeg));
  const int rows =
      int(std::lround((options.maxElevationDeg - options.minElevationDeg) / options.elevationStepDeg)) + 1;
  // Columns are cast in parallel into a grid, then emitted in scan order, so the output does not depend on
  // the thread count.
  std::vector<Return> grid(std::size_t(columns) * rows);
  auto castColumns = [&](int first, int last) {
    for (int c = first; c < last; ++c) {
      const double azimuth = c * options.azimuthStepDeg * kDegToRad;
      for (int row = 0; row < rows; ++row) {
        const double e = (options.minElevationDeg + row * options.elevationStepDeg) * kDegToRad;
        const Eigen::Vector3d dir(std::cos(e) * std::cos(azimuth), std::cos(e) * std::sin(azimuth),
                                  std::sin(e));
        const std::uint64_t key = mixBits(seed ^ mixBits(std::uint64_t(c) * 100003ULL + std::uint64_t(row)));
        RayHit hit = caster.cast(origin, rotation * dir, options.maxRange, key);
        if (!hit.hit || hit.range < 0.5) continue;
        const double range = hit.range + options.rangeNoiseSigma * gaussian(key ^ 0x9E3779B97F4A7C15ULL);
        const Eigen::Vector3d p = range * dir;
        Return& r = grid[std::size_t(c) * rows + row];
        r.valid = true;
        r.point = {float(p.x()), float(p.y()), float(p.z())};
        r.intensity = intensityOf(hit, rotation * dir, key ^ 0x632BE59BD9B4E019ULL);
        r.label = label(hit.semanticId, hit.instanceId);
        r.asprs = hit.asprsClass;
      }
    }
  };
  const int threads = std::max(1, options.threads);
  std::vector<std::thread> workers;
  for (int k = 1; k < threads; ++k)
    workers.emplace_back(castColumns, columns * k / threads, columns * (k + 1) / threads);
  castColumns(0, columns / threads);
  for (auto& w : workers) w.join();
  PointCloud& cloud = scan.cloud;
  for (const Return& r : grid) {
    if (!r.valid) continue;
    cloud.points.push_back(r.point);
    cloud.intensity.push_back(r.intensity);
    scan.labels.push_back(r.label);
    scan.truthClass.push_back(r.asprs);
  }
  return scan;
}

SimulatedScan simulateAirborneScan(const Scene& scene, const RayCaster& caster,
                                   const AirborneOptions& options, std::uint64_t seed) {
  SimulatedScan scan;
  const HeightField& t = scene.terrain;
  // Fly lines along x over the inner part of the scene, spaced so that neighbouring strips overlap a little.
  const double altitude = t.maxZ + options.altitude;
  const double spacing = 1.0 / std::sqrt(options.density);  // m between pulses along and across track
  const double halfSwath = options.altitude * std::tan(options.scanAngleDeg * kDegToRad);
  const double x0 = t.originX + 15, x1 = t.originX + (t.nx - 1) * t.cell - 15;
  const double y0 = t.originY + 15, y1 = t.originY + (t.ny - 1) * t.cell - 15;
  PointCloud& cloud = scan.cloud;
  std::uint64_t pulse = 0;
  for (double lineY = y0 + halfSwath * 0.9; lineY - halfSwath * 0.9 < y1; lineY += 1.8 * halfSwath) {
    for (double x = x0; x <= x1; x += spacing) {
      for (double offset = -halfSwath; offset <= halfSwath; offset += spacing) {
        const double y = lineY + offset;
        if (y < y0 || y > y1) continue;
        ++pulse;
        const Eigen::Vector3d origin(x, lineY, altitude);
        const Eigen::Vector3d dir = Eigen::Vector3d(0, offset, -options.altitude).normalized();
        const std::uint64_t key = mixBits(seed ^ mixBits(pulse));
        RayHit hit = caster.cast(origin, dir, 3 * options.altitude + (t.maxZ - t.minZ), key);
        if (!hit.hit) continue;
        const double range = hit.range + options.rangeNoiseSigma * gaussian(key ^ 0x9E3779B97F4A7C15ULL);
        const Eigen::Vector3d p = origin + range * dir;
        cloud.points.push_back({float(p.x()), float(p.y()), float(p.z())});
        cloud.intensity.push_back(intensityOf(hit, dir, key ^ 0x632BE59BD9B4E019ULL));
        scan.labels.push_back(label(hit.semanticId, hit.instanceId));
        scan.truthClass.push_back(hit.asprsClass);
      }
    }
  }
  return scan;
}

}  // namespace sieve::sim

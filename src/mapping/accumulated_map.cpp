#include "accumulated_map.h"

#include <cmath>

#include "../core/errors.h"

namespace sieve {

namespace {

// The 21-bit keys of voxel_hash.h reach +-2^20 cells from the origin.
constexpr double kKeyReach = double(1 << 20) - 1;

}  // namespace

AccumulatedMap::AccumulatedMap(AccumulatedMapParams params, std::array<double, 3> origin)
    : params_(params), origin_(origin), inverse_(params.pointSpacing > 0 ? 1.0 / params.pointSpacing : 0) {}

void AccumulatedMap::add(const std::vector<Point3f>& points, const std::vector<float>& intensity,
                         const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& scanClass,
                         std::uint32_t frame) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!keep[i]) continue;
    const Point3f& p = points[i];
    ++offered_;
    if (inverse_ > 0) {
      const double x = std::floor(p.x * inverse_), y = std::floor(p.y * inverse_),
                   z = std::floor(p.z * inverse_);
      if (std::abs(x) > kKeyReach || std::abs(y) > kKeyReach || std::abs(z) > kKeyReach)
        throw UsageError(
            "the map spans more than 2^20 cells of map-point-spacing from its origin; use a larger "
            "spacing");
      const std::uint64_t key = packVoxelKey(std::int64_t(x), std::int64_t(y), std::int64_t(z));
      if (cells_.insert(key, std::uint32_t(points_.size())) != points_.size()) continue;
    }
    points_.push_back(p);
    intensity_.push_back(intensity.empty() ? 0.0f : intensity[i]);
    frames_.push_back(frame);
    pointIndices_.push_back(std::uint32_t(i));
    scanClasses_.push_back(scanClass[i]);
  }
}

PointCloud AccumulatedMap::release() {
  PointCloud cloud;
  cloud.origin = origin_;
  cloud.points = std::move(points_);
  cloud.intensity = std::move(intensity_);
  ExtraField frame{"frame", ScalarType::UInt32, {}}, point{"point", ScalarType::UInt32, {}};
  frame.values.assign(frames_.begin(), frames_.end());
  point.values.assign(pointIndices_.begin(), pointIndices_.end());
  cloud.extras.push_back(std::move(frame));
  cloud.extras.push_back(std::move(point));
  std::vector<std::uint8_t> classes = std::move(scanClasses_);
  *this = AccumulatedMap(params_, origin_);
  scanClasses_ = std::move(classes);
  return cloud;
}

std::size_t occupiedCells(const PointCloud& cloud, double cell) {
  // Anchored in absolute coordinates so that two maps of the same scans share the grid; the origin's whole
  // cells are taken out first so the per-point part stays small.
  const double inverse = 1.0 / cell;
  std::int64_t base[3];
  double rest[3];
  for (int a = 0; a < 3; ++a) {
    base[a] = std::int64_t(std::floor(cloud.origin[std::size_t(a)] * inverse));
    rest[a] = cloud.origin[std::size_t(a)] - double(base[a]) * cell;
  }
  VoxelHash cells;
  cells.reserve(cloud.size() / 4 + 16);
  for (const Point3f& p : cloud.points) {
    if (!isValidPoint(p)) continue;
    const std::int64_t x = std::int64_t(std::floor((rest[0] + p.x) * inverse)),
                       y = std::int64_t(std::floor((rest[1] + p.y) * inverse)),
                       z = std::int64_t(std::floor((rest[2] + p.z) * inverse));
    cells.insert(packVoxelKey(x, y, z), 1);
  }
  return cells.size();
}

}  // namespace sieve

#include "elevation_maps.h"

#include <cmath>
#include <unordered_map>

#include "../core/classes.h"
#include "../core/errors.h"

namespace sieve {

namespace {

struct Cell {
  double sum = 0, sum2 = 0;
  float minZ = 1e30f, maxZ = -1e30f;
  std::uint32_t count = 0;
};

std::uint64_t cellKey(const Point3f& p, double inverse) {
  const std::int64_t i = std::int64_t(std::floor(p.x * inverse)), j = std::int64_t(std::floor(p.y * inverse));
  return (std::uint64_t(i + (1LL << 31)) << 32) | std::uint64_t(j + (1LL << 31));
}

std::unordered_map<std::uint64_t, Cell> cellsOf(const PointCloud& cloud, double resolution) {
  if (!(resolution >= 0.001 && resolution <= 100.0)) throw UsageError("res must be between 0.001 and 100 m");
  const double inverse = 1.0 / resolution;
  std::unordered_map<std::uint64_t, Cell> cells;
  cells.reserve(cloud.size() / 4 + 16);
  for (const auto& p : cloud.points) {
    if (!isValidPoint(p)) continue;
    Cell& c = cells[cellKey(p, inverse)];
    c.sum += p.z;
    c.sum2 += double(p.z) * p.z;
    c.minZ = std::min(c.minZ, p.z);
    c.maxZ = std::max(c.maxZ, p.z);
    ++c.count;
  }
  return cells;
}

}  // namespace

void groundByElevationMap(const PointCloud& cloud, ElevationMapKind kind, const ElevationMapParams& params,
                          std::vector<std::uint8_t>& classification) {
  const auto cells = cellsOf(cloud, params.resolution);
  const double inverse = 1.0 / params.resolution;
  classification.assign(cloud.size(), code(PointClass::Noise));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    const Cell& c = cells.at(cellKey(p, inverse));
    const double mean = c.sum / c.count, sd = std::sqrt(std::max(0.0, c.sum2 / c.count - mean * mean));
    bool ground;
    if (kind == ElevationMapKind::Mean)
      ground = sd < params.sdThreshold && std::abs(p.z - mean) <= params.groundBand;
    else
      ground = c.maxZ - c.minZ <= params.minMaxThreshold && p.z - c.minZ <= params.groundBand;
    classification[i] = ground ? code(PointClass::Ground) : code(PointClass::Unclassified);
  }
}

TerrainRmse terrainRmse(const PointCloud& cloud, double resolution) {
  const auto cells = cellsOf(cloud, resolution);
  const double inverse = 1.0 / resolution;
  TerrainRmse r;
  double mean2 = 0, minmax2 = 0, voxel2 = 0;
  for (const auto& p : cloud.points) {
    if (!isValidPoint(p)) continue;
    const Cell& c = cells.at(cellKey(p, inverse));
    const double mean = c.sum / c.count;
    mean2 += (p.z - mean) * (p.z - mean);
    // The min-max map's surface is the cell's lowest return (what it calls ground).
    minmax2 += double(p.z - c.minZ) * (p.z - c.minZ);
    double d2 = 0;
    for (float v : {p.x, p.y, p.z}) {
      const double centre = (std::floor(v * inverse) + 0.5) * resolution;
      d2 += (v - centre) * (v - centre);
    }
    voxel2 += d2;
    ++r.points;
  }
  if (r.points) {
    r.meanMap = std::sqrt(mean2 / double(r.points));
    r.minMaxMap = std::sqrt(minmax2 / double(r.points));
    r.voxelModel = std::sqrt(voxel2 / double(r.points));
  }
  return r;
}

}  // namespace sieve

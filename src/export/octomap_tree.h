// OctoMap trees of a map's points (internal to src/export: keeps octomap's headers out of the public ones).
#pragma once

#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "map_export.h"

namespace sieve {

struct OctomapBytes {
  std::string occupancy;  // .bt: OcTree, binary (maximum-likelihood occupancy)
  std::string colour;     // .ot: ColorOcTree, full probabilities, each occupied leaf coloured by its class
  std::size_t occupiedLeaves = 0, freeLeaves = 0;
};

// points: the map's points relative to its origin (noise points are never inserted); sensorOrigins: per frame
// the sensor position relative to the origin, used when params.carveFreeSpace.
OctomapBytes buildOctomaps(const PointCloud& map, const std::vector<std::uint32_t>& frameOfPoint,
                           const std::vector<std::array<double, 3>>& sensorOrigins,
                           const OctomapParams& params);

}  // namespace sieve

// A sparse voxel grid keyed by integer coordinates ([B] §2.2; docs/ground.md, voxel columns): per voxel the point count, the
// mean and the second moment of z (accumulated from sums shifted to the voxel's floor), and the voxel of
// each point.
#pragma once

#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve {

struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey& o) const { return x == o.x && y == o.y && z == o.z; }
};

struct Voxel {
  VoxelKey key;
  std::uint32_t count = 0;
  float meanZ = 0;
  float m2z = 0;  // sum of squared deviations of z from the mean
};

class VoxelGrid {
 public:
  // Voxelises the valid points (usable[i] != 0, or all valid points when usable is empty). Throws UsageError
  // for a resolution outside 1 mm .. 100 m, when the cloud spans more voxels than the 21-bit keys hold, and
  // for more than 2^31 - 1 points.
  void build(const PointCloud& cloud, double resolution, const std::vector<std::uint8_t>& usable = {});

  double resolution() const { return resolution_; }
  const std::vector<Voxel>& voxels() const { return voxels_; }                     // sorted by (x, y, z)
  const std::vector<std::int32_t>& voxelOfPoint() const { return voxelOfPoint_; }  // -1 for points left out

 private:
  double resolution_ = 0.2;
  std::vector<Voxel> voxels_;
  std::vector<std::int32_t> voxelOfPoint_;
};

}  // namespace sieve

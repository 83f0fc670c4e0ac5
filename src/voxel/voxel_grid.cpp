#include "voxel_grid.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "../core/errors.h"

namespace sieve {

namespace {
constexpr std::int32_t kKeyLimit = (1 << 20) - 1;  // 21 bits per axis, signed

std::uint64_t hashKey(std::uint64_t k) {
  k ^= k >> 33;
  k *= 0xff51afd7ed558ccdULL;
  k ^= k >> 33;
  return k;
}
}  // namespace

std::uint64_t packVoxelKey(const VoxelKey& key) {
  auto bits = [](std::int32_t v) { return std::uint64_t(std::uint32_t(v + kKeyLimit + 1) & 0x1FFFFFu); };
  return (bits(key.x) << 42) | (bits(key.y) << 21) | bits(key.z);
}

VoxelKey VoxelGrid::keyOf(const Point3f& p) const {
  const double inverse = 1.0 / resolution_;
  return {std::int32_t(std::floor(p.x * inverse)), std::int32_t(std::floor(p.y * inverse)),
          std::int32_t(std::floor(p.z * inverse))};
}

void VoxelGrid::build(const PointCloud& cloud, double resolution, const std::vector<std::uint8_t>& usable) {
  if (!(resolution >= 0.001 && resolution <= 100.0))
    throw UsageError("voxel resolution must be between 0.001 and 100 m, not " + std::to_string(resolution));
  resolution_ = resolution;
  const std::size_t n = cloud.size();
  // Keys first, checked against the key range before anything depends on them.
  std::vector<std::uint64_t> packed(n, ~0ULL);
  const double inverse = 1.0 / resolution;
  for (std::size_t i = 0; i < n; ++i) {
    const Point3f& p = cloud.points[i];
    if (!isValidPoint(p) || (!usable.empty() && !usable[i])) continue;
    const double fx = std::floor(p.x * inverse), fy = std::floor(p.y * inverse),
                 fz = std::floor(p.z * inverse);
    if (std::abs(fx) > kKeyLimit || std::abs(fy) > kKeyLimit || std::abs(fz) > kKeyLimit)
      throw UsageError("the cloud spans more than 2^21 voxels of " + std::to_string(resolution) +
                       " m along an axis; use a coarser resolution or crop it");
    packed[i] = packVoxelKey({std::int32_t(fx), std::int32_t(fy), std::int32_t(fz)});
  }
  // Sort point indices by key: voxels become runs, in (x, y, z) order, which columns rely on.
  pointOrder_.resize(n);
  std::iota(pointOrder_.begin(), pointOrder_.end(), 0u);
  pointOrder_.erase(std::remove_if(pointOrder_.begin(), pointOrder_.end(),
                                   [&](std::uint32_t i) { return packed[i] == ~0ULL; }),
                    pointOrder_.end());
  std::sort(pointOrder_.begin(), pointOrder_.end(), [&](std::uint32_t a, std::uint32_t b) {
    return packed[a] != packed[b] ? packed[a] < packed[b] : a < b;
  });
  voxels_.clear();
  voxelOfPoint_.assign(n, -1);
  for (std::size_t k = 0; k < pointOrder_.size();) {
    const std::uint64_t key = packed[pointOrder_[k]];
    Voxel v;
    const Point3f& first = cloud.points[pointOrder_[k]];
    v.key = keyOf(first);
    v.firstPoint = std::uint32_t(k);
    double mx = 0, my = 0, mz = 0, m2 = 0;
    std::uint32_t count = 0;
    for (; k < pointOrder_.size() && packed[pointOrder_[k]] == key; ++k) {
      const Point3f& p = cloud.points[pointOrder_[k]];
      ++count;
      // Welford's update of the mean and the second moment.
      const double dz = p.z - mz;
      mx += (p.x - mx) / count;
      my += (p.y - my) / count;
      mz += dz / count;
      m2 += dz * (p.z - mz);
      voxelOfPoint_[pointOrder_[k]] = std::int32_t(voxels_.size());
    }
    v.count = count;
    v.meanX = float(mx);
    v.meanY = float(my);
    v.meanZ = float(mz);
    v.m2z = float(m2);
    voxels_.push_back(v);
  }
  // Open-addressing table for lookups by key.
  std::size_t capacity = 16;
  while (capacity < voxels_.size() * 2) capacity <<= 1;
  mask_ = capacity - 1;
  table_.assign(capacity, -1);
  for (std::size_t v = 0; v < voxels_.size(); ++v) {
    std::uint64_t slot = hashKey(packVoxelKey(voxels_[v].key)) & mask_;
    while (table_[slot] >= 0) slot = (slot + 1) & mask_;
    table_[slot] = std::int32_t(v);
  }
}

std::int32_t VoxelGrid::find(const VoxelKey& key) const {
  if (table_.empty()) return -1;
  if (std::abs(key.x) > kKeyLimit || std::abs(key.y) > kKeyLimit || std::abs(key.z) > kKeyLimit) return -1;
  std::uint64_t slot = hashKey(packVoxelKey(key)) & mask_;
  while (table_[slot] >= 0) {
    if (voxels_[std::size_t(table_[slot])].key == key) return table_[slot];
    slot = (slot + 1) & mask_;
  }
  return -1;
}

}  // namespace sieve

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
inline std::uint64_t packKey(const VoxelKey& key) {
  auto bits = [](std::int32_t v) { return std::uint64_t(std::uint32_t(v + kKeyLimit + 1) & 0x1FFFFFu); };
  return (bits(key.x) << 42) | (bits(key.y) << 21) | bits(key.z);
}
}  // namespace

std::uint64_t packVoxelKey(const VoxelKey& key) {
  return packKey(key);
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
    packed[i] = packKey({std::int32_t(fx), std::int32_t(fy), std::int32_t(fz)});
  }
  // Voxels in (x, y, z) order, which columns rely on, with each voxel's points in input order. The points are
  // grouped by a hash table first (linear), then only the distinct keys are sorted and the points placed by a
  // counting sort: the same order as sorting the points by (key, index), at a fraction of the cost.
  std::size_t valid = 0;
  for (std::size_t i = 0; i < n; ++i) valid += packed[i] != ~0ULL;
  // The table grows with the voxels found (a scan has several points per voxel): small and cache-friendly.
  std::size_t capacity = 1024;
  while (capacity < valid / 8) capacity <<= 1;
  mask_ = capacity - 1;
  table_.assign(capacity, -1);
  std::vector<std::uint64_t> keys;         // distinct keys, first-seen order
  std::vector<std::uint32_t> counts;       // points per distinct key
  std::vector<std::int32_t> group(n, -1);  // per point, its distinct key's index
  std::uint64_t previousKey = ~0ULL;
  std::int32_t previousGroup = -1;
  for (std::size_t i = 0; i < n; ++i) {
    if (packed[i] == ~0ULL) continue;
    if (packed[i] == previousKey) {  // scans are coherent: consecutive points mostly share a voxel
      group[i] = previousGroup;
      ++counts[std::size_t(previousGroup)];
      continue;
    }
    std::uint64_t slot = hashKey(packed[i]) & mask_;
    while (table_[slot] >= 0 && keys[std::size_t(table_[slot])] != packed[i]) slot = (slot + 1) & mask_;
    if (table_[slot] < 0) {
      table_[slot] = std::int32_t(keys.size());
      keys.push_back(packed[i]);
      counts.push_back(0);
      if (keys.size() * 2 > capacity) {  // keep the load under a half: double and re-insert
        capacity <<= 1;
        mask_ = capacity - 1;
        table_.assign(capacity, -1);
        for (std::size_t g = 0; g < keys.size(); ++g) {
          std::uint64_t at = hashKey(keys[g]) & mask_;
          while (table_[at] >= 0) at = (at + 1) & mask_;
          table_[at] = std::int32_t(g);
        }
        slot = hashKey(packed[i]) & mask_;
        while (keys[std::size_t(table_[slot])] != packed[i]) slot = (slot + 1) & mask_;
      }
    }
    group[i] = table_[slot];
    ++counts[std::size_t(table_[slot])];
    previousKey = packed[i];
    previousGroup = table_[slot];
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> byKey(keys.size());
  for (std::size_t g = 0; g < keys.size(); ++g) byKey[g] = {keys[g], std::uint32_t(g)};
  std::sort(byKey.begin(), byKey.end());
  std::vector<std::uint32_t> sortedGroups(keys.size());
  for (std::size_t r = 0; r < byKey.size(); ++r) sortedGroups[r] = byKey[r].second;
  std::vector<std::uint32_t> rank(keys.size()), start(keys.size() + 1, 0);
  for (std::size_t r = 0; r < sortedGroups.size(); ++r) {
    rank[sortedGroups[r]] = std::uint32_t(r);
    start[r + 1] = start[r] + counts[sortedGroups[r]];
  }
  pointOrder_.resize(valid);
  voxelOfPoint_.assign(n, -1);
  // Each voxel's moments accumulate as its points are placed: in input order, the order of its points, and
  // reading the cloud front to back (not gathering it in voxel order).
  struct Moments {
    double mx = 0, my = 0, mz = 0, m2 = 0;
    std::uint32_t count = 0;
  };
  std::vector<Moments> moments(keys.size());
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      if (group[i] < 0) continue;
      const std::uint32_t r = rank[std::size_t(group[i])];
      pointOrder_[fill[r]++] = std::uint32_t(i);
      voxelOfPoint_[i] = std::int32_t(r);
      // Welford's update of the mean and the second moment.
      Moments& m = moments[r];
      const Point3f& p = cloud.points[i];
      const std::uint32_t count = ++m.count;
      const double dz = p.z - m.mz;
      m.mx += (p.x - m.mx) / count;
      m.my += (p.y - m.my) / count;
      m.mz += dz / count;
      m.m2 += dz * (p.z - m.mz);
    }
  }
  voxels_.clear();
  voxels_.reserve(keys.size());
  auto unpack = [](std::uint64_t bits) { return std::int32_t(bits & 0x1FFFFFu) - (kKeyLimit + 1); };
  for (std::size_t r = 0; r < sortedGroups.size(); ++r) {
    Voxel v;
    v.firstPoint = start[r];
    const std::uint64_t key = byKey[r].first;
    v.key = {unpack(key >> 42), unpack(key >> 21), unpack(key)};
    const Moments& m = moments[r];
    v.count = m.count;
    v.meanX = float(m.mx);
    v.meanY = float(m.my);
    v.meanZ = float(m.mz);
    v.m2z = float(m.m2);
    voxels_.push_back(v);
  }
  // The lookup table maps keys to voxel indices (ranks) from here on.
  for (auto& entry : table_)
    if (entry >= 0) entry = std::int32_t(rank[std::size_t(entry)]);
}

std::int32_t VoxelGrid::find(const VoxelKey& key) const {
  if (table_.empty()) return -1;
  if (std::abs(key.x) > kKeyLimit || std::abs(key.y) > kKeyLimit || std::abs(key.z) > kKeyLimit) return -1;
  std::uint64_t slot = hashKey(packKey(key)) & mask_;
  while (table_[slot] >= 0) {
    if (voxels_[std::size_t(table_[slot])].key == key) return table_[slot];
    slot = (slot + 1) & mask_;
  }
  return -1;
}

}  // namespace sieve

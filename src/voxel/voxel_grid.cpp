#include "voxel_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <type_traits>

#include "../core/errors.h"

namespace sieve {

namespace {
constexpr std::int32_t kKeyLimit = (1 << 20) - 1;  // 21 bits per axis, signed

}  // namespace

void VoxelGrid::build(const PointCloud& cloud, double resolution, const std::vector<std::uint8_t>& usable) {
  if (!(resolution >= 0.001 && resolution <= 100.0))
    throw UsageError("voxel resolution must be between 0.001 and 100 m, not " + std::to_string(resolution));
  resolution_ = resolution;
  const std::size_t n = cloud.size();
  // Point, run and voxel indices are 32-bit (voxelOfPoint holds them signed).
  if (n > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw UsageError("the voxel grid takes at most 2^31 - 1 points, not " + std::to_string(n) +
                     "; split the cloud");
  const double inverse = 1.0 / resolution;
  // Runs: stretches of consecutive points in one voxel. A scan visits each voxel in a few runs, so the runs
  // are sorted instead of the points. Each key is checked against the key range before anything depends on
  // it.
  struct Run {
    std::int32_t x, y, z;
    std::uint32_t count;
  };
  std::vector<Run> runs;
  runs.reserve(n / 4 + 16);
  // Until the voxels are known, each point's run (in the order the runs start); -1 for points left out.
  // Appended a chunk at a time, not filled first: 7 MB of stores fewer on a station.
  voxelOfPoint_.clear();
  voxelOfPoint_.reserve(n);
  std::int32_t low[3] = {kKeyLimit, kKeyLimit, kKeyLimit}, high[3] = {-kKeyLimit, -kKeyLimit, -kKeyLimit};
  // Chunk by chunk: first every point's voxel packed into one key (21 bits an axis, offset to be unsigned;
  // kNoKey for a point left out); then the keys' changes, each the start of a run (or of a stretch of points
  // left out), stored unconditionally and kept by advancing the count, with no branch on whether the voxel
  // changed. In a KITTI frame the next point leaves its voxel about one time in three, unpredictably: the
  // loop that branched on it took 1.5 ms of the grid's 2.7 (now 1.1).
  constexpr std::uint64_t kNoKey = ~std::uint64_t(0);
  constexpr std::int64_t kOffset = std::int64_t(1) << 20;
  constexpr std::size_t kChunk = 1024;
  std::uint64_t keys[kChunk];
  struct Start {
    std::uint64_t key;
    std::uint32_t first;
  };
  Start starts[kChunk];
  std::int32_t runOfPoint[kChunk];
  Start open{kNoKey, 0};                 // the run the last point is in (still growing)
  std::int32_t runsStarted = 0;          // runs begun so far, the open one included
  auto close = [&](std::uint32_t end) {  // the open run ends before point end
    if (open.key == kNoKey) return;
    const std::int32_t x = std::int32_t(std::int64_t(open.key >> 42) - kOffset),
                       y = std::int32_t(std::int64_t((open.key >> 21) & 0x1FFFFF) - kOffset),
                       z = std::int32_t(std::int64_t(open.key & 0x1FFFFF) - kOffset);
    runs.push_back({x, y, z, end - open.first});
    low[0] = std::min(low[0], x);
    high[0] = std::max(high[0], x);
    low[1] = std::min(low[1], y);
    high[1] = std::max(high[1], y);
    low[2] = std::min(low[2], z);
    high[2] = std::max(high[2], z);
  };
  for (std::size_t base = 0; base < n; base += kChunk) {
    const std::size_t size = std::min(kChunk, n - base);
    bool outside = false;
    for (std::size_t j = 0; j < size; ++j) {
      const Point3f& p = cloud.points[base + j];
      const bool use = isValidPoint(p) && (usable.empty() || usable[base + j]);
      // floor(t) is within the key range when |t| <= limit (NaN is not); there, truncation and a correction
      // below zero is floor (GCC's inline std::floor for SSE2 is several branches a call). Out of range (or
      // left out) t is replaced by 0 before any conversion, which would be undefined.
      const double tx = p.x * inverse, ty = p.y * inverse, tz = p.z * inverse;
      constexpr double kLimit = kKeyLimit;
      const bool inside = (std::abs(tx) <= kLimit) & (std::abs(ty) <= kLimit) & (std::abs(tz) <= kLimit);
      outside |= use && !inside;
      auto floorToInt = [inside](double t) {
        t = inside ? t : 0.0;
        const std::int64_t truncated = std::int32_t(t);
        return truncated - std::int64_t(t < double(truncated));
      };
      const std::uint64_t key = (std::uint64_t(floorToInt(tx) + kOffset) << 42) |
                                (std::uint64_t(floorToInt(ty) + kOffset) << 21) |
                                std::uint64_t(floorToInt(tz) + kOffset);
      keys[j] = use && inside ? key : kNoKey;
    }
    if (outside)
      throw UsageError("the cloud spans more than 2^21 voxels of " + std::to_string(resolution) +
                       " m along an axis; use a coarser resolution or crop it");
    std::size_t changes = 0;
    std::uint64_t previous = open.key;
    for (std::size_t j = 0; j < size; ++j) {
      const bool change = keys[j] != previous, kept = keys[j] != kNoKey;
      starts[changes] = {keys[j], std::uint32_t(base + j)};
      changes += change;
      runsStarted += change & kept;
      runOfPoint[j] = kept ? runsStarted - 1 : -1;
      previous = keys[j];
    }
    voxelOfPoint_.insert(voxelOfPoint_.end(), runOfPoint, runOfPoint + size);
    for (std::size_t c = 0; c < changes; ++c) {
      close(starts[c].first);
      open = starts[c];
    }
  }
  close(std::uint32_t(n));
  // Runs in (x, y, z) order, which columns rely on, keeping input order among the runs of a voxel: an LSD
  // radix sort (stable) of keys packed from the offsets to the extent's minimum, 11 bits a pass; passes whose
  // digit is the same for all runs are skipped. An entry is the key and the run's index in one 64-bit word
  // where both fit (a KITTI frame: 28 + 16 bits; a 1.7 M-point station: 25 + 19), which halves what the
  // passes move against a key and an index side by side (the station's sort 8 -> 5 ms); else the two apart.
  int bits[3] = {0, 0, 0};
  for (int a = 0; a < 3 && !runs.empty(); ++a)
    while ((std::int64_t(high[a]) - low[a]) >> bits[a]) ++bits[a];
  const int keyBits = bits[0] + bits[1] + bits[2];
  int runBits = 1;
  while (runBits < 32 && (std::uint64_t(runs.size()) >> runBits)) ++runBits;
  std::vector<std::uint32_t> countOfRun(runs.size());
  auto keyOfRun = [&](const Run& run) {
    return (std::uint64_t(run.x - low[0]) << (bits[1] + bits[2])) |
           (std::uint64_t(run.y - low[1]) << bits[2]) | std::uint64_t(run.z - low[2]);
  };
  std::vector<std::uint32_t> voxelOfRun(runs.size());
  // Sorts the entries, then makes the voxels from them: each voxel's key and count, and each run's voxel.
  auto sortIntoVoxels = [&](auto& sorted, auto keyOf, auto runOf) {
    std::remove_reference_t<decltype(sorted)> scratch(sorted.size());
    constexpr int kDigitBits = 11;
    std::vector<std::uint32_t> histogram(std::size_t(1) << kDigitBits);
    for (int shift = 0; shift < keyBits; shift += kDigitBits) {
      std::fill(histogram.begin(), histogram.end(), 0);
      const std::uint64_t mask = (std::uint64_t(1) << kDigitBits) - 1;
      for (const auto& e : sorted) ++histogram[(keyOf(e) >> shift) & mask];
      if (!sorted.empty() && histogram[(keyOf(sorted[0]) >> shift) & mask] == sorted.size()) continue;
      std::uint32_t sum = 0;
      for (auto& h : histogram) {
        const std::uint32_t c = h;
        h = sum;
        sum += c;
      }
      for (const auto& e : sorted) scratch[histogram[(keyOf(e) >> shift) & mask]++] = e;
      sorted.swap(scratch);
    }
    decltype(scratch)().swap(scratch);
    std::size_t voxelCount = 0;
    for (std::size_t s = 0; s < sorted.size(); ++s)
      voxelCount += s == 0 || keyOf(sorted[s]) != keyOf(sorted[s - 1]);
    voxels_.assign(voxelCount, Voxel{});
    std::uint32_t voxel = 0;
    for (std::size_t s = 0; s < sorted.size(); ++s) {
      const std::uint64_t key = keyOf(sorted[s]);
      if (s > 0 && key != keyOf(sorted[s - 1])) ++voxel;
      Voxel& v = voxels_[voxel];
      if (v.count == 0)
        v.key = {std::int32_t(key >> (bits[1] + bits[2])) + low[0],
                 std::int32_t((key >> bits[2]) & ((std::uint64_t(1) << bits[1]) - 1)) + low[1],
                 std::int32_t(key & ((std::uint64_t(1) << bits[2]) - 1)) + low[2]};
      const std::uint32_t run = runOf(sorted[s]);
      v.count += countOfRun[run];
      voxelOfRun[run] = voxel;
    }
  };
  if (keyBits + runBits <= 64) {
    std::vector<std::uint64_t> sorted(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
      sorted[r] = (keyOfRun(runs[r]) << runBits) | r;
      countOfRun[r] = runs[r].count;
    }
    std::vector<Run>().swap(runs);  // the entries hold all the rest needs (a station's peak)
    const std::uint64_t runMask = (std::uint64_t(1) << runBits) - 1;
    sortIntoVoxels(
        sorted, [runBits](std::uint64_t e) { return e >> runBits; },
        [runMask](std::uint64_t e) { return std::uint32_t(e & runMask); });
  } else {
    struct Entry {
      std::uint64_t key;
      std::uint32_t run;
    };
    std::vector<Entry> sorted(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
      sorted[r] = {keyOfRun(runs[r]), std::uint32_t(r)};
      countOfRun[r] = runs[r].count;
    }
    std::vector<Run>().swap(runs);
    sortIntoVoxels(
        sorted, [](const Entry& e) { return e.key; }, [](const Entry& e) { return e.run; });
  }
  std::vector<std::uint32_t>().swap(countOfRun);
  // Then point by point in input order (the cloud read front to back): each point's voxel in place of its
  // run, and sums of z for its voxel's mean and second moment (over the voxel's points in input order),
  // shifted to the voxel's floor so they keep their precision. A loop over the runs' points had mispredicted
  // the end of almost every run (a KITTI frame's runs hold 2.9 points on average).
  struct Sums {
    double floor = 0, z = 0, zz = 0;
  };
  std::vector<Sums> sums(voxels_.size());
  for (std::size_t v = 0; v < voxels_.size(); ++v) sums[v].floor = voxels_[v].key.z * resolution;
  for (std::size_t i = 0; i < n; ++i) {
    if (voxelOfPoint_[i] < 0) continue;
    const std::uint32_t v = voxelOfRun[std::size_t(voxelOfPoint_[i])];
    voxelOfPoint_[i] = std::int32_t(v);
    Sums& sum = sums[v];
    const double z = double(cloud.points[i].z) - sum.floor;
    sum.z += z;
    sum.zz += z * z;
  }
  for (std::size_t v = 0; v < voxels_.size(); ++v) {
    const double count = voxels_[v].count, mean = sums[v].z / count;
    voxels_[v].meanZ = float(voxels_[v].key.z * resolution + mean);
    voxels_[v].m2z = float(std::max(0.0, sums[v].zz - sums[v].z * mean));
  }
}

}  // namespace sieve

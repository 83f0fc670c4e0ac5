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
constexpr std::uint64_t kNoKey = ~std::uint64_t(0);
constexpr std::int64_t kOffset = std::int64_t(1) << 20;
constexpr std::size_t kChunk = 1024;

// Runs: stretches of consecutive points in one voxel. A scan visits each voxel in a few runs, so the runs are
// sorted instead of the points.
struct Run {
  std::int32_t x, y, z;
  std::uint32_t count;
};

// Where a run (or a stretch of points left out) starts: its key and first point.
struct RunStart {
  std::uint64_t key;
  std::uint32_t first;
};

// The extent of the runs' keys, and the bits each axis needs from its minimum.
struct KeyExtent {
  std::int32_t low[3] = {kKeyLimit, kKeyLimit, kKeyLimit}, high[3] = {-kKeyLimit, -kKeyLimit, -kKeyLimit};
  int bits[3] = {0, 0, 0};
};

// The helpers below are inlined into build (always): as calls, the loops over a chunk and the radix passes
// ran 4-5 % slower on the columns benchmarks (the extent and the chunk's arrays then lived in memory).

// Every point of the chunk [base, base + size) packed into one key (21 bits an axis, offset to be unsigned;
// kNoKey for a point left out). Throws when a used point lies outside the key range.
[[gnu::always_inline]] inline void packKeys(const PointCloud& cloud, const std::vector<std::uint8_t>& usable,
                                            double inverse, double resolution, std::size_t base,
                                            std::size_t size, std::uint64_t* keys) {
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
}

// The keys' changes, each the start of a run (or of a stretch of points left out), stored unconditionally
// and kept by advancing the count, with no branch on whether the voxel changed. In a KITTI frame the next
// point leaves its voxel about one time in three, unpredictably: the loop that branched on it took 1.5 ms
// of the grid's 2.7 (now 1.1). Per point its run (-1: left out) into runOfPoint; the changes' count.
[[gnu::always_inline]] inline std::size_t findRunStarts(const std::uint64_t* keys, std::size_t base,
                                                        std::size_t size, std::uint64_t previous,
                                                        std::int32_t& runsStarted, RunStart* starts,
                                                        std::int32_t* runOfPoint) {
  std::size_t changes = 0;
  for (std::size_t j = 0; j < size; ++j) {
    const bool change = keys[j] != previous, kept = keys[j] != kNoKey;
    starts[changes] = {keys[j], std::uint32_t(base + j)};
    changes += change;
    runsStarted += change & kept;
    runOfPoint[j] = kept ? runsStarted - 1 : -1;
    previous = keys[j];
  }
  return changes;
}

// The runs of the cloud in the order they start, and per point its run (-1 for points left out), appended
// a chunk at a time, not filled first: 7 MB of stores fewer on a station. Each key is checked against the
// key range before anything depends on it.
[[gnu::always_inline]] inline void collectRuns(const PointCloud& cloud,
                                               const std::vector<std::uint8_t>& usable, double resolution,
                                               std::vector<Run>& runs, std::vector<std::int32_t>& runOfPoints,
                                               KeyExtent& extent) {
  const std::size_t n = cloud.size();
  const double inverse = 1.0 / resolution;
  runs.reserve(n / 4 + 16);
  runOfPoints.clear();
  runOfPoints.reserve(n);
  std::int32_t low[3] = {kKeyLimit, kKeyLimit, kKeyLimit}, high[3] = {-kKeyLimit, -kKeyLimit, -kKeyLimit};
  std::uint64_t keys[kChunk];
  RunStart starts[kChunk];
  std::int32_t runOfPoint[kChunk];
  RunStart open{kNoKey, 0};              // the run the last point is in (still growing)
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
    packKeys(cloud, usable, inverse, resolution, base, size, keys);
    const std::size_t changes = findRunStarts(keys, base, size, open.key, runsStarted, starts, runOfPoint);
    runOfPoints.insert(runOfPoints.end(), runOfPoint, runOfPoint + size);
    for (std::size_t c = 0; c < changes; ++c) {
      close(starts[c].first);
      open = starts[c];
    }
  }
  close(std::uint32_t(n));
  for (int a = 0; a < 3; ++a) {
    extent.low[a] = low[a];
    extent.high[a] = high[a];
    while (!runs.empty() && (std::int64_t(high[a]) - low[a]) >> extent.bits[a]) ++extent.bits[a];
  }
}

// An LSD radix sort (stable) of the entries by keyOf, 11 bits a pass; passes whose digit is the same for all
// entries are skipped.
template <class Entries, class KeyOf>
[[gnu::always_inline]] inline void radixSort(Entries& sorted, KeyOf keyOf, int keyBits) {
  Entries scratch(sorted.size());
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
}

// The voxels from the sorted entries: each voxel's key and count, and each run's voxel.
template <class Entries, class KeyOf, class RunOf>
[[gnu::always_inline]] inline void makeVoxels(const Entries& sorted, KeyOf keyOf, RunOf runOf,
                                              const KeyExtent& extent,
                                              const std::vector<std::uint32_t>& countOfRun,
                                              std::vector<Voxel>& voxels,
                                              std::vector<std::uint32_t>& voxelOfRun) {
  const int* bits = extent.bits;
  std::size_t voxelCount = 0;
  for (std::size_t s = 0; s < sorted.size(); ++s)
    voxelCount += s == 0 || keyOf(sorted[s]) != keyOf(sorted[s - 1]);
  voxels.assign(voxelCount, Voxel{});
  std::uint32_t voxel = 0;
  for (std::size_t s = 0; s < sorted.size(); ++s) {
    const std::uint64_t key = keyOf(sorted[s]);
    if (s > 0 && key != keyOf(sorted[s - 1])) ++voxel;
    Voxel& v = voxels[voxel];
    if (v.count == 0)
      v.key = {std::int32_t(key >> (bits[1] + bits[2])) + extent.low[0],
               std::int32_t((key >> bits[2]) & ((std::uint64_t(1) << bits[1]) - 1)) + extent.low[1],
               std::int32_t(key & ((std::uint64_t(1) << bits[2]) - 1)) + extent.low[2]};
    const std::uint32_t run = runOf(sorted[s]);
    v.count += countOfRun[run];
    voxelOfRun[run] = voxel;
  }
}

// Runs in (x, y, z) order, which columns rely on, keeping input order among the runs of a voxel: sorted by
// keys packed from the offsets to the extent's minimum. An entry is the key and the run's index in one
// 64-bit word where both fit (a KITTI frame: 28 + 16 bits; a 1.7 M-point station: 25 + 19), which halves
// what the passes move against a key and an index side by side (the station's sort 8 -> 5 ms); else the two
// apart. The runs are released once the entries hold all the rest needs (a station's peak). Per run its
// voxel into voxelOfRun.
[[gnu::always_inline]] inline void sortRunsIntoVoxels(std::vector<Run>& runs, const KeyExtent& extent,
                                                      std::vector<Voxel>& voxels,
                                                      std::vector<std::uint32_t>& voxelOfRun) {
  const int* bits = extent.bits;
  const int keyBits = bits[0] + bits[1] + bits[2];
  int runBits = 1;
  while (runBits < 32 && (std::uint64_t(runs.size()) >> runBits)) ++runBits;
  std::vector<std::uint32_t> countOfRun(runs.size());
  auto keyOfRun = [&](const Run& run) {
    return (std::uint64_t(run.x - extent.low[0]) << (bits[1] + bits[2])) |
           (std::uint64_t(run.y - extent.low[1]) << bits[2]) | std::uint64_t(run.z - extent.low[2]);
  };
  voxelOfRun.resize(runs.size());
  if (keyBits + runBits <= 64) {
    std::vector<std::uint64_t> sorted(runs.size());
    for (std::size_t r = 0; r < runs.size(); ++r) {
      sorted[r] = (keyOfRun(runs[r]) << runBits) | r;
      countOfRun[r] = runs[r].count;
    }
    std::vector<Run>().swap(runs);
    const std::uint64_t runMask = (std::uint64_t(1) << runBits) - 1;
    auto keyOf = [runBits](std::uint64_t e) { return e >> runBits; };
    radixSort(sorted, keyOf, keyBits);
    makeVoxels(
        sorted, keyOf, [runMask](std::uint64_t e) { return std::uint32_t(e & runMask); }, extent, countOfRun,
        voxels, voxelOfRun);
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
    auto keyOf = [](const Entry& e) { return e.key; };
    radixSort(sorted, keyOf, keyBits);
    makeVoxels(
        sorted, keyOf, [](const Entry& e) { return e.run; }, extent, countOfRun, voxels, voxelOfRun);
  }
}

// Point by point in input order (the cloud read front to back): each point's voxel in place of its run, and
// sums of z for its voxel's mean and second moment (over the voxel's points in input order), shifted to the
// voxel's floor so they keep their precision. A loop over the runs' points had mispredicted the end of
// almost every run (a KITTI frame's runs hold 2.9 points on average).
[[gnu::always_inline]] inline void assignPointsAndMoments(const PointCloud& cloud, double resolution,
                                                          const std::vector<std::uint32_t>& voxelOfRun,
                                                          std::vector<std::int32_t>& voxelOfPoint,
                                                          std::vector<Voxel>& voxels) {
  struct Sums {
    double floor = 0, z = 0, zz = 0;
  };
  std::vector<Sums> sums(voxels.size());
  for (std::size_t v = 0; v < voxels.size(); ++v) sums[v].floor = voxels[v].key.z * resolution;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (voxelOfPoint[i] < 0) continue;
    const std::uint32_t v = voxelOfRun[std::size_t(voxelOfPoint[i])];
    voxelOfPoint[i] = std::int32_t(v);
    Sums& sum = sums[v];
    const double z = double(cloud.points[i].z) - sum.floor;
    sum.z += z;
    sum.zz += z * z;
  }
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    const double count = voxels[v].count, mean = sums[v].z / count;
    voxels[v].meanZ = float(voxels[v].key.z * resolution + mean);
    voxels[v].m2z = float(std::max(0.0, sums[v].zz - sums[v].z * mean));
  }
}

}  // namespace

void VoxelGrid::build(const PointCloud& cloud, double resolution, const std::vector<std::uint8_t>& usable) {
  if (!(resolution >= 0.001 && resolution <= 100.0))
    throw UsageError("voxel resolution must be between 0.001 and 100 m, not " + std::to_string(resolution));
  resolution_ = resolution;
  // Point, run and voxel indices are 32-bit (voxelOfPoint holds them signed).
  if (cloud.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
    throw UsageError("the voxel grid takes at most 2^31 - 1 points, not " + std::to_string(cloud.size()) +
                     "; split the cloud");
  std::vector<Run> runs;
  KeyExtent extent;
  // Until the voxels are known, voxelOfPoint_ holds each point's run (in the order the runs start).
  collectRuns(cloud, usable, resolution, runs, voxelOfPoint_, extent);
  std::vector<std::uint32_t> voxelOfRun;
  sortRunsIntoVoxels(runs, extent, voxels_, voxelOfRun);
  assignPointsAndMoments(cloud, resolution, voxelOfRun, voxelOfPoint_, voxels_);
}

}  // namespace sieve

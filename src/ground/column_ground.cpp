// [B] Algorithm 1 (ground extraction) and Algorithm 2 (3D segmentation) on a sparse voxel grid.
#include "column_ground.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/plane_fit.h"
#include "../core/union_find.h"
#include "../voxel/voxel_grid.h"
#include "tree_stems.h"

namespace sieve {

namespace {

struct Column {
  std::int32_t x = 0, y = 0;
  std::uint32_t firstVoxel = 0, runEnd = 0;  // the lowest run is voxels [firstVoxel, runEnd)
  bool flat = false;
  float elevation = 0;  // centre of mass z of the lowest run
  std::int32_t partition = -1;
};

// The ground columns bucketed by blocks of kSize x kSize cells, for the nearest ground column to a cell: a
// search ring by ring over blocks rather than cells, which on a frame with little ground (--fast) had
// visited 16,000 empty cells for each segment.
struct GroundBlocks {
  static constexpr std::int64_t kSize = 8;
  std::int64_t minX = 0, minY = 0, blocksX = 0, blocksY = 0;
  std::vector<std::uint32_t> start;  // CSR over blocks (y-major) of indices into the member arrays
  std::vector<std::int32_t> memberX, memberY, memberColumn;

  void build(const std::vector<Column>& columns, const std::vector<std::uint8_t>& groundColumn,
             std::int64_t lowX, std::int64_t lowY, std::int64_t highX, std::int64_t highY) {
    minX = lowX;
    minY = lowY;
    blocksX = (highX - lowX) / kSize + 1;
    blocksY = (highY - lowY) / kSize + 1;
    start.assign(std::size_t(blocksX * blocksY + 1), 0);
    auto blockOf = [&](const Column& c) {
      return std::size_t(((c.y - minY) / kSize) * blocksX + (c.x - minX) / kSize);
    };
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (groundColumn[k]) ++start[blockOf(columns[k]) + 1];
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    memberX.resize(start.back());
    memberY.resize(start.back());
    memberColumn.resize(start.back());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < columns.size(); ++k) {
      if (!groundColumn[k]) continue;
      const std::uint32_t at = fill[blockOf(columns[k])]++;
      memberX[at] = columns[k].x;
      memberY[at] = columns[k].y;
      memberColumn[at] = std::int32_t(k);
    }
  }

  // The ground column nearest to cell (x, y) by chessboard distance, at most maxDistance, ties to the lower
  // y and then the lower x; -1 if none.
  std::int32_t nearest(std::int64_t x, std::int64_t y, std::int64_t maxDistance) const {
    // A centroid may round to a cell just outside the columns' box; the ring's bounds checks cover that.
    const std::int64_t bx = (x - minX) / kSize, by = (y - minY) / kSize;
    std::int64_t bestDistance = maxDistance + 1, bestY = 0, bestX = 0;
    std::int32_t best = -1;
    // Every cell of a block at ring r (r >= 1) lies at least (r - 1) * kSize + 1 cells away.
    for (std::int64_t r = 0; r == 0 || (r - 1) * kSize + 1 <= bestDistance - (best < 0 ? 1 : 0); ++r) {
      if (bx - r < 0 && by - r < 0 && bx + r >= blocksX && by + r >= blocksY) break;
      for (std::int64_t j = std::max<std::int64_t>(0, by - r); j <= std::min(blocksY - 1, by + r); ++j) {
        const bool edgeRow = j == by - r || j == by + r;
        const std::int64_t step = edgeRow || r == 0 ? 1 : 2 * r;
        for (std::int64_t i = bx - r; i <= bx + r; i += step) {
          if (i < 0 || i >= blocksX) continue;
          const std::size_t b = std::size_t(j * blocksX + i);
          for (std::uint32_t m = start[b]; m < start[b + 1]; ++m) {
            const std::int64_t d = std::max(std::abs(memberX[m] - x), std::abs(memberY[m] - y));
            if (d < bestDistance || (d == bestDistance && best >= 0 &&
                                     (memberY[m] < bestY || (memberY[m] == bestY && memberX[m] < bestX)))) {
              bestDistance = d;
              bestY = memberY[m];
              bestX = memberX[m];
              best = memberColumn[m];
            }
          }
        }
      }
    }
    return best;
  }
};

// Joins the other flat partitions to the ground nearest first ([B] Algorithm 1; docs/ground.md, voxel
// columns), in one breadth-first sweep over the whole column index (gaps included) outward from the ground:
// each cell carries its nearest ground column; when the sweep first reaches a cell of an undecided partition,
// the partition joins if that cell's elevation is within height-threshold of the nearest ground column's (or,
// with slopeReach > 0, of the plane through the ground around it: see joins below), and then all its cells
// become sources themselves. Linear in the cells, where repeated rounds of a distance transform were
// quadratic in the partitions. Partitions farther than maxGapCells from the ground never join; that also
// bounds each re-relaxation.
//
// It needs no column index: columnCell (each column's cell, ascending: columns and cells both in x-major
// order, `height` cells per x) is searched for the few cells it reaches that hold undecided columns.
class NearestFirstJoin {
 public:
  NearestFirstJoin(const std::vector<Column>& columns, const std::vector<std::uint32_t>& columnCell,
                   std::size_t cells, std::int64_t width, std::int64_t height, std::size_t partitions,
                   double heightThreshold, std::int32_t maxGapCells, std::int32_t slopeReach,
                   const std::vector<float>& offsetX, const std::vector<float>& offsetY,
                   std::vector<std::uint8_t>& groundPartition)
      : columnCell_(columnCell),
        offsetX_(offsetX),
        offsetY_(offsetY),
        groundPartition_(groundPartition),
        width_(width),
        height_(height),
        partitions_(partitions),
        heightThreshold_(heightThreshold),
        // The 2-byte distances cap join-max-gap at 65,534 cells (13 km at 0.2 m; the CLI allows 10 km).
        maxGapCells_(std::min<std::int32_t>(maxGapCells, kUnreached - 1)),
        slopeReach_(slopeReach),
        slopeTest_(slopeReach > 0),
        blocksX_((width + kBlock - 1) / kBlock),
        blocksY_((height + kBlock - 1) / kBlock),
        blocks_(std::size_t(blocksX_ * blocksY_)),
        distance_(cells, kUnreached),
        undecided_(cells, 0) {
    indexPartitions(columns);
    if (slopeTest_) groundSumsOfBlock_.assign(blocks_, PlaneSums{});
  }

  // Per cell the step the sweep may first enter it at (0 in the border, which is never entered: distance 0
  // is never beaten).
  void boundStartSteps(std::int64_t border) {
    const std::vector<std::int32_t> bound = latestUsefulSteps();
    for (std::int64_t x = 0; x < width_; ++x)
      for (std::int64_t y = 0; y < height_; ++y) {
        const std::int64_t start =
            std::int64_t(bound[std::size_t((y / kBlock) * blocksX_ + x / kBlock)]) + kBlock;
        const bool inBorder = x < border || y < border || x >= width_ - border || y >= height_ - border;
        distance_[std::size_t(x * height_ + y)] =
            inBorder || start <= 0 ? 0 : std::uint16_t(std::min<std::int64_t>(kUnreached, start));
      }
  }

  // The sweep from the ground partitions; the partitions joined. A FIFO holding [head, tail); room for the
  // pushes ahead is made before they happen. The queue's state is held in locals of this one function: as
  // members, the queue's stores could alias them and the loop reloaded them for every neighbour (the
  // columns took 7-20 % longer).
  std::size_t sweep(const std::array<std::ptrdiff_t, 8>& around) {
    std::vector<Entry> frontier(1 << 14);
    std::size_t head = 0, tail = 0;
    auto makeRoom = [&](std::size_t pushes) {
      if (tail + pushes <= frontier.size()) return;
      // Drop the consumed front when it is most of the buffer: the FIFO holds only the live wavefront (a few
      // rows of cells), not every cell ever queued.
      if (2 * head >= tail) {
        std::copy(frontier.begin() + std::ptrdiff_t(head), frontier.begin() + std::ptrdiff_t(tail),
                  frontier.begin());
        tail -= head;
        head = 0;
      }
      if (tail + pushes > frontier.size()) frontier.resize(std::max(2 * frontier.size(), tail + pushes));
    };
    // A partition that joins becomes a source at distance 0, and the cells it is nearer to are relaxed
    // again, so its neighbours are tried against it, as repeated rounds would. Kept out of line: inlined into
    // the loop below, its registers pushed the loop's own onto the stack (the columns took 14 % longer).
    auto addSources = [&](std::size_t partition) __attribute__((noinline)) {
      makeRoom(memberStart_[partition + 1] - memberStart_[partition]);
      for (std::uint32_t m = memberStart_[partition]; m < memberStart_[partition + 1]; ++m)
        frontier[tail++] = becomeSource(members_[m]);
    };
    for (std::size_t p = 0; p < partitions_; ++p)
      if (groundPartition_[p]) addSources(p);
    std::size_t joined = 0;
    while (head < tail) {
      makeRoom(around.size());
      const Entry entry = frontier[head++];
      const std::uint32_t at = entry.cell;
      if (entry.steps != distance_[at]) continue;  // stale
      const std::int32_t step = entry.steps + 1;
      if (step > maxGapCells_) continue;
      const std::uint32_t source = entry.sourceColumn;
      std::uint16_t* const steps = distance_.data();
      Entry* queue = frontier.data();
      for (const std::ptrdiff_t offset : around) {
        const std::uint32_t to = std::uint32_t(std::ptrdiff_t(at) + offset);
        if (steps[to] <= step) continue;
        steps[to] = std::uint16_t(step);
        queue[tail++] = {to, std::uint16_t(step), source};
        if (!undecided_[to] || !joinsPartitionAt(source, to)) continue;
        ++joined;
        addSources(std::size_t(partitionOf_[columnAt(to)]));
        makeRoom(around.size());
        queue = frontier.data();
      }
    }
    return joined;
  }

 private:
  static constexpr std::uint16_t kUnreached = 0xFFFF;
  static constexpr std::int64_t kBlock = 8;
  static constexpr std::int32_t kFar = std::numeric_limits<std::int32_t>::max() / 4;

  // A FIFO entry: the steps and the source column it reached its cell with, so no cell stores its source. A
  // cell is queued again when a nearer source reaches it; the older entry is then stale (its steps are no
  // longer the cell's) and is skipped.
  struct Entry {
    std::uint32_t cell;
    std::uint16_t steps;
    std::uint32_t sourceColumn;
  };

  // Each partition's columns, in column order; each column's partition and elevation; the cells holding a
  // column of a partition not (yet) ground (a byte each, read before columnCell is searched).
  void indexPartitions(const std::vector<Column>& columns) {
    memberStart_.assign(partitions_ + 1, 0);
    partitionOf_.resize(columns.size());
    elevation_.resize(columns.size());
    for (std::size_t k = 0; k < columns.size(); ++k) {
      partitionOf_[k] = columns[k].partition;
      elevation_[k] = columns[k].elevation;
      if (columns[k].partition >= 0) ++memberStart_[std::size_t(columns[k].partition) + 1];
    }
    for (std::size_t p = 0; p < partitions_; ++p) memberStart_[p + 1] += memberStart_[p];
    members_.resize(memberStart_[partitions_]);
    std::vector<std::uint32_t> fill(memberStart_.begin(), memberStart_.end() - 1);
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (columns[k].partition >= 0) members_[fill[std::size_t(columns[k].partition)]++] = std::uint32_t(k);
    for (std::size_t k = 0; k < columns.size(); ++k)
      if (partitionOf_[k] >= 0 && !groundPartition_[std::size_t(partitionOf_[k])])
        undecided_[columnCell_[k]] = 1;
  }

  std::size_t blockOfCell(std::uint32_t at) const {
    const std::int64_t y = std::int64_t(at) % height_, x = std::int64_t(at) / height_;
    return std::size_t((y / kBlock) * blocksX_ + x / kBlock);
  }

  // A two-pass chamfer over the blocks: value = best of (value of a neighbour + change) (change +1 for a
  // distance, -kBlock for a bound that falls with distance).
  void chamfer(std::vector<std::int32_t>& value, std::int32_t change) const {
    const bool rising = change > 0;
    for (int pass = 0; pass < 2; ++pass)
      for (std::int64_t j = 0; j < blocksY_; ++j) {
        const std::int64_t by = pass == 0 ? j : blocksY_ - 1 - j, dy = pass == 0 ? -1 : 1;
        for (std::int64_t i = 0; i < blocksX_; ++i) {
          const std::int64_t bx = pass == 0 ? i : blocksX_ - 1 - i, dx = pass == 0 ? -1 : 1;
          std::int32_t& v = value[std::size_t(by * blocksX_ + bx)];
          auto from = [&](std::int64_t x, std::int64_t y) {
            if (x < 0 || y < 0 || x >= blocksX_ || y >= blocksY_) return;
            const std::int32_t candidate = value[std::size_t(y * blocksX_ + x)] + change;
            v = rising ? std::min(v, candidate) : std::max(v, candidate);
          };
          from(bx + dx, by);
          from(bx - 1, by + dy);
          from(bx, by + dy);
          from(bx + 1, by + dy);
        }
      }
  }

  // The sweep only matters where it can still bring an undecided column nearer to the ground than it will be
  // anyway. Every undecided column u has an upper bound reach(u) on its distance to the ground: maxGapCells,
  // or less where the first ground lies near. A relaxation of cell c at step t can only improve u when
  // t + cheb(c, u) < reach(u), so c is not worth entering at step start(c) = max over u of
  // (reach(u) - cheb(c, u)) + 1 or later, and neither is anything the sweep would reach through it then
  // (start falls by at most one a step); its distance starts at that step instead of "unreached" (the check
  // that skips nearer cells skips it too). Both are bounded over blocks of kBlock x kBlock cells (block
  // distance b: at least (b - 1) * kBlock + 1 and at most (b + 1) * kBlock - 1 cells), by chessboard
  // transforms over the blocks. On a KITTI frame the bounds leave out the box's corners beyond the scan and
  // the lee of the buildings. Per block: start is at most the value returned + kBlock.
  std::vector<std::int32_t> latestUsefulSteps() const {
    // Blocks to the nearest block holding ground: an undecided column b blocks away lies at most
    // (b + 1) * kBlock - 1 cells from the ground.
    std::vector<std::int32_t> blocksToGround(blocks_, kFar);
    for (std::size_t k = 0; k < partitionOf_.size(); ++k)
      if (partitionOf_[k] >= 0 && groundPartition_[std::size_t(partitionOf_[k])])
        blocksToGround[blockOfCell(columnCell_[k])] = 0;
    chamfer(blocksToGround, 1);
    // Per block the largest reach of its undecided columns, then the largest reach(u) - kBlock * b over the
    // blocks b away (b >= 1 blocks away lie at least (b - 1) * kBlock + 1 cells away; the block itself is
    // bounded by reach + 1 <= reach + kBlock).
    std::vector<std::int32_t> bound(blocks_, -kFar);
    for (std::size_t k = 0; k < partitionOf_.size(); ++k)
      if (undecided_[columnCell_[k]]) {
        const std::size_t block = blockOfCell(columnCell_[k]);
        bound[block] = std::int32_t(
            std::min<std::int64_t>(maxGapCells_, (std::int64_t(blocksToGround[block]) + 1) * kBlock - 1));
      }
    chamfer(bound, -std::int32_t(kBlock));
    return bound;
  }

  // An undecided cell joins when its elevation is within height-threshold of its nearest ground column's
  // ([B]). With join-slope-radius (ours) it also joins when within height-threshold of the ground around it:
  // the plane through the ground columns of the blocks within slopeReach cells of it (least squares, at
  // least 6 columns). Across the gap a trunk or a shrub leaves on a 20-degree hillside the terrain rises
  // 0.36 m a metre, which [B]'s test of two elevations takes for a step; the ground on the sides of the gap
  // gives the slope, and a wrongly joined column among the many the plane spans moves it little (extending
  // the plane of the nearest column's own partition instead let each wrong join decide the next ones:
  // docs/ground.md). Each block keeps the plane sums of its ground columns (in cells from its corner), so a
  // test adds up at most nine blocks' sums instead of reading every cell of its window.
  bool joins(std::uint32_t source, std::uint32_t at, std::size_t column) const {
    if (std::abs(elevation_[column] - elevation_[source]) < heightThreshold_) return true;
    if (!slopeTest_) return false;
    const std::int64_t x = std::int64_t(at) / height_, y = std::int64_t(at) % height_;
    const std::int64_t lowX = std::max<std::int64_t>(0, x - slopeReach_) / kBlock,
                       highX = std::min<std::int64_t>(width_ - 1, x + slopeReach_) / kBlock,
                       lowY = std::max<std::int64_t>(0, y - slopeReach_) / kBlock,
                       highY = std::min<std::int64_t>(height_ - 1, y + slopeReach_) / kBlock;
    PlaneSums sums;
    for (std::int64_t by = lowY; by <= highY; ++by)
      for (std::int64_t bx = lowX; bx <= highX; ++bx)
        sums.addShifted(groundSumsOfBlock_[std::size_t(by * blocksX_ + bx)],
                        double(bx * kBlock - x) - offsetX_[column],
                        double(by * kBlock - y) - offsetY_[column]);
    constexpr double kMinPlaneColumns = 6;
    double plane[3];
    return sums.count >= kMinPlaneColumns && sums.solve(plane[0], plane[1], plane[2]) &&
           std::abs(double(elevation_[column]) - plane[0]) < heightThreshold_;
  }

  // The column in cell `at` (columnCell is ascending: columns and cells both in x-major order).
  std::size_t columnAt(std::uint32_t at) const {
    return std::size_t(std::lower_bound(columnCell_.begin(), columnCell_.end(), at) - columnCell_.begin());
  }

  // The undecided partition of the column in cell `at`, first reached from `source`, joins the ground:
  // marked so, true. False when it is ground already or fails the test. Out of line, as addSources.
  [[gnu::noinline]] bool joinsPartitionAt(std::uint32_t source, std::uint32_t at) {
    const std::size_t k = columnAt(at);
    const std::size_t partition = std::size_t(partitionOf_[k]);
    if (groundPartition_[partition] || !joins(source, at, k)) return false;
    groundPartition_[partition] = 1;
    return true;
  }

  // Column k becomes a source: its cell at distance 0, decided, its plane sums in its block; its entry.
  Entry becomeSource(std::uint32_t k) {
    const std::uint32_t at = columnCell_[k];
    distance_[at] = 0;
    undecided_[at] = 0;
    if (slopeTest_) {
      const std::int64_t x = std::int64_t(at) / height_, y = std::int64_t(at) % height_;
      groundSumsOfBlock_[blockOfCell(at)].add(double(x % kBlock) + offsetX_[k],
                                              double(y % kBlock) + offsetY_[k], elevation_[k]);
    }
    return {at, 0, k};
  }

  const std::vector<std::uint32_t>& columnCell_;
  const std::vector<float>&offsetX_, &offsetY_;
  std::vector<std::uint8_t>& groundPartition_;
  std::int64_t width_, height_;
  std::size_t partitions_;
  double heightThreshold_;
  std::int32_t maxGapCells_, slopeReach_;
  bool slopeTest_;
  std::int64_t blocksX_, blocksY_;
  std::size_t blocks_;
  std::vector<std::uint32_t> memberStart_, members_;
  std::vector<std::int32_t> partitionOf_;
  std::vector<float> elevation_;
  // Per cell the breadth-first steps to its nearest source column, 2 bytes: the check made for every
  // neighbour reads only these (the distances of a KITTI frame's 400,000 cells fit in the L2 cache), and the
  // source column travels with the FIFO entries.
  std::vector<std::uint16_t> distance_;
  std::vector<std::uint8_t> undecided_;
  std::vector<PlaneSums> groundSumsOfBlock_;
};

// The join of [B] Algorithm 1 over the column index; returns the partitions joined.
std::size_t joinPartitionsNearestFirst(const std::vector<Column>& columns,
                                       const std::vector<std::uint32_t>& columnCell, std::size_t cells,
                                       std::int64_t width, std::int64_t height, std::int64_t border,
                                       const std::array<std::ptrdiff_t, 8>& around, std::size_t partitions,
                                       double heightThreshold, std::int32_t maxGapCells,
                                       std::int32_t slopeReach, const std::vector<float>& offsetX,
                                       const std::vector<float>& offsetY,
                                       std::vector<std::uint8_t>& groundPartition) {
  NearestFirstJoin join(columns, columnCell, cells, width, height, partitions, heightThreshold, maxGapCells,
                        slopeReach, offsetX, offsetY, groundPartition);
  join.boundStartSteps(border);
  return join.sweep(around);
}

// [B] Algorithm 2's adjacency: unites the object voxels (objectPoints > 0) within link voxels of each other
// on every axis. Half of the neighbourhood suffices (each pair is seen from one side): the voxels above in
// the same column, and the voxels within link in z of the columns ahead (dx > 0, or dx = 0 and dy > 0).
// Columns are runs of the sorted voxels, so no hashing is needed.
//
// Per column its runs of object voxels, bottom up, each run's voxels at most link apart in z: a run is one
// segment already (joined voxel to voxel as it is found), so columns are joined run to run. Two runs of
// neighbouring columns hold voxels at most link apart in z exactly when their z ranges, widened by link,
// overlap: a run's gaps are narrower than link, so the other run cannot fall between its voxels. A wall's
// columns hold one run of tens of voxels each, which had been tried voxel against voxel.
//
// The columns holding runs are in (x, y) order, so the neighbours ahead are found by walking them: the ones
// after a column in its own row x up to y + link, and in each row x + dx (dx = 1 .. link) the ones from
// y - link to y + link, from a cursor per row that only moves forward. It had read a dense index of every
// cell of the cloud's box, which on a KITTI frame (396,000 cells for 20,000 columns) made the peak of the
// segments' memory.
void uniteAdjacentObjectVoxels(const std::vector<Column>& columns, const std::vector<Voxel>& voxels,
                               const std::vector<std::uint32_t>& objectPoints, std::int32_t link,
                               std::vector<std::uint32_t>& parent) {
  struct ObjectRun {
    std::uint32_t first;     // its lowest voxel
    std::int32_t low, high;  // z range (voxels)
  };
  struct ObjectColumn {
    std::int32_t x, y;
    std::uint32_t runs, runsEnd;  // its runs are objectRuns[runs .. runsEnd)
  };
  std::vector<ObjectRun> objectRuns;
  std::vector<ObjectColumn> objectColumns;
  for (std::size_t k = 0; k < columns.size(); ++k) {
    const std::uint32_t firstRun = std::uint32_t(objectRuns.size());
    const std::uint32_t end =
        k + 1 < columns.size() ? columns[k + 1].firstVoxel : std::uint32_t(voxels.size());
    for (std::uint32_t v = columns[k].firstVoxel; v < end; ++v) {
      if (!objectPoints[v]) continue;
      const std::int32_t z = voxels[v].key.z;
      if (objectRuns.size() > firstRun && z - objectRuns.back().high <= link) {
        objectRuns.back().high = z;
        unite(parent, objectRuns.back().first, v);
      } else {
        objectRuns.push_back({v, z, z});
      }
    }
    if (objectRuns.size() > firstRun)
      objectColumns.push_back({columns[k].x, columns[k].y, firstRun, std::uint32_t(objectRuns.size())});
  }
  // The condition is that [low, high + link] of the two overlap, and those ranges are disjoint and rising
  // within a column (runs lie more than link apart): a merge finds every overlapping pair.
  auto uniteRuns = [&](const ObjectColumn& a, const ObjectColumn& b) {
    std::uint32_t i = a.runs, j = b.runs;
    while (i < a.runsEnd && j < b.runsEnd) {
      const ObjectRun &mine = objectRuns[i], &theirs = objectRuns[j];
      if (mine.high + link >= theirs.low && theirs.high + link >= mine.low)
        unite(parent, mine.first, theirs.first);
      if (mine.high < theirs.high)
        ++i;
      else
        ++j;
    }
  };
  const std::size_t count = objectColumns.size();
  auto inRow = [&](std::size_t b, std::int64_t x, std::int64_t highY) {
    return b < count && objectColumns[b].x == x && objectColumns[b].y <= highY;
  };
  std::vector<std::size_t> cursor(std::size_t(link), 0);  // per row ahead: cursor[dx - 1]
  for (std::size_t a = 0; a < count; ++a) {
    const ObjectColumn& c = objectColumns[a];
    const std::int64_t lowY = std::int64_t(c.y) - link, highY = std::int64_t(c.y) + link;
    for (std::size_t b = a + 1; inRow(b, c.x, highY); ++b) uniteRuns(c, objectColumns[b]);
    for (std::int64_t dx = 1; dx <= link; ++dx) {
      const std::int64_t x = std::int64_t(c.x) + dx;
      std::size_t& b = cursor[std::size_t(dx - 1)];
      while (b < count && (objectColumns[b].x < x || (objectColumns[b].x == x && objectColumns[b].y < lowY)))
        ++b;
      for (std::size_t o = b; inRow(o, x, highY); ++o) uniteRuns(c, objectColumns[o]);
    }
  }
}

// [B] Algorithms 1-2 over one cloud, phase by phase in the paper's order; the state the phases share.
class ColumnSegmentation {
 public:
  ColumnSegmentation(const PointCloud& cloud, const ColumnGroundParams& params, ColumnGroundResult& result,
                     const std::vector<std::pair<std::uint32_t, std::uint32_t>>* pointLinks,
                     const std::vector<std::uint8_t>* givenClasses)
      : cloud_(cloud),
        params_(params),
        result_(result),
        pointLinks_(pointLinks),
        givenClasses_(givenClasses),
        n_(cloud.size()),
        // Algorithm 1 runs unless the ground is known (given) or absent (no-ground).
        extractGround_(!params.noGround && !givenClasses) {}

  void run() {
    result_ = {};
    result_.classification.assign(n_, code(PointClass::Noise));
    result_.segment.assign(n_, 0);
    buildVoxels();
    if (grid_.voxels().empty()) return;
    buildColumns();
    sizeColumnIndex();
    if (extractGround_)
      buildCellIndex();  // what reads it: the partitions, the surface test and the edge band
    if (extractGround_) findFlatPartitions();
    if (extractGround_ && (params_.surfaceTolerance > 0 || params_.joinSlopeRadius > 0))
      measureColumnPlaces();
    result_.stats.partitions = partitionSize_.size();
    for (const auto& c : columns_) result_.stats.flatColumns += c.flat;
    chooseGroundPartitions();
    markGroundColumns();
    if (params_.surfaceTolerance > 0 && extractGround_) removeRaisedSurfaces();
    objectPoints_.assign(grid_.voxels().size(), 0);
    if (givenClasses_)
      labelPointsByGivenGround();
    else
      labelPointsByGroundColumns();
    std::vector<std::int32_t>().swap(cell_);  // the segments walk the columns instead
    linkObjectVoxels();
    if (params_.trees.separate && !params_.noGround) separateTrees();
    numberSegments();
    summariseSegments();
  }

 private:
  void buildVoxels();
  void buildColumns();
  void sizeColumnIndex();
  void buildCellIndex();
  std::size_t cellIndex(std::int64_t x, std::int64_t y) const {
    return std::size_t((x - minX_ + kBorder) * height_ + (y - minY_ + kBorder));
  }
  void findFlatPartitions();
  void measureColumnPlaces();
  void chooseGroundPartitions();
  void markGroundColumns();
  void removeRaisedSurfaces();
  void fitSurfaceResiduals(std::vector<float>& residual) const;
  void labelPointsByGivenGround();
  void labelPointsByGroundColumns();
  void widenGroundAtObjectFeet(std::vector<float>& groundElevationOfVoxel,
                               std::vector<std::uint8_t>& edgeVoxel);
  void linkObjectVoxels();
  void separateTrees();
  // The ground columns by blocks, built once the ground is final (the tree separation and the segments'
  // summaries both ask for the ground nearest to a cell).
  const GroundBlocks& finalGroundBlocks() {
    if (!groundBlocksBuilt_) groundBlocks_.build(columns_, groundColumn_, minX_, minY_, maxX_, maxY_);
    groundBlocksBuilt_ = true;
    return groundBlocks_;
  }
  void numberSegments();
  void summariseSegments();

  // Empty cells of border all round, so the 8 neighbours of a column's cell are always inside the index
  // (offsets instead of coordinates and bounds checks in the sweeps).
  static constexpr std::int64_t kBorder = 1;

  const PointCloud& cloud_;
  const ColumnGroundParams& params_;
  ColumnGroundResult& result_;
  const std::vector<std::pair<std::uint32_t, std::uint32_t>>* pointLinks_;
  const std::vector<std::uint8_t>* givenClasses_;
  const std::size_t n_;
  const bool extractGround_;
  VoxelGrid grid_;
  std::vector<Column> columns_;
  // A dense 2D index of the columns over their bounding box: cell -> column, -1 for none.
  std::int32_t minX_ = 0, maxX_ = 0, minY_ = 0, maxY_ = 0;
  std::int64_t width_ = 0, height_ = 0;
  std::size_t cells_ = 0;
  std::vector<std::int32_t> cell_;
  std::array<std::ptrdiff_t, 8> around_{};  // the 8 neighbours' offsets, dy = -1..1, dx = -1..1
  std::vector<std::size_t> partitionSize_;
  std::vector<float> offsetX_, offsetY_;  // where in its cell a column's lowest-run points lie
  std::vector<std::uint8_t> groundPartition_, groundColumn_;
  std::vector<std::uint32_t> objectPoints_;  // per voxel its object (non-ground) points
  std::vector<std::uint32_t> parent_, idOfVoxel_;
  std::uint32_t segments_ = 0;
  GroundBlocks groundBlocks_;
  bool groundBlocksBuilt_ = false;
};

void ColumnSegmentation::buildVoxels() {
  if (givenClasses_) {
    std::vector<std::uint8_t> usable(n_);
    for (std::size_t i = 0; i < n_; ++i) usable[i] = (*givenClasses_)[i] != code(PointClass::Noise);
    grid_.build(cloud_, params_.resolution, usable);
  } else {
    grid_.build(cloud_, params_.resolution);
  }
  result_.stats.voxels = grid_.voxels().size();
}

// Columns: voxels sorted by (x, y, z) come column after column, bottom up. Each column's lowest run of
// contiguous voxels is flat when it is thin (max-run-voxels) and its points' height spread is below
// sd-threshold ([B] Algorithm 1).
void ColumnSegmentation::buildColumns() {
  const auto& voxels = grid_.voxels();
  {
    std::size_t count = 0;  // reserved exactly: doubling would leave up to half of it unused at the peak
    for (std::size_t v = 0; v < voxels.size(); ++v)
      count += v == 0 || voxels[v].key.x != voxels[v - 1].key.x || voxels[v].key.y != voxels[v - 1].key.y;
    columns_.reserve(count);
  }
  for (std::uint32_t v = 0; v < voxels.size();) {
    Column c;
    c.x = voxels[v].key.x;
    c.y = voxels[v].key.y;
    c.firstVoxel = v;
    std::uint32_t end = v + 1;
    while (end < voxels.size() && voxels[end].key.x == c.x && voxels[end].key.y == c.y &&
           voxels[end].key.z == voxels[end - 1].key.z + 1)
      ++end;
    c.runEnd = end;
    // The run's points together: combine the voxels' counts, means and second moments (Chan et al.), from
    // the first voxel's own (what the combination gives it, exactly, without its two divisions).
    double count = voxels[v].count, mean = voxels[v].meanZ, m2 = voxels[v].m2z;
    for (std::uint32_t k = v + 1; k < end; ++k) {
      const double nb = voxels[k].count, delta = voxels[k].meanZ - mean;
      const double total = count + nb;
      mean += delta * nb / total;
      m2 += voxels[k].m2z + delta * delta * count * nb / total;
      count = total;
    }
    const double sd = count > 1 ? std::sqrt(m2 / count) : 0.0;
    c.elevation = float(mean);
    c.flat = int(end - v) <= params_.maxRunVoxels && sd < params_.sdThreshold;
    columns_.push_back(c);
    // Skip the overhangs above the lowest run.
    while (end < voxels.size() && voxels[end].key.x == c.x && voxels[end].key.y == c.y) ++end;
    v = end;
  }
  result_.stats.columns = columns_.size();
}

void ColumnSegmentation::sizeColumnIndex() {
  minX_ = maxX_ = columns_[0].x;
  minY_ = maxY_ = columns_[0].y;
  for (const auto& c : columns_) {
    minX_ = std::min(minX_, c.x);
    maxX_ = std::max(maxX_, c.x);
    minY_ = std::min(minY_, c.y);
    maxY_ = std::max(maxY_, c.y);
  }
  width_ = std::int64_t(maxX_) - minX_ + 1 + 2 * kBorder;
  height_ = std::int64_t(maxY_) - minY_ + 1 + 2 * kBorder;
  if (width_ * height_ > 400000000LL)  // also keeps cell indices within 32 bits
    throw UsageError("the cloud covers more than 4e8 columns of " + std::to_string(params_.resolution) +
                     " m; use a coarser res");
  cells_ = std::size_t(width_ * height_);
  int k = 0;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (dx != 0 || dy != 0) around_[std::size_t(k++)] = std::ptrdiff_t(dx * height_ + dy);
}

void ColumnSegmentation::buildCellIndex() {
  cell_.assign(cells_, -1);
  for (std::size_t k = 0; k < columns_.size(); ++k)
    cell_[cellIndex(columns_[k].x, columns_[k].y)] = std::int32_t(k);
}

// Flat partitions: 8-connected flat cells whose elevations differ by less than height-threshold. A
// union-find in column order over the half of the neighbourhood ahead (each pair is seen from one side)
// reads the column index front to back; partitions are numbered by their first column.
void ColumnSegmentation::findFlatPartitions() {
  std::vector<std::uint32_t> parent;
  resetUnionFind(parent, columns_.size());
  const std::array<std::ptrdiff_t, 4> aheadCells = {1, height_ - 1, height_, height_ + 1};
  // Per column, one place up (place 0: no column, as the index's -1), its elevation if flat and NaN if not,
  // which fails the test below: one load and one branch a neighbour.
  std::vector<float> flatElevationOfPlace(columns_.size() + 1, std::numeric_limits<float>::quiet_NaN());
  for (std::size_t k = 0; k < columns_.size(); ++k)
    if (columns_[k].flat) flatElevationOfPlace[k + 1] = columns_[k].elevation;
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const Column& c = columns_[k];
    if (!c.flat) continue;
    const std::size_t at = cellIndex(c.x, c.y);
    for (const std::ptrdiff_t offset : aheadCells) {
      const std::int32_t other = cell_[std::size_t(std::ptrdiff_t(at) + offset)];
      if (std::abs(flatElevationOfPlace[std::size_t(other + 1)] - c.elevation) < params_.heightThreshold)
        unite(parent, std::uint32_t(k), std::uint32_t(other));
    }
  }
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    if (!columns_[k].flat) continue;
    const std::uint32_t root = findRoot(parent, std::uint32_t(k));
    if (root == k) {
      columns_[k].partition = std::int32_t(partitionSize_.size());
      partitionSize_.push_back(0);
    } else {
      columns_[k].partition = columns_[root].partition;  // the root comes first
    }
    ++partitionSize_[std::size_t(columns_[k].partition)];
  }
}

// Where in its cell each column's lowest-run points lie (their mean, in cells from the cell's corner), for
// the planes the surface test and the slope-following join fit through the columns: on a 20-degree slope a
// cell's centre stands for positions up to a quarter metre off, 0.09 m of elevation at 0.5 m cells, which
// had doubled the spread the surface test measures (docs/ground.md). Airborne data hold about one return a
// column, so the mean is that return's place.
void ColumnSegmentation::measureColumnPlaces() {
  constexpr std::uint32_t kNoColumn = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> lowestRunColumn(grid_.voxels().size(), kNoColumn);
  for (std::size_t k = 0; k < columns_.size(); ++k)
    for (std::uint32_t v = columns_[k].firstVoxel; v < columns_[k].runEnd; ++v)
      lowestRunColumn[v] = std::uint32_t(k);
  std::vector<double> sumX(columns_.size(), 0.0), sumY(columns_.size(), 0.0);
  std::vector<std::uint32_t> count(columns_.size(), 0);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::int32_t v = grid_.voxelOfPoint()[i];
    if (v < 0 || lowestRunColumn[std::size_t(v)] == kNoColumn) continue;
    const std::uint32_t k = lowestRunColumn[std::size_t(v)];
    sumX[k] += cloud_.points[i].x;
    sumY[k] += cloud_.points[i].y;
    ++count[k];
  }
  offsetX_.assign(columns_.size(), 0.5f);
  offsetY_.assign(columns_.size(), 0.5f);
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    if (!count[k]) continue;
    offsetX_[k] = float(sumX[k] / count[k] / params_.resolution - columns_[k].x);
    offsetY_[k] = float(sumY[k] / count[k] / params_.resolution - columns_[k].y);
  }
}

// The ground partitions: the largest, and those joined to it nearest first ([B] Algorithm 1); with --fast,
// every partition of at least min-partition-cells.
void ColumnSegmentation::chooseGroundPartitions() {
  groundPartition_.assign(partitionSize_.size(), 0);
  if (partitionSize_.empty() || !extractGround_) return;
  if (params_.fast) {
    for (std::size_t p = 0; p < partitionSize_.size(); ++p)
      groundPartition_[p] = partitionSize_[p] >= std::size_t(params_.minPartitionCells);
    return;
  }
  groundPartition_[std::size_t(std::max_element(partitionSize_.begin(), partitionSize_.end()) -
                               partitionSize_.begin())] = 1;
  std::vector<std::uint32_t> columnCell(columns_.size());
  for (std::size_t k = 0; k < columns_.size(); ++k)
    columnCell[k] = std::uint32_t(cellIndex(columns_[k].x, columns_[k].y));
  // The sweep finds columns through columnCell, so the column index is let go meanwhile: the sweep's own
  // per-cell arrays are the peak of a spinning frame's memory (KITTI: 396,000 cells for 20,000 columns).
  std::vector<std::int32_t>().swap(cell_);
  result_.stats.joinedPartitions = joinPartitionsNearestFirst(
      columns_, columnCell, cells_, width_, height_, kBorder, around_, partitionSize_.size(),
      params_.heightThreshold, std::int32_t(std::ceil(params_.joinMaxGap / params_.resolution)),
      std::int32_t(std::ceil(params_.joinSlopeRadius / params_.resolution)), offsetX_, offsetY_,
      groundPartition_);
  buildCellIndex();
}

void ColumnSegmentation::markGroundColumns() {
  groundColumn_.assign(columns_.size(), 0);
  for (std::size_t k = 0; k < columns_.size(); ++k)
    groundColumn_[k] = columns_[k].partition >= 0 && groundPartition_[std::size_t(columns_[k].partition)];
}

// Each ground column's height above the plane (least squares) through the other ground columns within
// surface-radius (NaN: too few of them for a plane).
void ColumnSegmentation::fitSurfaceResiduals(std::vector<float>& residual) const {
  const int reach = int(std::ceil(params_.surfaceRadius / params_.resolution));
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    if (!groundColumn_[k]) continue;
    const Column& c = columns_[k];
    // z = a + b dx + c dy over the neighbours, in cell units around this column.
    PlaneSums sums;
    for (int dy = -reach; dy <= reach; ++dy) {
      const std::int64_t y = std::int64_t(c.y) + dy;
      if (y < minY_ || y > maxY_) continue;
      for (int dx = -reach; dx <= reach; ++dx) {
        const std::int64_t x = std::int64_t(c.x) + dx;
        if ((dx == 0 && dy == 0) || x < minX_ || x > maxX_) continue;
        const std::int32_t other = cell_[cellIndex(x, y)];
        if (other < 0 || !groundColumn_[std::size_t(other)]) continue;
        sums.add(double(dx) + offsetX_[std::size_t(other)] - offsetX_[k],
                 double(dy) + offsetY_[std::size_t(other)] - offsetY_[k],
                 columns_[std::size_t(other)].elevation);
      }
    }
    constexpr double kMinPlaneColumns = 6;  // fewer neighbours fit no trustworthy plane
    double plane[3];
    if (sums.count < kMinPlaneColumns || !sums.solve(plane[0], plane[1], plane[2])) continue;
    residual[k] = float(double(c.elevation) - plane[0]);
  }
}

// Surface test (ours): a ground column standing more than surface-tolerance above the plane fitted to the
// other ground columns within surface-radius is the flat top of low vegetation or an object, not ground.
// Airborne data under canopy has many columns whose lowest return is a shrub: flat, and within
// height-threshold of its neighbours, so [B]'s partitions take it in; a plane, unlike a height step, follows
// the slope of the terrain around it. Each pass fits to the columns the last kept (the shrubs it removed no
// longer lift the planes of their neighbours), to a fixed point or surface-passes.
void ColumnSegmentation::removeRaisedSurfaces() {
  std::vector<std::uint8_t> demoted(columns_.size(), 0);
  std::vector<float> residual(columns_.size(), std::numeric_limits<float>::quiet_NaN());
  double tolerance = params_.surfaceTolerance;
  result_.stats.surfaceTolerance = tolerance;
  for (int pass = 0; pass < params_.surfacePasses; ++pass) {
    std::size_t removed = 0;
    fitSurfaceResiduals(residual);
    // Ours, surface-noise-factor: the tolerance follows how far the terrain itself strays from the planes
    // (range noise, and curvature a plane over surface-radius misses), measured in the first pass. Shrub
    // tops lie above their planes, so only the columns below theirs measure it: a robust scale from the
    // median depth below (1.4826 x the median absolute deviation is a normal law's sigma).
    if (pass == 0 && params_.surfaceNoiseFactor > 0) {
      std::vector<float> depth;
      for (std::size_t k = 0; k < columns_.size(); ++k)
        if (groundColumn_[k] && residual[k] < 0) depth.push_back(-residual[k]);
      if (!depth.empty()) {
        std::nth_element(depth.begin(), depth.begin() + std::ptrdiff_t(depth.size() / 2), depth.end());
        const double sigma = 1.4826 * double(depth[depth.size() / 2]);
        tolerance = std::max(params_.surfaceTolerance, params_.surfaceNoiseFactor * sigma);
      }
      result_.stats.surfaceTolerance = tolerance;
    }
    for (std::size_t k = 0; k < columns_.size(); ++k) {
      if (!groundColumn_[k] || !(residual[k] > tolerance)) continue;
      demoted[k] = 1;
      ++removed;
    }
    std::fill(residual.begin(), residual.end(), std::numeric_limits<float>::quiet_NaN());
    for (std::size_t k = 0; k < columns_.size(); ++k)
      if (demoted[k]) groundColumn_[k] = 0;
    result_.stats.surfaceRemovedColumns += removed;
    if (removed == 0) break;
  }
}

// The given ground: its points are ground, each column's ground elevation is the mean height of its ground
// points, the rest are objects.
void ColumnSegmentation::labelPointsByGivenGround() {
  const auto& voxels = grid_.voxels();
  const auto& voxelOfPoint = grid_.voxelOfPoint();
  std::vector<std::uint32_t> columnOfVoxel(voxels.size());
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const std::uint32_t end =
        k + 1 < columns_.size() ? columns_[k + 1].firstVoxel : std::uint32_t(voxels.size());
    for (std::uint32_t v = columns_[k].firstVoxel; v < end; ++v) columnOfVoxel[v] = std::uint32_t(k);
  }
  std::vector<double> groundSum(columns_.size(), 0.0);
  std::vector<std::uint32_t> groundCount(columns_.size(), 0);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::int32_t v = voxelOfPoint[i];
    if (v < 0) continue;
    if ((*givenClasses_)[i] == code(PointClass::Ground)) {
      result_.classification[i] = code(PointClass::Ground);
      ++result_.stats.groundPoints;
      const std::uint32_t k = columnOfVoxel[std::size_t(v)];
      groundSum[k] += cloud_.points[i].z;
      ++groundCount[k];
    } else {
      result_.classification[i] = code(PointClass::Unclassified);
      ++objectPoints_[std::size_t(v)];
    }
  }
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    if (!groundCount[k]) continue;
    groundColumn_[k] = 1;
    columns_[k].elevation = float(groundSum[k] / groundCount[k]);
    ++result_.stats.groundColumns;
  }
}

// Point labels: in a ground column only the lowest run's points within ground-band of the elevation. Per
// voxel first (the elevation its ground points are tested against, or NaN where none can be ground), then
// the points in input order: reading the cloud front to back rather than gathering it voxel by voxel.
void ColumnSegmentation::labelPointsByGroundColumns() {
  const auto& voxelOfPoint = grid_.voxelOfPoint();
  std::vector<float> groundElevationOfVoxel(grid_.voxels().size(), std::numeric_limits<float>::quiet_NaN());
  for (std::size_t columnIndex = 0; columnIndex < columns_.size(); ++columnIndex) {
    if (!groundColumn_[columnIndex]) continue;
    ++result_.stats.groundColumns;
    const Column& c = columns_[columnIndex];
    for (std::uint32_t v = c.firstVoxel; v < c.runEnd; ++v) groundElevationOfVoxel[v] = c.elevation;
  }
  std::vector<std::uint8_t> edgeVoxel;  // its elevation is its ground neighbours', tested against edge-band
  if (params_.edgeBand > 0 && extractGround_) widenGroundAtObjectFeet(groundElevationOfVoxel, edgeVoxel);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::int32_t v = voxelOfPoint[i];
    if (v < 0) continue;
    // NaN compares false: such a voxel's points are all objects.
    const double band =
        !edgeVoxel.empty() && edgeVoxel[std::size_t(v)] ? params_.edgeBand : params_.groundBand;
    if (std::abs(cloud_.points[i].z - groundElevationOfVoxel[std::size_t(v)]) <= band) {
      result_.classification[i] = code(PointClass::Ground);
      ++result_.stats.groundPoints;
    } else {
      result_.classification[i] = code(PointClass::Unclassified);
      ++objectPoints_[std::size_t(v)];
    }
  }
}

// Ours, edge-band: a column beside the ground that is not ground itself, because an object's side stands in
// it and its lowest run is too thick or too uneven to be flat ([B] A2.3), still has the ground at its foot:
// its lowest run's points within edge-band of the mean elevation of the ground columns among its 8
// neighbours are ground. Tighter than ground-band, which would take the foot of every wall and pole with it.
// A terrestrial station 3 m from a car saw 8,000 road returns in the band round the car, and they joined the
// car's segment (docs/ground.md).
void ColumnSegmentation::widenGroundAtObjectFeet(std::vector<float>& groundElevationOfVoxel,
                                                 std::vector<std::uint8_t>& edgeVoxel) {
  const auto& voxels = grid_.voxels();
  edgeVoxel.assign(voxels.size(), 0);
  // Per column, one place up (place 0: no column, as the index's -1), its elevation if it is ground and 0 if
  // not: the neighbours are summed without a branch on each (which of them are ground follows no pattern;
  // the branches had cost a KITTI frame 0.27 ms).
  std::vector<float> groundElevationOfPlace(columns_.size() + 1, 0.0f);
  std::vector<std::uint8_t> groundPlace(columns_.size() + 1, 0);
  for (std::size_t k = 0; k < columns_.size(); ++k)
    if (groundColumn_[k]) {
      groundElevationOfPlace[k + 1] = columns_[k].elevation;
      groundPlace[k + 1] = 1;
    }
  for (std::size_t columnIndex = 0; columnIndex < columns_.size(); ++columnIndex) {
    if (groundColumn_[columnIndex]) continue;
    const Column& c = columns_[columnIndex];
    double sum = 0;  // adding 0 for the others leaves it exactly as the ground columns' sum
    int count = 0;
    const std::size_t at = cellIndex(c.x, c.y);
    for (const std::ptrdiff_t offset : around_) {  // the border keeps them inside the index
      const std::size_t place = std::size_t(cell_[std::size_t(std::ptrdiff_t(at) + offset)] + 1);
      sum += groundElevationOfPlace[place];
      count += groundPlace[place];
    }
    if (count == 0) continue;
    // Only where the column's lowest run starts at that ground (its first voxel holds it, or the one above
    // does): a column whose run starts lower stands beside a "ground" column on an object (a VLP-32C ring
    // level along a wall), and taking its points would carry that error on.
    const float elevation = float(sum / count);
    const std::int64_t groundVoxel = std::int64_t(std::floor(double(elevation) / params_.resolution));
    const std::int64_t firstZ = voxels[c.firstVoxel].key.z;
    if (firstZ < groundVoxel - 1 || firstZ > groundVoxel) continue;
    for (std::uint32_t v = c.firstVoxel; v < c.runEnd; ++v) {
      groundElevationOfVoxel[v] = elevation;
      edgeVoxel[v] = 1;
    }
  }
}

// [B] Algorithm 2: voxels holding non-ground points, overhangs included, joined by 26-adjacency (link-radius
// 1; a larger radius links voxels up to that many voxels apart on each axis, for sparse data), then by the
// scan links and the given point links.
void ColumnSegmentation::linkObjectVoxels() {
  const auto& voxels = grid_.voxels();
  const auto& voxelOfPoint = grid_.voxelOfPoint();
  resetUnionFind(parent_, voxels.size());
  uniteAdjacentObjectVoxels(columns_, voxels, objectPoints_, std::max(1, params_.linkRadius), parent_);
  // Scan links join what voxel adjacency leaves apart on a surface seen at a grazing angle (scan_links.h).
  if (params_.scanLinks.distance > 0 || params_.scanLinks.lineDistance > 0) {
    std::vector<std::int32_t> group(n_, -1);
    for (std::size_t i = 0; i < n_; ++i) {
      const std::int32_t v = voxelOfPoint[i];
      if (v >= 0 && objectPoints_[std::size_t(v)] && result_.classification[i] != code(PointClass::Ground))
        group[i] = v;
    }
    std::vector<std::pair<std::int32_t, std::int32_t>> links;
    findScanLinks(cloud_, group, params_.scanLinks, links, result_.stats.scanLinks);
    for (const auto& [a, b] : links) unite(parent_, std::uint32_t(a), std::uint32_t(b));
  }
  // Links between points from elsewhere (a spinning sensor's range-image neighbours: ring_links.h) join the
  // voxels of two object points.
  if (pointLinks_)
    for (const auto& [a, b] : *pointLinks_) {
      if (std::size_t(std::max(a, b)) >= n_) continue;
      const std::int32_t va = voxelOfPoint[a], vb = voxelOfPoint[b];
      if (va < 0 || vb < 0 || !objectPoints_[std::size_t(va)] || !objectPoints_[std::size_t(vb)] ||
          result_.classification[a] == code(PointClass::Ground) ||
          result_.classification[b] == code(PointClass::Ground))
        continue;
      unite(parent_, std::uint32_t(va), std::uint32_t(vb));
    }
}

// Trees whose crowns touch, split at their stems (tree_separation.h): each object voxel's height above the
// ground column nearest to its own (as a segment's ground is found under its centroid).
void ColumnSegmentation::separateTrees() {
  const auto& voxels = grid_.voxels();
  const GroundBlocks& groundBlocks = finalGroundBlocks();
  std::vector<float> heightAboveGround(voxels.size(), std::numeric_limits<float>::quiet_NaN());
  for (std::size_t k = 0; k < columns_.size(); ++k) {
    const std::uint32_t end =
        k + 1 < columns_.size() ? columns_[k + 1].firstVoxel : std::uint32_t(voxels.size());
    const std::int32_t nearest = groundBlocks.nearest(columns_[k].x, columns_[k].y, 63);
    if (nearest < 0) continue;
    const double groundZ = columns_[std::size_t(nearest)].elevation;
    for (std::uint32_t v = columns_[k].firstVoxel; v < end; ++v)
      heightAboveGround[v] = float((voxels[v].key.z + 0.5) * params_.resolution - groundZ);
  }
  result_.stats.trees = separateTreesAtStems(voxels, objectPoints_, heightAboveGround, params_.resolution,
                                             params_.linkRadius, params_.trees, parent_);
}

// Segment ids by order of each component's first voxel (its root: unions keep the lower index); small ones
// stay 0. The first pass points every object voxel straight at its root, so the second, in voxel order,
// meets each root before its members and hands its id on to them.
void ColumnSegmentation::numberSegments() {
  const std::size_t voxels = grid_.voxels().size();
  std::vector<std::uint32_t> componentPoints(voxels, 0);
  for (std::uint32_t v = 0; v < voxels; ++v) {
    if (!objectPoints_[v]) continue;
    parent_[v] = findRoot(parent_, v);
    componentPoints[parent_[v]] += objectPoints_[v];
  }
  idOfVoxel_.assign(voxels, 0);
  std::uint32_t next = 0;
  for (std::uint32_t v = 0; v < voxels; ++v) {
    if (!objectPoints_[v]) continue;
    if (parent_[v] != v)
      idOfVoxel_[v] = idOfVoxel_[parent_[v]];
    else if (componentPoints[v] >= std::uint32_t(params_.minSegmentPoints))
      idOfVoxel_[v] = ++next;
  }
  segments_ = next;
  result_.stats.segments = next;
  result_.segments.resize(next);
  for (std::uint32_t id = 1; id <= next; ++id) {
    auto& s = result_.segments[id - 1];
    s.id = id;
    s.boundsMin = {1e300, 1e300, 1e300};
    s.boundsMax = {-1e300, -1e300, -1e300};
  }
}

// Each segment's points, centroid, bounds, covariance eigenvalues and the ground under it.
void ColumnSegmentation::summariseSegments() {
  const std::uint32_t next = segments_;
  const auto& voxelOfPoint = grid_.voxelOfPoint();
  // One pass over the points in input order: each segment's sums of the offsets from its first point and of
  // their products (offsets keep the sums' precision far from the origin), and its bounds.
  struct Moments {
    double origin[3] = {0, 0, 0}, sum[3] = {0, 0, 0}, products[6] = {0, 0, 0, 0, 0, 0};
  };
  std::vector<Moments> moments(next);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::int32_t v = voxelOfPoint[i];
    if (v < 0 || result_.classification[i] == code(PointClass::Ground)) continue;
    const std::uint32_t id = idOfVoxel_[std::size_t(v)];
    if (id == 0) continue;
    result_.segment[i] = id;
    auto& s = result_.segments[id - 1];
    Moments& m = moments[id - 1];
    const Point3f& p = cloud_.points[i];
    const double q[3] = {p.x, p.y, p.z};
    if (s.points++ == 0)
      for (int a = 0; a < 3; ++a) m.origin[a] = q[a];
    const double d[3] = {q[0] - m.origin[0], q[1] - m.origin[1], q[2] - m.origin[2]};
    for (int a = 0; a < 3; ++a) {
      m.sum[a] += d[a];
      s.boundsMin[std::size_t(a)] = std::min(s.boundsMin[std::size_t(a)], q[a]);
      s.boundsMax[std::size_t(a)] = std::max(s.boundsMax[std::size_t(a)], q[a]);
    }
    m.products[0] += d[0] * d[0];
    m.products[1] += d[0] * d[1];
    m.products[2] += d[0] * d[2];
    m.products[3] += d[1] * d[1];
    m.products[4] += d[1] * d[2];
    m.products[5] += d[2] * d[2];
  }
  std::vector<Eigen::Matrix3d> covariance(next);
  for (std::uint32_t id = 1; id <= next; ++id) {
    auto& s = result_.segments[id - 1];
    const Moments& m = moments[id - 1];
    const double count = double(std::max<std::size_t>(1, s.points));
    const double mean[3] = {m.sum[0] / count, m.sum[1] / count, m.sum[2] / count};
    for (int a = 0; a < 3; ++a) s.centroid[std::size_t(a)] = m.origin[a] + mean[a];
    Eigen::Matrix3d& c = covariance[id - 1];
    c(0, 0) = m.products[0] / count - mean[0] * mean[0];
    c(0, 1) = c(1, 0) = m.products[1] / count - mean[0] * mean[1];
    c(0, 2) = c(2, 0) = m.products[2] / count - mean[0] * mean[2];
    c(1, 1) = m.products[3] / count - mean[1] * mean[1];
    c(1, 2) = c(2, 1) = m.products[4] / count - mean[1] * mean[2];
    c(2, 2) = m.products[5] / count - mean[2] * mean[2];
  }
  const GroundBlocks* groundBlocks = params_.noGround ? nullptr : &finalGroundBlocks();
  for (std::uint32_t id = 1; id <= next; ++id) {
    auto& s = result_.segments[id - 1];
    // Closed form for a 3 x 3 matrix (eigenvalues only), a tenth of the iterative solver's time.
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(covariance[id - 1], Eigen::EigenvaluesOnly);
    // Ascending; a covariance has none below zero, so a rounding's -1e-17 (a segment on a line) reads 0.
    const auto values = solver.eigenvalues().cwiseMax(0.0);
    s.eigenvalues = {values[2], values[1], values[0]};
    // Ground under the centroid: the nearest ground column within 63 cells (chessboard), the first in row
    // order among equally near ones.
    const std::int64_t cx = std::int64_t(std::floor(s.centroid[0] / params_.resolution)),
                       cy = std::int64_t(std::floor(s.centroid[1] / params_.resolution));
    const std::int32_t nearest = groundBlocks ? groundBlocks->nearest(cx, cy, 63) : -1;
    const bool found = nearest >= 0;
    if (found) s.groundZ = columns_[std::size_t(nearest)].elevation;
    if (!found) s.groundZ = s.boundsMin[2];
    s.heightAboveGround = s.boundsMax[2] - s.groundZ;
  }
}

}  // namespace

void segmentByColumns(const PointCloud& cloud, const ColumnGroundParams& params, ColumnGroundResult& result,
                      const std::vector<std::pair<std::uint32_t, std::uint32_t>>* pointLinks,
                      const std::vector<std::uint8_t>* givenClasses) {
  if (givenClasses && givenClasses->size() != cloud.size())
    throw std::invalid_argument("segmentByColumns: one given class per point");
  if (params.densify.seedCell > 0 && !givenClasses && !params.noGround) {
    std::vector<std::uint8_t> densified;
    const DensificationStats stats = densifyGround(cloud, params.densify, densified);
    ColumnSegmentation(cloud, params, result, pointLinks, &densified).run();
    result.stats.densify = stats;
    return;
  }
  ColumnSegmentation(cloud, params, result, pointLinks, givenClasses).run();
}

}  // namespace sieve

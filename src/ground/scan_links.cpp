#include "scan_links.h"

#include <algorithm>
#include <cmath>

#include "depth_clustering.h"
#include "line_runs.h"

#include "../core/angles.h"

namespace sieve {

namespace {

constexpr double kMinStep = 1e-5;             // rad: smaller changes are drift within a line
constexpr double kMaxStep = 2.0 * kPi / 180;  // rad: larger ones are jumps between lines
// Returns sharing a cell that a neighbour search steps over before it gives up (a cloud piled into a few
// cells would otherwise make it quadratic).
constexpr std::size_t kMaxSameCell = 64;

// atan2 to about 1e-7 rad: binning a 0.02 deg grid needs errors well under its 3.5e-4 rad step, which the
// range image's fastAtan2 (2e-4 rad) is not. Octant reduction to [0, 1], then atan(a) = pi/6 +
// atan((sqrt(3) a - 1) / (a + sqrt(3))) above tan(15 deg), so the series to t^9 runs over |t| <= 0.27.
// Selects instead of branches, so loops over it vectorise.
inline float preciseAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  const float a = mn / std::max(mx, 1e-30f);
  const bool reduce = a > 0.26794919f;
  const float t = (reduce ? 1.7320508f * a - 1.0f : a) / (reduce ? a + 1.7320508f : 1.0f);
  const float s = t * t;
  float r = (reduce ? float(kPi / 6) : 0.0f) +
            t * (1.0f + s * (-1.0f / 3 + s * (1.0f / 5 + s * (-1.0f / 7 + s * (1.0f / 9)))));
  r = ay > ax ? float(kPi / 2) - r : r;
  r = x < 0 ? float(kPi) - r : r;
  return y < 0 ? -r : r;
}

// Azimuth in [0, 2 pi) and elevation of the offset (x, y, z) from the station, without branches (the block
// loop of findScanLinks vectorises over it).
inline void anglesOfOffset(float x, float y, float z, float& azimuth, float& elevation) {
  const float a = preciseAtan2(y, x);
  azimuth = a < 0 ? a + float(2 * kPi) : a;
  elevation = preciseAtan2(z, std::sqrt(x * x + y * y));
}

// A point the grid can hold: valid, not at the station, with finite angles (coordinates whose squares
// overflow, 1e19 m and more, have none).
bool placeable(const Point3f& p, const float origin[3], float azimuth, float elevation) {
  return isValidPoint(p) && !(p.x == origin[0] && p.y == origin[1] && p.z == origin[2]) &&
         std::isfinite(azimuth) && std::isfinite(elevation);
}

// The angles of a point seen from the station; false when the grid cannot hold it.
bool anglesOf(const Point3f& p, const float origin[3], float& azimuth, float& elevation) {
  anglesOfOffset(p.x - origin[0], p.y - origin[1], p.z - origin[2], azimuth, elevation);
  return placeable(p, origin, azimuth, elevation);
}

double median(std::vector<float>& values) {
  std::nth_element(values.begin(), values.begin() + long(values.size() / 2), values.end());
  return values[values.size() / 2];
}

struct Entry {
  std::uint32_t column, point;
  bool operator<(const Entry& o) const {
    return column < o.column || (column == o.column && point < o.point);
  }
};

// The station's angular grid: rows one elevation step apart (-90 .. 90 deg), columns one azimuth step apart
// round the turn; per row its returns in column order.
struct ScanGrid {
  std::uint32_t columns = 1;
  int rows = 0;
  std::vector<std::uint32_t> rowStart;  // per row its first entry; rows + 1 values
  std::vector<Entry> entries;
};

constexpr std::uint16_t kNoRow = 0xFFFF;

// Per point its grid row (kNoRow: the grid cannot hold it) and column, counting the returns of each row into
// grid.rowStart[row + 1]: the angles a block at a time in a loop without branches (it vectorises), then
// the cells.
void cellsOfPoints(const PointCloud& cloud, const float o[3], double azimuthStep, double elevationStep,
                   ScanGrid& grid, std::vector<std::uint16_t>& rowOf, std::vector<std::uint32_t>& columnOf) {
  const std::size_t n = cloud.size();
  constexpr std::size_t kBlock = 4096;
  float xs[kBlock], ys[kBlock], zs[kBlock], azimuth[kBlock], elevation[kBlock];
  const float inverseAzimuthStep = float(1 / azimuthStep), inverseElevationStep = float(1 / elevationStep);
  for (std::size_t start = 0; start < n; start += kBlock) {
    const std::size_t m = std::min(kBlock, n - start);
    const Point3f* block = cloud.points.data() + start;
    for (std::size_t j = 0; j < m; ++j) {
      xs[j] = block[j].x - o[0];
      ys[j] = block[j].y - o[1];
      zs[j] = block[j].z - o[2];
    }
    for (std::size_t j = 0; j < m; ++j) anglesOfOffset(xs[j], ys[j], zs[j], azimuth[j], elevation[j]);
    for (std::size_t j = 0; j < m; ++j) {
      if (!placeable(block[j], o, azimuth[j], elevation[j])) continue;
      // Both scaled angles are >= 0: rounding is a truncation of x + 0.5 (no libm call, no division).
      const int row = int((elevation[j] + float(kPi / 2)) * inverseElevationStep + 0.5f);
      const std::uint16_t clamped = std::uint16_t(std::clamp(row, 0, grid.rows - 1));
      std::uint32_t column = std::uint32_t(azimuth[j] * inverseAzimuthStep + 0.5f);
      while (column >= grid.columns) column -= grid.columns;  // 2 pi rounds up to the first column
      rowOf[start + j] = clamped;
      columnOf[start + j] = column;
      ++grid.rowStart[std::size_t(clamped) + 1];
    }
  }
}

// The grid of the cloud's returns; false when it would be finer than 0.003 deg in elevation (no such
// scanner, and the rows would not fit).
bool buildScanGrid(const PointCloud& cloud, const float o[3], double azimuthStep, double elevationStep,
                   ScanGrid& grid) {
  const std::size_t n = cloud.size();
  grid.columns = std::max<std::uint32_t>(1, std::uint32_t(std::lround(2 * kPi / azimuthStep)));
  grid.rows = int(std::lround(kPi / elevationStep)) + 1;  // elevations -90 .. 90 deg
  if (grid.rows >= int(kNoRow)) return false;
  std::vector<std::uint16_t> rowOf(n, kNoRow);
  std::vector<std::uint32_t> columnOf(n, 0);
  grid.rowStart.assign(std::size_t(grid.rows) + 1, 0);
  cellsOfPoints(cloud, o, azimuthStep, elevationStep, grid, rowOf, columnOf);
  for (int r = 0; r < grid.rows; ++r) grid.rowStart[std::size_t(r) + 1] += grid.rowStart[std::size_t(r)];
  // Returns bucketed by row (a counting sort), each row's entries in column order.
  grid.entries.resize(grid.rowStart.back());
  std::vector<std::uint32_t> fill(grid.rowStart.begin(), grid.rowStart.end() - 1);
  for (std::size_t i = 0; i < n; ++i)
    if (rowOf[i] != kNoRow) grid.entries[fill[rowOf[i]]++] = {columnOf[i], std::uint32_t(i)};
  for (int r = 0; r < grid.rows; ++r) {  // a raster scan stored line by line is in column order already
    const auto first = grid.entries.begin() + long(grid.rowStart[std::size_t(r)]),
               last = grid.entries.begin() + long(grid.rowStart[std::size_t(r) + 1]);
    if (!std::is_sorted(first, last)) std::sort(first, last);
  }
  return true;
}

// The links of the grid, a row at a time from the bottom: to the next return along the row, and up the
// elevation to the nearest return in the same column within reach rows.
class ScanLinker {
 public:
  ScanLinker(const PointCloud& cloud, const std::vector<std::int32_t>& group, const ScanLinkParams& params,
             double azimuthStep, double elevationStep, const ScanGrid& grid,
             std::vector<std::pair<std::int32_t, std::int32_t>>& links, ScanLinkStats& stats)
      : grid_(grid),
        points_(cloud.points.data()),
        group_(group),
        links_(links),
        stats_(stats),
        o_{float(params.origin[0]), float(params.origin[1]), float(params.origin[2])},
        // The angle test reaches scan-link-distance, the line test scan-link-line-distance (its spacing
        // condition is what keeps it from joining separate objects, so it may reach farther: the strips of a
        // car 30 m away).
        angleDistance2_(float(params.distance * params.distance)),
        lineDistance2_(float(params.lineDistance * params.lineDistance)),
        maxDistance2_(std::max(angleDistance2_, lineDistance2_)),
        tanTheta_(std::tan(params.angleDeg * kPi / 180)),
        tolerance2_(float(params.collinearTolerance * params.collinearTolerance)),
        ratio_(float(params.spacingRatio)),
        reach_(std::uint32_t(std::max(0, params.maxCellGap)) + 1),  // cells to the neighbour
        setBacks_(params.setback > 0),
        setback_(float(params.setback)),
        setback2_(float(params.setback * params.setback)),
        window_(std::size_t(reach_) + 1),
        runsOfRow_(setBacks_ ? window_ : 0),
        cursor_(reach_, 0) {
    tabulateBeamAngles(azimuthStep, elevationStep);
  }

  void linkRow(int r) {
    if (setBacks_) resetRunsFrom(r);
    // The row's bounds are a value passed down, not a member: the cursors' and the counters' stores could
    // alias a member of their type, and the walks would reload it every step.
    const Row row{grid_.rowStart[std::size_t(r)], grid_.rowStart[std::size_t(r) + 1]};
    if (row.begin == row.end) return;
    for (std::uint32_t k = 1; k <= reach_; ++k)
      if (r + int(k) < grid_.rows) cursor_[k - 1] = grid_.rowStart[std::size_t(r) + k];
    for (std::size_t e = row.begin; e < row.end; ++e) {
      // Links start from candidates only (the cursors above catch up when one comes).
      if (!candidate(grid_.entries[e].point)) continue;
      linkAlongRow(row, e);
      linkUpColumn(r, e);
    }
  }

 private:
  struct Row {
    std::size_t begin = 0, end = 0;
  };

  // depth_clustering's criterion for beams `cells` grid steps apart along the azimuth (axis 0) or the
  // elevation (axis 1), with the sines and cosines of those angles computed once.
  void tabulateBeamAngles(double azimuthStep, double elevationStep) {
    sines_.resize(2 * (reach_ + 1));
    cosines_.resize(2 * (reach_ + 1));
    for (std::uint32_t cells = 0; cells <= reach_; ++cells)
      for (int axis = 0; axis < 2; ++axis) {
        const double alpha = cells * (axis == 0 ? azimuthStep : elevationStep);
        sines_[2 * cells + std::size_t(axis)] = std::sin(alpha);
        cosines_[2 * cells + std::size_t(axis)] = std::cos(alpha);
      }
  }
  bool angleJoins(std::uint32_t a, std::uint32_t b, std::uint32_t cells, int axis) const {
    const std::size_t k = 2 * cells + std::size_t(axis);
    return depthClusteringJoins(range(a), range(b), sines_[k], cosines_[k], tanTheta_);
  }
  bool candidate(std::uint32_t p) const { return group_[p] >= 0; }
  float distance2(std::uint32_t a, std::uint32_t b) const {
    const Point3f &p = points_[a], &q = points_[b];
    return (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) + (p.z - q.z) * (p.z - q.z);
  }
  double range(std::uint32_t a) const {
    const Point3f& p = points_[a];
    return std::sqrt(double(p.x - o_[0]) * (p.x - o_[0]) + double(p.y - o_[1]) * (p.y - o_[1]) +
                     double(p.z - o_[2]) * (p.z - o_[2]));
  }
  bool onLine(std::uint32_t a, std::uint32_t b, std::uint32_t c) const {
    return continuesLine(points_[a], points_[b], points_[c], tolerance2_, ratio_);
  }
  void emit(std::uint32_t a, std::uint32_t b, std::size_t& counter) {
    const std::pair<std::int32_t, std::int32_t> link(group_[a], group_[b]);
    if (!links_.empty() && links_.back() == link) return;  // neighbours along a line repeat their groups
    links_.push_back(link);
    ++counter;
  }
  // Column distance from a to b going up in azimuth (wrapping round).
  std::uint32_t ahead(std::uint32_t from, std::uint32_t to) const {
    return to >= from ? to - from : to + grid_.columns - from;
  }
  std::uint32_t pointOf(std::size_t entry) const { return grid_.entries[entry].point; }

  // The next return along the row from entry e, up in azimuth (forward) or down, wrapping round the turn
  // and stepping over second returns in e's own cell; -1 when it lies more than reach cells away.
  long along(const Row row, std::size_t e, bool forward, std::uint32_t& cells) const {
    const std::vector<Entry>& entries = grid_.entries;
    const std::size_t count = row.end - row.begin;
    std::size_t at = e;
    for (std::size_t step = 1; step < std::min<std::size_t>(count, kMaxSameCell); ++step) {
      at = forward ? (at + 1 == row.end ? row.begin : at + 1) : (at == row.begin ? row.end - 1 : at - 1);
      if (entries[at].column == entries[e].column) continue;
      cells = forward ? ahead(entries[e].column, entries[at].column)
                      : ahead(entries[at].column, entries[e].column);
      return cells <= reach_ ? long(at) : -1;
    }
    return -1;
  }

  // Along the azimuth: the next return in the row, by the angle test, else by the line test with the return
  // before p or the one beyond q.
  void linkAlongRow(const Row row, std::size_t e) {
    const std::uint32_t p = pointOf(e);
    std::uint32_t cells = 0;
    const long next = along(row, e, true, cells);
    if (next < 0) return;
    const std::uint32_t q = pointOf(std::size_t(next));
    const float pq = distance2(p, q);
    if (!candidate(q) || group_[p] == group_[q] || pq >= maxDistance2_) return;
    if (pq < angleDistance2_ && angleJoins(p, q, cells, 0)) {
      emit(p, q, stats_.angleLinks);
      return;
    }
    if (pq >= lineDistance2_) return;
    std::uint32_t before = 0, after = 0;
    const long previous = along(row, e, false, before), beyond = along(row, std::size_t(next), true, after);
    const bool fromBefore = previous >= 0 && candidate(pointOf(std::size_t(previous))) &&
                            distance2(pointOf(std::size_t(previous)), p) < lineDistance2_ &&
                            onLine(pointOf(std::size_t(previous)), p, q);
    const bool toBeyond = !fromBefore && beyond >= 0 && candidate(pointOf(std::size_t(beyond))) &&
                          distance2(q, pointOf(std::size_t(beyond))) < lineDistance2_ &&
                          onLine(p, q, pointOf(std::size_t(beyond)));
    if (fromBefore || toBeyond) emit(p, q, stats_.lineLinks);
  }

  // Up the elevation: the nearest return in the same column within reach rows, by the angle test, else set
  // back above p. The nearest return decides, candidate or not.
  void linkUpColumn(int r, std::size_t e) {
    const std::uint32_t p = pointOf(e), column = grid_.entries[e].column;
    for (std::uint32_t k = 1; k <= reach_ && r + int(k) < grid_.rows; ++k) {
      std::size_t& c = cursor_[k - 1];
      const std::size_t rowEnd = grid_.rowStart[std::size_t(r) + k + 1];
      while (c < rowEnd && grid_.entries[c].column < column) ++c;
      if (c >= rowEnd || grid_.entries[c].column != column) continue;  // empty cell: look one row further
      const std::uint32_t q = pointOf(c);
      if (candidate(q) && group_[p] != group_[q]) {
        const float pq = distance2(p, q);
        if (pq < angleDistance2_ && angleJoins(p, q, k, 1))
          emit(p, q, stats_.angleLinks);
        else if (setBacks_ && pq < setback2_ &&
                 setBackAbove(runOf(r, e), float(range(p)), runOf(r + int(k), c), float(range(q)), setback_,
                              int(grid_.columns)))
          emit(p, q, stats_.setBackLinks);
      }
      return;
    }
  }

  // Each entry's run along its row, for the set-back test (walkLineRun): returns at most reach cells apart
  // that pass the angle test pairwise (a second return in the same cell as one step). Found when first asked
  // for (finding every row's took the 1.7 M-point station 35 ms), and kept only for the rows r .. r + reach
  // that the walk of row r reads.
  void resetRunsFrom(int r) {  // the window's rows not found yet
    for (int k = r == 0 ? 0 : int(reach_); k <= int(reach_) && r + k < grid_.rows; ++k)
      runsOfRow_[std::size_t(r + k) % window_].assign(
          grid_.rowStart[std::size_t(r + k) + 1] - grid_.rowStart[std::size_t(r + k)], LineRun{});
  }
  const LineRun& runOf(int r, std::size_t entry) {
    const std::vector<Entry>& entries = grid_.entries;
    std::vector<LineRun>& runs = runsOfRow_[std::size_t(r) % window_];
    const std::size_t begin = grid_.rowStart[std::size_t(r)], end = grid_.rowStart[std::size_t(r) + 1];
    LineRun& found = runs[entry - begin];
    if (found.width > 0) return found;
    auto next = [&](int at, int step, int& gap) -> int {
      const std::size_t e = std::size_t(at);
      const std::size_t q = step > 0 ? (e + 1 == end ? begin : e + 1) : (e == begin ? end - 1 : e - 1);
      if (q == e) return -1;
      const std::uint32_t cells = step > 0 ? ahead(entries[e].column, entries[q].column)
                                           : ahead(entries[q].column, entries[e].column);
      gap = int(std::max<std::uint32_t>(cells, 1));
      return cells <= reach_ ? int(q) : -1;
    };
    auto joins = [&](int a, int b, int gap) {
      return angleJoins(entries[std::size_t(a)].point, entries[std::size_t(b)].point, std::uint32_t(gap), 0);
    };
    auto rangeOf = [&](int at) { return range(entries[std::size_t(at)].point); };
    const LineRun run = walkLineRun(int(entry), int(entries[entry].column), int(grid_.columns), next, joins,
                                    rangeOf, members_);
    for (const int member : members_) runs[std::size_t(member) - begin] = run;
    return found;
  }

  const ScanGrid& grid_;
  const Point3f* points_;
  const std::vector<std::int32_t>& group_;
  std::vector<std::pair<std::int32_t, std::int32_t>>& links_;
  ScanLinkStats& stats_;
  float o_[3];
  float angleDistance2_, lineDistance2_, maxDistance2_;
  double tanTheta_;
  float tolerance2_, ratio_;
  std::uint32_t reach_;
  bool setBacks_;
  float setback_, setback2_;
  std::size_t window_;
  std::vector<double> sines_, cosines_;
  std::vector<std::vector<LineRun>> runsOfRow_;
  std::vector<int> members_;
  std::vector<std::size_t> cursor_;  // per row above: the first entry not left of the column
};

}  // namespace

bool measureScanSteps(const PointCloud& cloud, const std::array<double, 3>& origin, double& azimuthStep,
                      double& elevationStep) {
  const float o[3] = {float(origin[0]), float(origin[1]), float(origin[2])};
  const std::size_t n = cloud.size();
  // About 50,000 consecutive pairs are plenty for the medians: 50 runs of 1,000 spread over the cloud (runs,
  // not scattered pairs, so the sample reads a few cache lines rather than one per pair).
  constexpr std::size_t kRuns = 50, kRunPairs = 1000;
  std::vector<float> azimuthChanges, elevationChanges;
  for (std::size_t run = 0; run < kRuns; ++run) {
    const std::size_t first = n > kRunPairs ? (n - kRunPairs) / kRuns * run : 0;
    for (std::size_t i = first; i + 1 < n && i < first + kRunPairs; ++i) {
      float a0, e0, a1, e1;
      if (!anglesOf(cloud.points[i], o, a0, e0) || !anglesOf(cloud.points[i + 1], o, a1, e1)) continue;
      float da = std::abs(a1 - a0);
      if (da > float(kPi)) da = float(2 * kPi) - da;
      const float de = std::abs(e1 - e0);
      if (da > kMinStep && da < kMaxStep) azimuthChanges.push_back(da);
      if (de > kMinStep && de < kMaxStep) elevationChanges.push_back(de);
    }
    if (n <= kRunPairs) break;
  }
  if (azimuthChanges.empty() || elevationChanges.empty()) return false;
  azimuthStep = median(azimuthChanges);
  elevationStep = median(elevationChanges);
  return true;
}

void findScanLinks(const PointCloud& cloud, const std::vector<std::int32_t>& group,
                   const ScanLinkParams& params, std::vector<std::pair<std::int32_t, std::int32_t>>& links,
                   ScanLinkStats& stats) {
  stats = {};
  double azimuthStep = 0, elevationStep = 0;
  if ((params.distance <= 0 && params.lineDistance <= 0) ||
      !measureScanSteps(cloud, params.origin, azimuthStep, elevationStep))
    return;
  stats.azimuthStepDeg = azimuthStep * 180 / kPi;
  stats.elevationStepDeg = elevationStep * 180 / kPi;
  const float o[3] = {float(params.origin[0]), float(params.origin[1]), float(params.origin[2])};
  ScanGrid grid;
  if (!buildScanGrid(cloud, o, azimuthStep, elevationStep, grid)) return;
  ScanLinker linker(cloud, group, params, azimuthStep, elevationStep, grid, links, stats);
  for (int r = 0; r < grid.rows; ++r) linker.linkRow(r);
}

}  // namespace sieve

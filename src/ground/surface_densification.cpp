// Airborne ground by progressive densification (surface_densification.h; docs/ground.md, "Airborne ground by
// densification"), in the order of Axelsson's method: seeds, densification passes, then (ours) the last
// surface's noise and the classification of every point against it.
#include "surface_densification.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "../core/angles.h"
#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/union_find.h"

namespace sieve {

namespace {

// Most cells of the neighbour grid; a wider cloud takes coarser cells (the fits' radii do not change).
constexpr double kMaxCells = 16e6;
// Ground points the local plane wants before its radius stops growing, and the fewest it is fitted to.
constexpr std::size_t kWantedNeighbours = 6, kFewestNeighbours = 3;
// Reweighting passes of the local plane (Kraus & Pfeifer's iterations).
constexpr int kFitIterations = 3;
// m: the residual above the plane at which a ground point's weight halves (points above the terrain are
// vegetation more often than ground; points below it are ground).
constexpr double kAboveWeightScale = 0.3;
// The steepest terrain the search for ground expects (60 deg): a point higher above the lowest return of the
// 3 x 3 cells around it than this slope reaches across them (plus the tolerance) is never tested; it lies on
// something. The 3 x 3 block spans at most 2 sqrt(2) cells from the point.
constexpr double kSteepestSlope = 1.7320508075688772;
// The band below the plane is this many times the band above it: a return below the fitted terrain is ground
// (the plane cuts across a hollow) or a low outlier, never vegetation.
constexpr double kBelowFactor = 2.0;

struct PlaneFit {
  bool ok = false;
  double residual = 0;  // m, the point above the plane (negative: below)
  double slope = 0;     // rise per metre of the plane
  double nearest = 0;   // m, horizontal distance to the nearest ground point used
};

// Point indices bucketed by square cells over the cloud's horizontal extent (CSR, row-major).
struct CellGrid {
  double minX = 0, minY = 0, cell = 1;
  std::int64_t nx = 1, ny = 1;
  std::vector<std::uint32_t> start, members;

  std::int64_t column(double x) const {
    return std::clamp<std::int64_t>(std::int64_t((x - minX) / cell), 0, nx - 1);
  }
  std::int64_t row(double y) const {
    return std::clamp<std::int64_t>(std::int64_t((y - minY) / cell), 0, ny - 1);
  }
  std::size_t at(std::int64_t cx, std::int64_t cy) const { return std::size_t(cy * nx + cx); }

  void fill(const PointCloud& cloud, const std::vector<std::uint32_t>& points) {
    start.assign(std::size_t(nx * ny + 1), 0);
    for (const std::uint32_t i : points) ++start[at(column(cloud.points[i].x), row(cloud.points[i].y)) + 1];
    for (std::size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
    members.resize(points.size());
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (const std::uint32_t i : points)
      members[next[at(column(cloud.points[i].x), row(cloud.points[i].y))]++] = i;
  }
};

class Densification {
 public:
  Densification(const PointCloud& cloud, const DensificationParams& params,
                std::vector<std::uint8_t>& classes)
      : cloud_(cloud), params_(params), classes_(classes) {}

  DensificationStats run() {
    prepareGrid();
    seedLowestPoints();
    for (stats_.passes = 0; stats_.passes < params_.passes; ++stats_.passes)
      if (!densifyOnce()) break;
    stats_.densifiedPoints = ground_.size() - stats_.seeds;
    dropRaisedPatches();
    measureGroundNoise();
    classifyByLastSurface();
    return stats_;
  }

 private:
  void prepareGrid();
  void findLowestAround();
  bool standsOnSomething(std::uint32_t point, double tolerance) const;
  void seedLowestPoints();
  bool densifyOnce();
  void markChangedCells(const std::vector<std::uint32_t>& added);
  void dropRaisedPatches();
  void measureGroundNoise();
  void classifyByLastSurface();
  PlaneFit fitLocalGround(std::uint32_t point) const;
  bool gatherGround(const Point3f& p, std::uint32_t point, double radius) const;

  const PointCloud& cloud_;
  const DensificationParams& params_;
  std::vector<std::uint8_t>& classes_;
  DensificationStats stats_;
  std::vector<std::uint32_t> valid_, ground_;
  std::vector<std::uint8_t> isGround_;
  CellGrid all_, groundGrid_;          // the same cells: every valid point, and the ground so far
  std::vector<std::uint8_t> changed_;  // per cell: new ground within reach (empty: every cell)
  std::vector<float> lowestAround_;    // per cell: the lowest z of the 3 x 3 cells around it
  double maxRise_ = 0;                 // m: how far above that a point may be ground (before the tolerance)
  // A fit's working set: the ground points about it and their offsets from it (reused from fit to fit).
  struct Offset {
    double dx, dy, dz, nearWeight, weight;
  };
  mutable std::vector<std::uint32_t> neighbours_;
  mutable std::vector<Offset> offsets_;
  std::vector<PlaneFit> groundFits_;  // per ground_ entry, its leave-one-out plane (measureGroundNoise)
};

void Densification::prepareGrid() {
  const std::size_t n = cloud_.size();
  classes_.assign(n, code(PointClass::Noise));
  isGround_.assign(n, 0);
  double minX = std::numeric_limits<double>::infinity(), minY = minX, maxX = -minX, maxY = -minX;
  for (std::uint32_t i = 0; i < n; ++i) {
    const Point3f& p = cloud_.points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) continue;
    valid_.push_back(i);
    classes_[i] = code(PointClass::Unclassified);
    minX = std::min(minX, double(p.x));
    maxX = std::max(maxX, double(p.x));
    minY = std::min(minY, double(p.y));
    maxY = std::max(maxY, double(p.y));
  }
  if (valid_.empty()) return;
  double cell = 0.5 * params_.radius;
  const double area = std::max(1e-6, (maxX - minX) * (maxY - minY));
  if (area / (cell * cell) > kMaxCells) cell = std::sqrt(area / kMaxCells);
  all_.minX = minX;
  all_.minY = minY;
  all_.cell = cell;
  all_.nx = std::int64_t((maxX - minX) / cell) + 1;
  all_.ny = std::int64_t((maxY - minY) / cell) + 1;
  all_.fill(cloud_, valid_);
  groundGrid_ = all_;
  findLowestAround();
}

// Per cell the lowest z of the 3 x 3 cells around it, and how far above it a point may still be ground.
void Densification::findLowestAround() {
  std::vector<float> lowest(all_.start.size() - 1, std::numeric_limits<float>::infinity());
  for (std::size_t c = 0; c < lowest.size(); ++c)
    for (std::uint32_t m = all_.start[c]; m < all_.start[c + 1]; ++m)
      lowest[c] = std::min(lowest[c], cloud_.points[all_.members[m]].z);
  lowestAround_.assign(lowest.size(), std::numeric_limits<float>::infinity());
  for (std::int64_t cy = 0; cy < all_.ny; ++cy)
    for (std::int64_t cx = 0; cx < all_.nx; ++cx) {
      float low = std::numeric_limits<float>::infinity();
      for (std::int64_t y = std::max<std::int64_t>(0, cy - 1); y <= std::min(all_.ny - 1, cy + 1); ++y)
        for (std::int64_t x = std::max<std::int64_t>(0, cx - 1); x <= std::min(all_.nx - 1, cx + 1); ++x)
          low = std::min(low, lowest[all_.at(x, y)]);
      lowestAround_[all_.at(cx, cy)] = low;
    }
  maxRise_ = kSteepestSlope * 2 * std::sqrt(2.0) * all_.cell;
}

// Whether a point lies too far above the lowest return around it to be ground (findLowestAround).
bool Densification::standsOnSomething(std::uint32_t point, double tolerance) const {
  const Point3f& p = cloud_.points[point];
  return double(p.z) - lowestAround_[all_.at(all_.column(p.x), all_.row(p.y))] > maxRise_ + tolerance;
}

// Axelsson's seeds: the lowest point of each seed cell.
void Densification::seedLowestPoints() {
  if (valid_.empty()) return;
  const double cell = params_.seedCell;
  const std::int64_t nx = std::int64_t((all_.nx * all_.cell) / cell) + 1;
  std::vector<std::int64_t> lowest(std::size_t(nx * (std::int64_t((all_.ny * all_.cell) / cell) + 1)), -1);
  for (const std::uint32_t i : valid_) {
    const Point3f& p = cloud_.points[i];
    const std::size_t c =
        std::size_t(std::int64_t((p.y - all_.minY) / cell) * nx + std::int64_t((p.x - all_.minX) / cell));
    if (lowest[c] < 0 || p.z < cloud_.points[std::size_t(lowest[c])].z) lowest[c] = i;
  }
  for (const std::int64_t i : lowest)
    if (i >= 0) ground_.push_back(std::uint32_t(i));
  std::sort(ground_.begin(), ground_.end());
  for (const std::uint32_t i : ground_) isGround_[i] = 1;
  stats_.seeds = ground_.size();
  groundGrid_.fill(cloud_, ground_);
}

// One pass: the points not yet ground whose planes may have changed (every point on the first pass, then
// those within the fits' widest reach of the last pass's new ground) are tested against the plane through the
// ground of the last pass, so the order of the points does not matter; the accepted join at the end. Returns
// whether any joined.
bool Densification::densifyOnce() {
  const double tanAngle = std::tan(params_.angleDeg * kDegToRad);
  std::vector<std::uint32_t> accepted;
  for (std::size_t c = 0; c + 1 < all_.start.size(); ++c) {
    if (!changed_.empty() && !changed_[c]) continue;
    for (std::uint32_t m = all_.start[c]; m < all_.start[c + 1]; ++m) {
      const std::uint32_t i = all_.members[m];
      if (isGround_[i] || standsOnSomething(i, params_.tolerance)) continue;
      const PlaneFit f = fitLocalGround(i);
      if (!f.ok) continue;
      const double tolerance = params_.tolerance + f.slope * params_.slopeAllowance;
      const double r = std::abs(f.residual);
      // Axelsson's two tests: the distance to the surface, and the angle seen from the nearest ground point
      // (close to the ground a point may lie half the tolerance off it whatever the angle).
      if (r < tolerance && r < std::max(0.5 * tolerance, f.nearest * tanAngle)) accepted.push_back(i);
    }
  }
  if (accepted.empty()) return false;
  markChangedCells(accepted);
  for (const std::uint32_t i : accepted) isGround_[i] = 1;
  ground_.insert(ground_.end(), accepted.begin(), accepted.end());
  std::sort(ground_.begin(), ground_.end());
  groundGrid_.fill(cloud_, ground_);
  return true;
}

// The cells whose points' planes new ground can change: within four times densify-radius (the widest a fit
// reaches) of a new ground point.
void Densification::markChangedCells(const std::vector<std::uint32_t>& added) {
  changed_.assign(all_.start.size() - 1, 0);
  const double reach = 4 * params_.radius;
  for (const std::uint32_t i : added) {
    const Point3f& p = cloud_.points[i];
    const std::int64_t x0 = all_.column(p.x - reach), x1 = all_.column(p.x + reach),
                       y0 = all_.row(p.y - reach), y1 = all_.row(p.y + reach);
    for (std::int64_t cy = y0; cy <= y1; ++cy)
      std::fill(changed_.begin() + std::ptrdiff_t(all_.at(x0, cy)),
                changed_.begin() + std::ptrdiff_t(all_.at(x1, cy)) + 1, std::uint8_t(1));
  }
}

// Roofs: a building wider than a seed cell seeds its roof, and densification grows it. The ground points are
// joined into patches wherever two lie within densify-radius and rise no steeper than densify-patch-slope
// between them (a wall is steeper); every patch but the largest whose median height above the plane through
// the largest one's points exceeds densify-patch-rise is not ground.
void Densification::dropRaisedPatches() {
  if (ground_.empty() || params_.patchRise <= 0) return;
  std::vector<std::uint32_t> patch;
  resetUnionFind(patch, ground_.size());
  std::vector<std::uint32_t> slot(cloud_.size(), 0);  // a ground point's index in ground_
  for (std::uint32_t k = 0; k < ground_.size(); ++k) slot[ground_[k]] = k;
  for (std::uint32_t k = 0; k < ground_.size(); ++k) {
    const Point3f& p = cloud_.points[ground_[k]];
    gatherGround(p, ground_[k], params_.radius);
    for (const std::uint32_t j : neighbours_) {
      const Point3f& q = cloud_.points[j];
      const double run = std::hypot(double(q.x) - p.x, double(q.y) - p.y);
      if (std::abs(double(q.z) - p.z) <= params_.tolerance + params_.patchSlope * run)
        unite(patch, k, slot[j]);
    }
  }
  std::vector<std::uint32_t> size(ground_.size(), 0);
  for (std::uint32_t k = 0; k < ground_.size(); ++k) ++size[findRoot(patch, k)];
  const std::uint32_t largest = std::uint32_t(std::max_element(size.begin(), size.end()) - size.begin());
  // The plane through the largest patch alone, at every point of the others.
  std::vector<std::uint32_t> terrain, others;
  for (std::uint32_t k = 0; k < ground_.size(); ++k)
    (findRoot(patch, k) == largest ? terrain : others).push_back(k);
  if (others.empty()) return;
  const std::vector<std::uint32_t> everyGround = ground_;
  ground_.clear();
  for (const std::uint32_t k : terrain) ground_.push_back(everyGround[k]);
  groundGrid_.fill(cloud_, ground_);
  std::map<std::uint32_t, std::vector<double>> risesOfPatch;
  for (const std::uint32_t k : others) {
    const PlaneFit f = fitLocalGround(everyGround[k]);
    risesOfPatch[findRoot(patch, k)].push_back(f.ok ? f.residual : 0.0);
  }
  std::map<std::uint32_t, bool> raised;
  for (auto& [root, rises] : risesOfPatch) {
    auto middle = rises.begin() + std::ptrdiff_t(rises.size() / 2);
    std::nth_element(rises.begin(), middle, rises.end());
    raised[root] = *middle > params_.patchRise;
  }
  ground_.clear();
  for (std::uint32_t k = 0; k < everyGround.size(); ++k) {
    if (raised.count(findRoot(patch, k)) && raised[findRoot(patch, k)]) {
      isGround_[everyGround[k]] = 0;
      ++stats_.raisedPoints;
      continue;
    }
    ground_.push_back(everyGround[k]);
  }
  groundGrid_.fill(cloud_, ground_);
}

// The ground's robust spread about its local planes, each point left out of its own: 1.4826 times the median
// absolute residual (the standard deviation of normal noise).
void Densification::measureGroundNoise() {
  std::vector<double> residuals;
  residuals.reserve(ground_.size());
  groundFits_.clear();
  groundFits_.reserve(ground_.size());
  for (const std::uint32_t i : ground_) {
    groundFits_.push_back(fitLocalGround(i));
    if (groundFits_.back().ok) residuals.push_back(std::abs(groundFits_.back().residual));
  }
  if (!residuals.empty()) {
    auto middle = residuals.begin() + std::ptrdiff_t(residuals.size() / 2);
    std::nth_element(residuals.begin(), middle, residuals.end());
    stats_.groundNoise = 1.4826 * *middle;
  }
  stats_.band = std::max(params_.minBand, params_.noiseFactor * stats_.groundNoise);
}

// Every point against the last surface: ground within the band above the plane through the ground around it
// (and twice the band below), whether densification took it or not; a point with too few ground points about
// keeps its densification's answer.
void Densification::classifyByLastSurface() {
  for (const std::uint32_t i : valid_) {
    if (standsOnSomething(i, stats_.band)) {
      classes_[i] = code(PointClass::Unclassified);
      continue;
    }
    // A ground point's plane is the one its noise was measured on (the ground has not changed since).
    const PlaneFit f =
        isGround_[i]
            ? groundFits_[std::size_t(std::lower_bound(ground_.begin(), ground_.end(), i) - ground_.begin())]
            : fitLocalGround(i);
    bool ground = isGround_[i] != 0;
    if (f.ok) {
      const double band = stats_.band + f.slope * params_.slopeAllowance;
      ground = f.residual < band && f.residual > -kBelowFactor * band;
    }
    classes_[i] = code(ground ? PointClass::Ground : PointClass::Unclassified);
    stats_.groundPoints += ground;
  }
}

// The ground points within radius of p (but `point` itself) into neighbours_; whether there are enough.
bool Densification::gatherGround(const Point3f& p, std::uint32_t point, double radius) const {
  neighbours_.clear();
  const CellGrid& g = groundGrid_;
  const std::int64_t x0 = g.column(p.x - radius), x1 = g.column(p.x + radius), y0 = g.row(p.y - radius),
                     y1 = g.row(p.y + radius);
  for (std::int64_t cy = y0; cy <= y1; ++cy)
    for (std::int64_t cx = x0; cx <= x1; ++cx) {
      const std::size_t c = g.at(cx, cy);
      for (std::uint32_t m = g.start[c]; m < g.start[c + 1]; ++m) {
        const std::uint32_t j = g.members[m];
        const double dx = cloud_.points[j].x - p.x, dy = cloud_.points[j].y - p.y;
        if (j != point && dx * dx + dy * dy <= radius * radius) neighbours_.push_back(j);
      }
    }
  return neighbours_.size() >= kWantedNeighbours;
}

// The plane z = a dx + b dy + c through the ground around a point (offsets from it), by weighted least
// squares: nearer points weigh more, and points above the last iteration's plane less (Kraus & Pfeifer's
// asymmetric weights), over kFitIterations passes.
PlaneFit Densification::fitLocalGround(std::uint32_t point) const {
  const Point3f& p = cloud_.points[point];
  double radius = params_.radius;
  for (int grow = 0; grow < 3 && !gatherGround(p, point, radius); ++grow)
    if (grow < 2) radius *= 2;
  PlaneFit fit;
  if (neighbours_.size() < kFewestNeighbours) return fit;
  offsets_.resize(neighbours_.size());
  fit.nearest = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < neighbours_.size(); ++k) {
    const Point3f& q = cloud_.points[neighbours_[k]];
    Offset& o = offsets_[k];
    o.dx = double(q.x) - p.x;
    o.dy = double(q.y) - p.y;
    o.dz = double(q.z) - p.z;
    const double distance2 = o.dx * o.dx + o.dy * o.dy;
    fit.nearest = std::min(fit.nearest, distance2);
    o.nearWeight = 1.0 / (1.0 + distance2 / (radius * radius));
    o.weight = o.nearWeight;
  }
  fit.nearest = std::sqrt(fit.nearest);
  Eigen::Vector3d plane = Eigen::Vector3d::Zero();
  for (int iteration = 0; iteration < kFitIterations; ++iteration) {
    // The normal equations' sums (x, y, 1 against z), a ridge of 1e-6 keeping a degenerate set solvable.
    double sw = 1e-6, sx = 0, sy = 0, sxx = 1e-6, sxy = 0, syy = 1e-6, sz = 0, sxz = 0, syz = 0;
    for (const Offset& o : offsets_) {
      const double w = o.weight;
      sw += w;
      sx += w * o.dx;
      sy += w * o.dy;
      sxx += w * o.dx * o.dx;
      sxy += w * o.dx * o.dy;
      syy += w * o.dy * o.dy;
      sz += w * o.dz;
      sxz += w * o.dx * o.dz;
      syz += w * o.dy * o.dz;
    }
    Eigen::Matrix3d normal;
    normal << sxx, sxy, sx, sxy, syy, sy, sx, sy, sw;
    plane = normal.ldlt().solve(Eigen::Vector3d(sxz, syz, sz));
    for (Offset& o : offsets_) {
      const double above = (o.dz - (plane.x() * o.dx + plane.y() * o.dy + plane.z())) / kAboveWeightScale;
      o.weight = above <= 0 ? o.nearWeight : o.nearWeight / (1.0 + above * above * above * above);
    }
  }
  fit.ok = true;
  fit.residual = -plane.z();
  fit.slope = std::hypot(plane.x(), plane.y());
  return fit;
}

void checkParams(const DensificationParams& p) {
  if (!(p.seedCell > 0 && p.seedCell <= 10000))
    throw UsageError("densify-seed-cell must lie in (0, 10000] m");
  if (!(p.radius > 0 && p.radius <= 1000)) throw UsageError("densify-radius must lie in (0, 1000] m");
  if (!(p.tolerance > 0) || !(p.minBand >= 0) || !(p.noiseFactor >= 0) || !(p.slopeAllowance >= 0) ||
      !(p.angleDeg > 0 && p.angleDeg < 90) || p.passes < 0)
    throw UsageError("densify parameters out of range");
}

}  // namespace

DensificationStats densifyGround(const PointCloud& cloud, const DensificationParams& params,
                                 std::vector<std::uint8_t>& classification) {
  checkParams(params);
  return Densification(cloud, params, classification).run();
}

}  // namespace sieve

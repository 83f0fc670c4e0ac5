#include "surface_points.h"

#include <Eigen/Eigenvalues>
#include <algorithm>

#include "../core/plane_fit.h"
#include "../voxel/voxel_hash.h"

namespace sieve {

void thinToVoxels(const std::vector<Point3f>& points, const std::vector<std::uint32_t>& indices, double voxel,
                  std::vector<std::uint32_t>& kept) {
  kept.clear();
  VoxelHash seen;
  seen.reserve(indices.size() / 2 + 16);
  const double inverse = 1.0 / voxel;
  for (std::uint32_t i : indices) {
    const Point3f& p = points[i];
    if (!isValidPoint(p)) continue;
    const std::uint64_t key = packVoxelKey(voxelCoordinate(p.x, inverse), voxelCoordinate(p.y, inverse),
                                           voxelCoordinate(p.z, inverse));
    if (seen.insert(key, i) == i) kept.push_back(i);
  }
}

namespace {

// Points bucketed by voxels of edge `radius`: the neighbours of a point within radius are in the 27 voxels
// around its own.
struct Buckets {
  VoxelHash index;
  std::vector<std::uint32_t> start, items;  // CSR over the voxels in first-seen order
  double inverse = 1;

  void build(const std::vector<Point3f>& points, double radius) {
    inverse = 1.0 / radius;
    index.clear();
    std::vector<std::uint32_t> voxelOf(points.size());
    std::vector<std::uint32_t> counts;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const Point3f& p = points[i];
      const std::uint64_t key = packVoxelKey(voxelCoordinate(p.x, inverse), voxelCoordinate(p.y, inverse),
                                             voxelCoordinate(p.z, inverse));
      const std::uint32_t v = index.insert(key, std::uint32_t(counts.size()));
      if (v == counts.size()) counts.push_back(0);
      ++counts[v];
      voxelOf[i] = v;
    }
    start.assign(counts.size() + 1, 0);
    for (std::size_t v = 0; v < counts.size(); ++v) start[v + 1] = start[v] + counts[v];
    items.resize(points.size());
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < points.size(); ++i) items[fill[voxelOf[i]]++] = std::uint32_t(i);
  }
};

}  // namespace

namespace {

std::array<float, 6> upperTriangle(const Eigen::Matrix3d& m) {
  return {float(m(0, 0)), float(m(0, 1)), float(m(0, 2)), float(m(1, 1)), float(m(1, 2)), float(m(2, 2))};
}

}  // namespace

Eigen::Matrix3d lineInformation(const Eigen::Vector3d& d, bool ground) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // A ring on the ground says nothing across it: the true normal on a slope is not the vertical (measured:
  // the vertical across the ring tilted the estimate on a park's 15 degree hillside).
  if (ground) return Eigen::Matrix3d::Zero();
  if (std::abs(d.z()) >= 0.7) return Eigen::Matrix3d::Identity() - d * d.transpose();
  Eigen::Vector3d m = d.cross(up);
  if (m.squaredNorm() < 1e-12) return Eigen::Matrix3d::Zero();
  m.normalize();
  return m * m.transpose();
}

void fitSurface(const std::vector<Point3f>& offsets, const SurfaceParams& params, SurfacePoint& s) {
  s.normal = {0, 0, 0};
  s.information = {0, 0, 0, 0, 0, 0};
  s.covariance = {1, 0, 0, 1, 0, 1};
  if (offsets.size() < 5) return;  // too few to tell a shape
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Point3f& o : offsets) mean += Eigen::Vector3d(o.x, o.y, o.z);
  mean /= double(offsets.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Point3f& o : offsets) {
    const Eigen::Vector3d d = Eigen::Vector3d(o.x, o.y, o.z) - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  const Eigen::Vector3d spread = solver.eigenvalues();  // ascending
  if (!(spread(2) > 0)) return;
  const Eigen::Matrix3d axes = solver.eigenvectors();  // column 0: least spread, column 2: most
  if (!(spread(1) >= params.minPlanarity * spread(2))) {
    s.information = upperTriangle(lineInformation(axes.col(2), s.ground));
    return;
  }
  const Eigen::Vector3d n = axes.col(0);
  const Eigen::Vector3d shape(params.planeEpsilon, 1.0, 1.0);
  s.normal = {float(n.x()), float(n.y()), float(n.z())};
  s.information = upperTriangle(n * n.transpose());
  s.covariance = upperTriangle(axes * shape.asDiagonal() * axes.transpose());
}

void estimateSurfaces(const std::vector<Point3f>& points, const SurfaceParams& params,
                      std::vector<SurfacePoint>& out) {
  estimateSurfaces(points, points, params, out, false);
}

void estimateSurfaces(const std::vector<Point3f>& points, const std::vector<Point3f>& neighbourhood,
                      const SurfaceParams& params, std::vector<SurfacePoint>& out, bool ground) {
  out.resize(points.size());
  Buckets buckets;
  buckets.build(neighbourhood, params.radius);
  const double radius2 = params.radius * params.radius;
  const std::size_t k = std::size_t(std::max(3, params.neighbours));
  std::vector<std::pair<float, std::uint32_t>> candidates;
  std::vector<Point3f> offsets;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point3f& p = points[i];
    SurfacePoint& s = out[i];
    s = SurfacePoint{};
    s.position = p;
    s.ground = ground;
    candidates.clear();
    const std::int64_t cx = voxelCoordinate(p.x, buckets.inverse), cy = voxelCoordinate(p.y, buckets.inverse),
                       cz = voxelCoordinate(p.z, buckets.inverse);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::uint32_t v = buckets.index.find(packVoxelKey(cx + dx, cy + dy, cz + dz));
          if (v == VoxelHash::kAbsent) continue;
          for (std::uint32_t j = buckets.start[v]; j < buckets.start[v + 1]; ++j) {
            const Point3f& q = neighbourhood[buckets.items[j]];
            const float ex = q.x - p.x, ey = q.y - p.y, ez = q.z - p.z;
            const float d2 = ex * ex + ey * ey + ez * ez;
            if (d2 <= radius2) candidates.emplace_back(d2, buckets.items[j]);
          }
        }
    if (candidates.size() > k) {
      std::nth_element(candidates.begin(), candidates.begin() + std::ptrdiff_t(k), candidates.end());
      candidates.resize(k);
    }
    offsets.clear();
    for (const auto& c : candidates) {
      const Point3f& q = neighbourhood[c.second];
      offsets.push_back({q.x - p.x, q.y - p.y, q.z - p.z});
    }
    fitSurface(offsets, params, s);
  }
}

namespace {

// Per-cell plane sums over a 2D grid, each in coordinates relative to its cell's corner.
struct GroundCells {
  double cell = 1, inverse = 1;
  VoxelHash index;
  std::vector<PlaneSums> sums;
  std::vector<std::int64_t> cx, cy;

  void build(const std::vector<Point3f>& sample, double cellSize) {
    cell = cellSize;
    inverse = 1.0 / cellSize;
    index.clear();
    sums.clear();
    cx.clear();
    cy.clear();
    for (const Point3f& p : sample) {
      const std::int64_t i = voxelCoordinate(p.x, inverse), j = voxelCoordinate(p.y, inverse);
      const std::uint32_t k = index.insert(packVoxelKey(i, j, 0), std::uint32_t(sums.size()));
      if (k == sums.size()) {
        sums.emplace_back();
        cx.push_back(i);
        cy.push_back(j);
      }
      sums[k].add(p.x - double(i) * cell, p.y - double(j) * cell, p.z);
    }
  }
  // The sums of the (2 reach + 1)^2 cells around (i, j), relative to the point (x, y).
  PlaneSums around(double x, double y, int reach) const {
    const std::int64_t i = voxelCoordinate(x, inverse), j = voxelCoordinate(y, inverse);
    PlaneSums total;
    for (std::int64_t di = -reach; di <= reach; ++di)
      for (std::int64_t dj = -reach; dj <= reach; ++dj) {
        const std::uint32_t k = index.find(packVoxelKey(i + di, j + dj, 0));
        if (k == VoxelHash::kAbsent) continue;
        total.addShifted(sums[k], double(i + di) * cell - x, double(j + dj) * cell - y);
      }
    return total;
  }
};

// Whether the sums' points spread in two horizontal directions (not a ring's line), as the spreads of their
// x y covariance compare.
bool spreadsInTwoDirections(const PlaneSums& s, double minPlanarity) {
  if (s.count < 8) return false;
  const double n = s.count;
  const double xx = s.sxx - s.sx * s.sx / n, yy = s.syy - s.sy * s.sy / n, xy = s.sxy - s.sx * s.sy / n;
  const double mean = 0.5 * (xx + yy), half = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  const double large = mean + half, small = mean - half;
  return large > 0 && small >= minPlanarity * large;
}

}  // namespace

void fitGroundSurfaces(const std::vector<Point3f>& points, const std::vector<Point3f>& sample,
                       const SurfaceParams& params, std::vector<SurfacePoint>& out) {
  // Cells of a sixth of the radius; the smallest window of (2 reach + 1)^2 cells around the point whose
  // points spread both ways: near the sensor half the radius, where the rings are sparse up to one and a half
  // times it. Windows up to four times the radius (rural hills) registered a park's rolling ground worse: 0.9
  // % over 10 m against 0.4 % (docs/mapping.md).
  GroundCells cells;
  cells.build(sample, params.radius / 6);
  constexpr int kReaches[] = {1, 2, 4};
  out.resize(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    SurfacePoint& s = out[k];
    s = SurfacePoint{};
    s.position = points[k];
    s.ground = true;
    bool found = false;
    double a = 0, b = 0, c = 0;
    for (int reach : kReaches) {
      const PlaneSums around = cells.around(points[k].x, points[k].y, reach);
      if (around.count >= 8 &&
          (!around.solve(a, b, c) || around.residual(a, b, c) > params.groundPlaneTolerance))
        break;  // the ground bends within this window: a larger one would bend more
      if ((found = spreadsInTwoDirections(around, params.minPlanarity))) break;
    }
    if (!found) continue;
    const Eigen::Vector3d n = Eigen::Vector3d(-b, -c, 1).normalized();
    s.normal = {float(n.x()), float(n.y()), float(n.z())};
    s.information = upperTriangle(n * n.transpose());
    const Eigen::Matrix3d covariance =
        Eigen::Matrix3d::Identity() - (1.0 - params.planeEpsilon) * (n * n.transpose());
    s.covariance = upperTriangle(covariance);
  }
}

}  // namespace sieve

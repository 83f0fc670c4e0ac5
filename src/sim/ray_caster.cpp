#include "ray_caster.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sieve::sim {

namespace {
constexpr double kEpsilon = 1e-9;

bool firstRoot(double a, double b, double c, double& t) {
  const double disc = b * b - 4 * a * c;
  if (disc < 0 || a == 0) return false;
  const double s = std::sqrt(disc);
  const double t0 = (-b - s) / (2 * a), t1 = (-b + s) / (2 * a);
  if (t0 > kEpsilon)
    t = t0;
  else if (t1 > kEpsilon)
    t = t1;
  else
    return false;
  return true;
}
}  // namespace

namespace {

// Each shape in its own frame: lo, ld the ray's origin and direction there; the normal comes out in the
// world frame. Inlined into intersectPrimitive, the ray caster's innermost call.
[[gnu::always_inline]] inline bool intersectBox(const Primitive& p, const Eigen::Vector3d& lo,
                                                const Eigen::Vector3d& ld, double& t,
                                                Eigen::Vector3d& normal) {
  double tNear = -std::numeric_limits<double>::infinity(), tFar = std::numeric_limits<double>::infinity();
  int axisNear = 0, axisFar = 0;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(ld[k]) < 1e-15) {
      if (std::abs(lo[k]) > p.halfSize[k]) return false;
      continue;
    }
    double a = (-p.halfSize[k] - lo[k]) / ld[k], b = (p.halfSize[k] - lo[k]) / ld[k];
    if (a > b) std::swap(a, b);
    if (a > tNear) {
      tNear = a;
      axisNear = k;
    }
    if (b < tFar) {
      tFar = b;
      axisFar = k;
    }
    if (tNear > tFar) return false;
  }
  int axis;
  if (tNear > kEpsilon) {
    t = tNear;
    axis = axisNear;
  } else if (tFar > kEpsilon) {
    t = tFar;
    axis = axisFar;
  } else
    return false;
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  n[axis] = (lo[axis] + t * ld[axis]) > 0 ? 1.0 : -1.0;
  normal = p.rotation * n;
  return true;
}

[[gnu::always_inline]] inline bool intersectEllipsoid(const Primitive& p, const Eigen::Vector3d& lo,
                                                      const Eigen::Vector3d& ld, double& t,
                                                      Eigen::Vector3d& normal) {
  const Eigen::Vector3d so = lo.cwiseQuotient(p.halfSize), sd = ld.cwiseQuotient(p.halfSize);
  if (!firstRoot(sd.squaredNorm(), 2 * so.dot(sd), so.squaredNorm() - 1, t)) return false;
  const Eigen::Vector3d hitLocal = lo + t * ld;
  normal = (p.rotation * hitLocal.cwiseQuotient(p.halfSize.cwiseProduct(p.halfSize))).normalized();
  return true;
}

[[gnu::always_inline]] inline bool intersectCylinder(const Primitive& p, const Eigen::Vector3d& lo,
                                                     const Eigen::Vector3d& ld, double& t,
                                                     Eigen::Vector3d& normal) {
  const double r = p.halfSize.x(), length = p.halfSize.z();
  double best = std::numeric_limits<double>::infinity();
  Eigen::Vector3d bestNormal = Eigen::Vector3d::UnitZ();
  double tc;
  if (firstRoot(ld.x() * ld.x() + ld.y() * ld.y(), 2 * (lo.x() * ld.x() + lo.y() * ld.y()),
                lo.x() * lo.x() + lo.y() * lo.y() - r * r, tc)) {
    // The first root may be outside the length while the second is inside: try both.
    const double a = ld.x() * ld.x() + ld.y() * ld.y(), b = 2 * (lo.x() * ld.x() + lo.y() * ld.y()),
                 c = lo.x() * lo.x() + lo.y() * lo.y() - r * r;
    const double s = std::sqrt(std::max(0.0, b * b - 4 * a * c));
    for (double root : {(-b - s) / (2 * a), (-b + s) / (2 * a)}) {
      if (root <= kEpsilon || root >= best) continue;
      const double z = lo.z() + root * ld.z();
      if (z < 0 || z > length) continue;
      best = root;
      const Eigen::Vector3d h = lo + root * ld;
      bestNormal = Eigen::Vector3d(h.x(), h.y(), 0).normalized();
    }
  }
  if (std::abs(ld.z()) > 1e-15) {
    for (double capZ : {0.0, length}) {
      const double root = (capZ - lo.z()) / ld.z();
      if (root <= kEpsilon || root >= best) continue;
      const Eigen::Vector3d h = lo + root * ld;
      if (h.x() * h.x() + h.y() * h.y() > r * r) continue;
      best = root;
      bestNormal = Eigen::Vector3d(0, 0, capZ == 0.0 ? -1.0 : 1.0);
    }
  }
  if (!std::isfinite(best)) return false;
  t = best;
  normal = p.rotation * bestNormal;
  return true;
}

}  // namespace

bool intersectPrimitive(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t,
                        Eigen::Vector3d& normal) {
  const Eigen::Vector3d lo = p.rotation.transpose() * (o - p.center);
  const Eigen::Vector3d ld = p.rotation.transpose() * d;
  switch (p.shape) {
    case Shape::Box:
      return intersectBox(p, lo, ld, t, normal);
    case Shape::Ellipsoid:
      return intersectEllipsoid(p, lo, ld, t, normal);
    case Shape::Cylinder:
      return intersectCylinder(p, lo, ld, t, normal);
  }
  return false;
}

RayCaster::RayCaster(const Scene& scene, double gridCell) : scene_(scene), cell_(gridCell) {
  const auto& prims = scene.primitives;
  zLow_ = scene.terrain.minZ;
  zHigh_ = scene.terrain.maxZ;
  if (prims.empty()) return;
  Eigen::Vector3d lo = prims[0].boundsMin, hi = prims[0].boundsMax;
  for (const auto& p : prims) {
    lo = lo.cwiseMin(p.boundsMin);
    hi = hi.cwiseMax(p.boundsMax);
  }
  zLow_ = std::min(zLow_, lo.z());
  zHigh_ = std::max(zHigh_, hi.z());
  gridX0_ = lo.x();
  gridY0_ = lo.y();
  gridNx_ = int((hi.x() - lo.x()) / cell_) + 1;
  gridNy_ = int((hi.y() - lo.y()) / cell_) + 1;
  std::vector<std::uint32_t> counts(std::size_t(gridNx_) * gridNy_ + 1, 0);
  auto cellRange = [&](const Primitive& p, int& i0, int& i1, int& j0, int& j1) {
    i0 = int((p.boundsMin.x() - gridX0_) / cell_);
    i1 = int((p.boundsMax.x() - gridX0_) / cell_);
    j0 = int((p.boundsMin.y() - gridY0_) / cell_);
    j1 = int((p.boundsMax.y() - gridY0_) / cell_);
  };
  for (const auto& p : prims) {
    int i0, i1, j0, j1;
    cellRange(p, i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) ++counts[std::size_t(j) * gridNx_ + i + 1];
  }
  for (std::size_t k = 1; k < counts.size(); ++k) counts[k] += counts[k - 1];
  cellStart_ = counts;
  cellItems_.resize(counts.back());
  std::vector<std::uint32_t> fill(counts.begin(), counts.end() - 1);
  for (std::uint32_t index = 0; index < prims.size(); ++index) {
    int i0, i1, j0, j1;
    cellRange(prims[index], i0, i1, j0, j1);
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) cellItems_[fill[std::size_t(j) * gridNx_ + i]++] = index;
  }
}

bool RayCaster::terrainHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0, double t1,
                           double& t) const {
  const HeightField& h = scene_.terrain;
  const double horizontal = std::hypot(d.x(), d.y());
  // f(t) = ray height above the surface. It can fall by at most (maxSlope * horizontal - d.z) per metre, so a
  // step of f / that rate never crosses the surface (the surface is Lipschitz with constant maxSlope).
  const double fallRate = h.maxSlope * horizontal - d.z();
  if (fallRate <= 0) return false;
  double s = std::max(t0, 0.0);
  for (int iteration = 0; iteration < 4000 && s <= t1; ++iteration) {
    const double x = o.x() + s * d.x(), y = o.y() + s * d.y();
    if (!h.contains(x, y)) {
      // Outside the grid there is no ground; step to where the ray might enter it again, or give up.
      return false;
    }
    const double f = o.z() + s * d.z() - h.height(x, y);
    if (f < 1e-5) {
      if (f < -1e-3) return false;  // started below the surface
      t = s;
      return true;
    }
    s += f / fallRate;
  }
  return false;
}

// The moving objects where they are at `time`: the ray moved back by each object's displacement against its
// parts as they were at time 0, after a test against the sphere that holds them.
namespace {

// The part [t0, t1] of the ray within the scene's height band [zLow, zHigh]; false when it has none.
[[gnu::always_inline]] inline bool clipToHeightBand(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                                    double zLow, double zHigh, double& t0, double& t1) {
  if (std::abs(d.z()) > 1e-12) {
    double a = (zLow - o.z()) / d.z(), b = (zHigh - o.z()) / d.z();
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  } else if (o.z() < zLow || o.z() > zHigh) {
    return false;
  }
  return t0 <= t1;
}

[[gnu::always_inline]] inline void recordHit(RayHit& result, const Primitive& p, double t,
                                             const Eigen::Vector3d& n) {
  result.hit = true;
  result.range = t;
  result.normal = n;
  result.semanticId = p.semanticId;
  result.instanceId = p.instanceId;
  result.asprsClass = p.asprsClass;
  result.reflectivity = p.reflectivity;
}

}  // namespace

void RayCaster::castMovers(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double time, double& best,
                           RayHit& result) const {
  for (const Mover& m : scene_.movers) {
    const Eigen::Vector3d shifted = o - time * m.velocity;
    const Eigen::Vector3d toCenter = m.center - shifted;
    const double along = toCenter.dot(d);
    if (along + m.radius < 0 || (toCenter - along * d).squaredNorm() > m.radius * m.radius) continue;
    for (const Primitive& p : m.parts) {
      double t;
      Eigen::Vector3d n;
      if (intersectPrimitive(p, shifted, d, t, n) && t < best) {
        best = t;
        recordHit(result, p, t, n);
      }
    }
  }
}

RayHit RayCaster::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double maxRange,
                       std::uint64_t rayKey, double time) const {
  RayHit result;
  double best = maxRange;
  if (!scene_.movers.empty()) castMovers(o, d, time, best, result);
  double t0 = 0, t1 = maxRange;
  if (!clipToHeightBand(o, d, zLow_, zHigh_, t0, t1)) return result;
  const auto& prims = scene_.primitives;
  if (!prims.empty()) {
    // 2D DDA over the primitive grid from t0 to t1, stopping once a cell starts beyond the best hit.
    const double px = o.x() + t0 * d.x() - gridX0_, py = o.y() + t0 * d.y() - gridY0_;
    int i = int(std::floor(px / cell_)), j = int(std::floor(py / cell_));
    const int stepI = d.x() > 0 ? 1 : -1, stepJ = d.y() > 0 ? 1 : -1;
    const double inf = std::numeric_limits<double>::infinity();
    const double dtx = std::abs(d.x()) > 1e-15 ? cell_ / std::abs(d.x()) : inf;
    const double dty = std::abs(d.y()) > 1e-15 ? cell_ / std::abs(d.y()) : inf;
    double nextX =
        std::abs(d.x()) > 1e-15 ? t0 + ((d.x() > 0 ? (i + 1) * cell_ : i * cell_) - px) / d.x() : inf;
    double nextY =
        std::abs(d.y()) > 1e-15 ? t0 + ((d.y() > 0 ? (j + 1) * cell_ : j * cell_) - py) / d.y() : inf;
    double cellEntry = t0;
    std::uint32_t tested[64];
    int testedCount = 0;
    while (cellEntry <= std::min(t1, best)) {
      if (i >= 0 && j >= 0 && i < gridNx_ && j < gridNy_) {
        const std::size_t k = std::size_t(j) * gridNx_ + i;
        for (std::uint32_t at = cellStart_[k]; at < cellStart_[k + 1]; ++at) {
          const std::uint32_t index = cellItems_[at];
          bool seen = false;
          for (int q = 0; q < testedCount; ++q) seen |= tested[q] == index;
          if (seen) continue;
          if (testedCount < 64) tested[testedCount++] = index;
          const Primitive& p = prims[index];
          if (p.porosity > 0 && uniform01(rayKey * 0x2545F4914F6CDD1DULL + index) < p.porosity) continue;
          double t;
          Eigen::Vector3d n;
          if (intersectPrimitive(p, o, d, t, n) && t < best) {
            best = t;
            recordHit(result, p, t, n);
          }
        }
      } else if ((i < 0 && stepI < 0) || (j < 0 && stepJ < 0) || (i >= gridNx_ && stepI > 0) ||
                 (j >= gridNy_ && stepJ > 0)) {
        break;  // left the grid for good
      }
      if (nextX < nextY) {
        cellEntry = nextX;
        nextX += dtx;
        i += stepI;
      } else {
        cellEntry = nextY;
        nextY += dty;
        j += stepJ;
      }
      if (!std::isfinite(cellEntry)) break;
    }
  }
  double tTerrain;
  if (terrainHit(o, d, t0, std::min(t1, best), tTerrain) && tTerrain < best) {
    const Eigen::Vector3d p = o + tTerrain * d;
    result.hit = true;
    result.range = tTerrain;
    result.normal = scene_.terrain.normal(p.x(), p.y());
    result.semanticId = scene_.terrain.classAt(p.x(), p.y());
    result.instanceId = 0;
    result.asprsClass = 2;
    result.reflectivity = result.semanticId == 40 ? 0.15f : result.semanticId == 48 ? 0.25f : 0.35f;
  }
  return result;
}

}  // namespace sieve::sim

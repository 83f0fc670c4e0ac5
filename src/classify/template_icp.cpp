#include "template_icp.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "../core/angles.h"

namespace sieve {

namespace {

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

using Planar = PlanarMotion;

Planar fromYaw(double yaw, const Eigen::Vector2d& t = Eigen::Vector2d::Zero()) {
  Planar p;
  p.c = std::cos(yaw);
  p.s = std::sin(yaw);
  p.t = t;
  return p;
}

// The closed-form weighted least-squares 2D rigid motion a -> b of paired points (2D Kabsch / Umeyama without
// scale): yaw = atan2(Sxy - Syx, Sxx + Syy) of the centred cross-covariance, then the means' translation.
bool solvePlanar(const std::vector<Eigen::Vector2d>& a, const std::vector<Eigen::Vector2d>& b,
                 const std::vector<double>& w, Planar& out) {
  const std::size_t n = a.size();
  if (n < 3) return false;
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mb = Eigen::Vector2d::Zero();
  double total = 0;
  for (std::size_t k = 0; k < n; ++k) ma += w[k] * a[k], mb += w[k] * b[k], total += w[k];
  if (!(total > 0)) return false;
  ma /= total;
  mb /= total;
  double sxx = 0, sxy = 0, syx = 0, syy = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector2d da = a[k] - ma, db = b[k] - mb;
    sxx += w[k] * da.x() * db.x(), sxy += w[k] * da.x() * db.y(), syx += w[k] * da.y() * db.x(),
        syy += w[k] * da.y() * db.y();
  }
  const double yaw = std::atan2(sxy - syx, sxx + syy);
  out = fromYaw(yaw);
  out.t = mb - Eigen::Vector2d(out.c * ma.x() - out.s * ma.y(), out.s * ma.x() + out.c * ma.y());
  return true;
}

// One ICP from an initial yaw: `iterations` steps, each on a fresh uniform sample of the test points.
Planar align(const ObjectCloud& test, const ObjectCloud& tmpl, const TemplateIcpParams& params, Planar pose,
             std::uint64_t stream) {
  const float cutoff2 = float(params.cutoff * params.cutoff);
  std::vector<Eigen::Vector2d> a, b;
  std::vector<double> w;
  const std::size_t n = test.points.size();
  const double scale2 = params.robustScale * params.robustScale;
  for (int iteration = 0; iteration < params.iterations; ++iteration) {
    a.clear();
    b.clear();
    w.clear();
    for (int k = 0; k < params.samples; ++k) {
      const std::size_t i =
          std::size_t(mix(stream ^ (std::uint64_t(iteration) << 32) ^ std::uint64_t(k)) % n);
      const Eigen::Vector3f q = pose.apply(test.points[i]);
      float d2 = 0;
      const int j = tmpl.grid.nearest(q, cutoff2, &d2);
      if (j < 0) continue;
      const Eigen::Vector3f& m = tmpl.grid.points()[std::size_t(j)];
      a.emplace_back(test.points[i].x(), test.points[i].y());
      b.emplace_back(m.x(), m.y());
      // Plain least squares, or the Geman-McClure kernel's weight as one step of iteratively reweighted least
      // squares (the robust variant: what a Ceres solve of the same kernel would converge to, step by step).
      const double r = scale2 / (scale2 + double(d2));
      w.push_back(scale2 > 0 ? r * r : 1.0);
    }
    Planar next;
    if (!solvePlanar(a, b, w, next)) break;
    pose = next;
  }
  return pose;
}

// eq. 1 over the error samples of both sides, each distance capped at the cut-off; with `most` > 0, over at
// most that many evenly strided samples of each side (the coarse ranking of initial yaws).
void symmetricError(const ObjectCloud& test, const ObjectCloud& tmpl, const Planar& pose, double cutoff,
                    double& sum, double& mean, std::size_t most = 0) {
  const float cutoff2 = float(cutoff * cutoff);
  const auto strideOf = [most](std::size_t n) { return most > 0 && n > most ? (n + most - 1) / most : 1; };
  const std::size_t testStride = strideOf(test.errorSample.size()),
                    tmplStride = strideOf(tmpl.errorSample.size());
  double testSum = 0, tmplSum = 0;
  std::size_t testCount = 0, tmplCount = 0;
  for (std::size_t k = 0; k < test.errorSample.size(); k += testStride, ++testCount) {
    float d2;
    tmpl.grid.nearest(pose.apply(test.points[test.errorSample[k]]), cutoff2, &d2);
    testSum += std::sqrt(double(d2));
  }
  for (std::size_t k = 0; k < tmpl.errorSample.size(); k += tmplStride, ++tmplCount) {
    float d2;
    test.grid.nearest(pose.applyInverse(tmpl.points[tmpl.errorSample[k]]), cutoff2, &d2);
    tmplSum += std::sqrt(double(d2));
  }
  // A strided side stands for all its samples.
  sum = testSum * double(test.errorSample.size()) / double(std::max<std::size_t>(1, testCount)) +
        tmplSum * double(tmpl.errorSample.size()) / double(std::max<std::size_t>(1, tmplCount));
  const std::size_t count = test.errorSample.size() + tmpl.errorSample.size();
  mean = count ? sum / double(count) : cutoff;
}

constexpr std::size_t kCoarseErrorPoints = 64;  // per side, for ranking the initial yaws

}  // namespace

double overlapFraction(const ObjectCloud& larger, const ObjectCloud& other, double yaw,
                       const Eigen::Vector2d& t, double radius) {
  if (larger.errorSample.empty()) return 0;
  const Planar toOther = fromYaw(yaw, t);
  const float radius2 = float(radius * radius);
  std::size_t inside = 0;
  for (std::uint32_t i : larger.errorSample) {
    const Eigen::Vector3f& p = larger.points[i];
    const std::uint32_t plane = larger.overlapIndex.find(packVoxelKey(
        voxelCoordinate(p.x(), larger.overlapInverse), voxelCoordinate(p.y(), larger.overlapInverse),
        voxelCoordinate(p.z(), larger.overlapInverse)));
    const Eigen::Vector3f n =
        plane == VoxelHash::kAbsent ? Eigen::Vector3f::UnitZ() : larger.overlapNormals[plane];
    // Two planes through p, normal to p's plane and to each other: the four quadrants about the normal.
    Eigen::Vector3f u = n.unitOrthogonal();
    Eigen::Vector3f v = n.cross(u);
    const Eigen::Vector3f q = toOther.apply(p);
    const Eigen::Vector3f nu = toOther.apply(u) - toOther.apply(Eigen::Vector3f::Zero());
    const Eigen::Vector3f nv = toOther.apply(v) - toOther.apply(Eigen::Vector3f::Zero());
    int seen = 0;
    other.grid.forEachAround(q, [&](std::uint32_t j) {
      if (seen == 15) return;
      const Eigen::Vector3f d = other.grid.points()[j] - q;
      if (d.squaredNorm() > radius2) return;
      seen |= 1 << ((d.dot(nu) >= 0 ? 1 : 0) + (d.dot(nv) >= 0 ? 2 : 0));
    });
    inside += seen == 15;
  }
  return double(inside) / double(larger.errorSample.size());
}

namespace {
std::uint64_t pairStream(const ObjectCloud& test, const ObjectCloud& tmpl, const TemplateIcpParams& params) {
  return mix(params.seed ^ test.key ^ (tmpl.key * 0x9E3779B97F4A7C15ULL));
}
}  // namespace

CoarseAlignment coarseAlign(const ObjectCloud& test, const ObjectCloud& tmpl,
                            const TemplateIcpParams& params) {
  CoarseAlignment coarse;
  if (test.points.empty() || tmpl.points.empty()) return coarse;
  // The initial yaws: the major axes brought together, the same turned over, and a coarse sweep.
  std::vector<double> yaws{tmpl.principalYaw - test.principalYaw,
                           tmpl.principalYaw - test.principalYaw + kPi};
  for (int k = 0; k < params.sweepYaws; ++k)
    yaws.push_back(2 * kPi * (double(k) + 0.5) / double(params.sweepYaws));
  const std::uint64_t stream = pairStream(test, tmpl, params);
  // Coarse to fine: a few iterations from every initial yaw, ranked by a thinned eq. 1; the best refine-yaws
  // of them run the remaining iterations and are scored in full (refineAlignment).
  TemplateIcpParams few = params;
  few.iterations = std::min(params.coarseIterations, params.iterations);
  few.samples = std::min(params.coarseSamples, params.samples);
  for (std::size_t k = 0; k < yaws.size(); ++k) {
    const Planar pose = align(test, tmpl, few, fromYaw(yaws[k]), mix(stream + k));
    double sum, mean;
    symmetricError(test, tmpl, pose, params.cutoff, sum, mean, kCoarseErrorPoints);
    coarse.starts.emplace_back(mean, pose);
  }
  std::stable_sort(coarse.starts.begin(), coarse.starts.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  coarse.error = coarse.starts.front().first;
  coarse.initialYaws = int(yaws.size());
  return coarse;
}

TemplateMatch refineAlignment(const ObjectCloud& test, const ObjectCloud& tmpl,
                              const TemplateIcpParams& params, const CoarseAlignment& coarse) {
  TemplateMatch best;
  best.errorMean = best.errorSum = 1e300;
  if (coarse.starts.empty()) {
    best.errorMean = best.errorSum = params.cutoff;
    return best;
  }
  const std::uint64_t stream = pairStream(test, tmpl, params);
  TemplateIcpParams fine = params;
  fine.iterations = params.iterations - std::min(params.coarseIterations, params.iterations);
  const std::size_t refined =
      std::min<std::size_t>(coarse.starts.size(), std::size_t(std::max(1, params.refineYaws)));
  for (std::size_t k = 0; k < refined; ++k) {
    const Planar pose = fine.iterations > 0 ? align(test, tmpl, fine, coarse.starts[k].second,
                                                    mix(stream + std::size_t(coarse.initialYaws) + k))
                                            : coarse.starts[k].second;
    double sum, mean;
    symmetricError(test, tmpl, pose, params.cutoff, sum, mean);
    if (mean < best.errorMean) {
      best.errorMean = mean;
      best.errorSum = sum;
      best.yaw = pose.yaw();
      best.translation = pose.t;
    }
  }
  best.initialYaws = coarse.initialYaws;
  // The overlap of the larger cloud (sum of its covariance's eigenvalues) with the other.
  const bool testLarger = test.eigenvalues.sum() >= tmpl.eigenvalues.sum();
  if (testLarger) {
    best.overlap = overlapFraction(test, tmpl, best.yaw, best.translation, params.cutoff);
  } else {
    // The template's frame into the test's: the inverse of test -> template.
    const Planar inverse = fromYaw(-best.yaw);
    const Eigen::Vector2d t(-(inverse.c * best.translation.x() - inverse.s * best.translation.y()),
                            -(inverse.s * best.translation.x() + inverse.c * best.translation.y()));
    best.overlap = overlapFraction(tmpl, test, -best.yaw, t, params.cutoff);
  }
  best.accepted = best.overlap > params.minOverlap;
  return best;
}

TemplateMatch matchTemplate(const ObjectCloud& test, const ObjectCloud& tmpl,
                            const TemplateIcpParams& params) {
  return refineAlignment(test, tmpl, params, coarseAlign(test, tmpl, params));
}

}  // namespace sieve

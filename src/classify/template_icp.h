// Ground-constrained template ICP, paper [B] §3 (docs/classification.md): a test segment and a template, each
// with the ground under it at z = 0, aligned over (x, y, yaw) only (a pole is never laid on its side), from
// several initial yaws (the principal axes' difference, its flip, a coarse sweep); each iteration draws a
// uniform random sample of the test points, pairs each with its nearest template point within a cut-off and
// takes the closed-form 2D least-squares step (2D Kabsch). The alignment is scored by eq. 1's symmetric error
// and accepted only when the two clouds overlap (the quadrant test).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <utility>
#include <vector>

#include "object_cloud.h"

namespace sieve {

struct TemplateIcpParams {
  int samples = 200;    // icp-samples: test points drawn per iteration (uniform, seeded)
  int iterations = 10;  // icp-iterations
  // m, icp-robust-scale: 0 plain least squares; else each pair weighted by the Geman-McClure kernel of this
  // scale (iteratively reweighted)
  double robustScale = 0;
  double cutoff = 0.5;  // m, icp-cutoff: pairs farther apart are left out (at most the grids' cell)
  int sweepYaws = 2;    // sweep-yaws: initial yaws of the coarse sweep, besides the principal axes and flip
  int coarseIterations = 2;  // icp-coarse-iterations: from every initial yaw, before the best are refined
  int refineYaws = 2;       // icp-refine-yaws: the best initial yaws after the coarse iterations run the rest
  int coarseSamples = 64;   // icp-coarse-samples: test points drawn per coarse iteration
  double minOverlap = 0.1;  // min-overlap: fraction of the larger cloud's points in the overlap to accept
  std::uint64_t seed = 1;   // seed
};

struct TemplateMatch {
  double yaw = 0;                                         // rad: test -> template, about z
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  // m: test -> template, after the yaw
  // eq. 1: over one random point per error-voxel of each side, the distance to the nearest point of the other
  // (capped at icp-cutoff), summed (m); and per point (m), which ranks the templates (the sum grows with
  // size)
  double errorSum = 0, errorMean = 0;
  double overlap = 0;  // fraction of the larger cloud's points whose four quadrants hold points of the other
  bool accepted = false;
  int initialYaws = 0;
};

// A motion in the ground plane: x y turned by the yaw (its cosine and sine) and moved by t; z kept.
struct PlanarMotion {
  double c = 1, s = 0;
  Eigen::Vector2d t = Eigen::Vector2d::Zero();
  Eigen::Vector3f apply(const Eigen::Vector3f& p) const {
    return Eigen::Vector3f(float(c * p.x() - s * p.y() + t.x()), float(s * p.x() + c * p.y() + t.y()), p.z());
  }
  Eigen::Vector3f applyInverse(const Eigen::Vector3f& q) const {
    const double x = q.x() - t.x(), y = q.y() - t.y();
    return Eigen::Vector3f(float(c * x + s * y), float(-s * x + c * y), q.z());
  }
  double yaw() const { return std::atan2(s, c); }
};

// The coarse stage of a match: icp-coarse-iterations from every initial yaw, each start scored by eq. 1 over
// a thinned sample (m); `error` is the best start's, which ranks the candidate templates of a test.
struct CoarseAlignment {
  double error = 1e300;
  std::vector<std::pair<double, PlanarMotion>> starts;  // best first
  int initialYaws = 0;
};
CoarseAlignment coarseAlign(const ObjectCloud& test, const ObjectCloud& tmpl,
                            const TemplateIcpParams& params);
// The fine stage: the best icp-refine-yaws starts run the remaining iterations, scored by eq. 1 in full, and
// the best of them tested for overlap.
TemplateMatch refineAlignment(const ObjectCloud& test, const ObjectCloud& tmpl,
                              const TemplateIcpParams& params, const CoarseAlignment& coarse);

// Test and template as prepareObject made them (the same ObjectCloudParams for both).
TemplateMatch matchTemplate(const ObjectCloud& test, const ObjectCloud& tmpl,
                            const TemplateIcpParams& params);

// The larger cloud's fraction of points in the overlap, with `toOther` mapping the larger's frame into the
// other's (x y rotation and translation; z kept).
double overlapFraction(const ObjectCloud& larger, const ObjectCloud& other, double yaw,
                       const Eigen::Vector2d& t, double radius);

}  // namespace sieve

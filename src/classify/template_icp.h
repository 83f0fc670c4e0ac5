// Ground-constrained template ICP, paper [B] §3 (docs/classification.md): a test segment and a template, each
// with the ground under it at z = 0, aligned over (x, y, yaw) only (a pole is never laid on its side), from
// several initial yaws (the principal axes' difference, its flip, a coarse sweep); each iteration draws a
// uniform random sample of the test points, pairs each with its nearest template point within a cut-off and
// takes the closed-form 2D least-squares step (2D Kabsch). The alignment is scored by eq. 1's symmetric error
// and accepted only when the two clouds overlap (the quadrant test).
#pragma once

#include <Eigen/Core>

#include "object_cloud.h"

namespace sieve {

struct TemplateIcpParams {
  int samples = 200;    // icp-samples: test points drawn per iteration (uniform, seeded)
  int iterations = 10;  // icp-iterations
  double cutoff = 0.5;  // m, icp-cutoff: pairs farther apart are left out (at most the grids' cell)
  int sweepYaws = 4;    // sweep-yaws: initial yaws of the coarse sweep, besides the principal axes and flip
  int coarseIterations = 3;  // icp-coarse-iterations: from every initial yaw, before the best are refined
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

// Test and template as prepareObject made them (the same ObjectCloudParams for both).
TemplateMatch matchTemplate(const ObjectCloud& test, const ObjectCloud& tmpl,
                            const TemplateIcpParams& params);

// The larger cloud's fraction of points in the overlap, with `toOther` mapping the larger's frame into the
// other's (x y rotation and translation; z kept).
double overlapFraction(const ObjectCloud& larger, const ObjectCloud& other, double yaw,
                       const Eigen::Vector2d& t, double radius);

}  // namespace sieve

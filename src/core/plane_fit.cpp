#include "plane_fit.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace sieve {

bool PlaneSums::solve(double& a, double& b, double& c) const {
  Eigen::Matrix3d normal;
  normal << count, sx, sy, sx, sxx, sxy, sy, sxy, syy;
  const Eigen::Vector3d plane = normal.ldlt().solve(Eigen::Vector3d(sz, sxz, syz));
  if (!plane.allFinite()) return false;
  a = plane[0];
  b = plane[1];
  c = plane[2];
  return true;
}

}  // namespace sieve

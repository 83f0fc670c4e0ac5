#include "plane_fit.h"

#include <Eigen/Cholesky>
#include <algorithm>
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

double PlaneSums::residual(double a, double b, double c) const {
  if (count <= 0) return 0;
  const double sse = szz - 2 * (a * sz + b * sxz + c * syz) + a * a * count + b * b * sxx + c * c * syy +
                     2 * (a * b * sx + a * c * sy + b * c * sxy);
  return std::sqrt(std::max(0.0, sse) / count);
}

}  // namespace sieve

// Least-squares plane z = a + b x + c y from running sums, for the ground tests that fit the terrain around
// a point (the voxel columns' surface test, the range image's plane seeds).
#pragma once

namespace sieve {

struct PlaneSums {
  double count = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0, szz = 0;

  void add(double x, double y, double z) {
    count += 1;
    sx += x;
    sy += y;
    sz += z;
    sxx += x * x;
    sxy += x * y;
    syy += y * y;
    sxz += x * z;
    syz += y * z;
    szz += z * z;
  }
  // Adds sums taken in coordinates whose origin lies at (dx, dy) in these: their points, moved by (dx, dy).
  void addShifted(const PlaneSums& o, double dx, double dy) {
    count += o.count;
    sx += o.sx + o.count * dx;
    sy += o.sy + o.count * dy;
    sz += o.sz;
    sxx += o.sxx + 2 * dx * o.sx + o.count * dx * dx;
    sxy += o.sxy + dy * o.sx + dx * o.sy + o.count * dx * dy;
    syy += o.syy + 2 * dy * o.sy + o.count * dy * dy;
    sxz += o.sxz + dx * o.sz;
    syz += o.syz + dy * o.sz;
    szz += o.szz;
  }
  // The plane's coefficients through the normal equations; false when they are not finite (too few points or
  // all on a line). Callers keep x and y small (relative to a point near the data) for conditioning.
  bool solve(double& a, double& b, double& c) const;
  // The RMS height of the points above the plane z = a + b x + c y (m).
  double residual(double a, double b, double c) const;
};

}  // namespace sieve

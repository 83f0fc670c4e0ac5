// depth_clustering's criterion (Bogoslavskyi & Stachniss 2016, "Fast range image-based segmentation of sparse
// 3D laser scans for online operation", eq. 1): neighbouring returns at ranges d1 >= d2 whose beams are alpha
// apart belong to one surface when beta = atan2(d2 sin(alpha), d1 - d2 cos(alpha)) exceeds theta. Used by the
// range-image segments and by the scan links of the voxel segments, with the line test below.
#pragma once

#include <algorithm>
#include <cmath>

#include "../core/point_cloud.h"

namespace sieve {

// beta > theta  <=>  d2 sin(alpha) > tan(theta) (d1 - d2 cos(alpha)), without the atan2 (either order of
// ranges).
inline bool depthClusteringJoins(double rangeA, double rangeB, double sinAlpha, double cosAlpha,
                                 double tanTheta) {
  const double d1 = std::max(rangeA, rangeB), d2 = std::min(rangeA, rangeB);
  return d2 * sinAlpha > tanTheta * (d1 - d2 * cosAlpha);
}

// Ours, for surfaces seen at a grazing angle (where beta is small though the surface is continuous): b
// continues the line a -> c when it lies within sqrt(tolerance2) of that line and the spacings a-b and b-c
// are within `ratio` of each other, which is how a plane is sampled along a scan line at a grazing angle. A
// depth step (a person before a wall) breaks the line or the spacing. Symmetric in a and c.
inline bool continuesLine(const Point3f& a, const Point3f& b, const Point3f& c, float tolerance2,
                          float ratio) {
  const float ux = c.x - a.x, uy = c.y - a.y, uz = c.z - a.z, vx = b.x - a.x, vy = b.y - a.y, vz = b.z - a.z;
  const float cx = uy * vz - uz * vy, cy = uz * vx - ux * vz, cz = ux * vy - uy * vx;
  const float length2 = ux * ux + uy * uy + uz * uz;
  if (!(cx * cx + cy * cy + cz * cz <= tolerance2 * length2)) return false;  // |u x v| / |u| = off-line
  const float first = std::sqrt(vx * vx + vy * vy + vz * vz);
  const float wx = c.x - b.x, wy = c.y - b.y, wz = c.z - b.z;
  const float second = std::sqrt(wx * wx + wy * wy + wz * wz);
  return std::max(first, second) <= ratio * std::min(first, second);
}

}  // namespace sieve

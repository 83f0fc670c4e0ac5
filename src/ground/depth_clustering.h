// depth_clustering's criterion (Bogoslavskyi & Stachniss 2016, "Fast range image-based segmentation of sparse
// 3D laser scans for online operation", eq. 1): neighbouring returns at ranges d1 >= d2 whose beams are alpha
// apart belong to one surface when beta = atan2(d2 sin(alpha), d1 - d2 cos(alpha)) exceeds theta. Used by the
// range-image segments and by the ring and scan links of the voxel segments, with the line tests below.
#pragma once

#include <algorithm>
#include <cmath>

#include "../core/point_cloud.h"
#include "../range/range_image.h"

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

// Ring neighbours p and q (q to the right of p) on a surface seen at a grazing angle, which
// depth_clustering's angle refuses (a parked car's side along the street, 5 deg from the beams: returns 0.6 m
// apart 20 m away, beta 5 deg): p's left neighbour, p and q are evenly spaced returns on one line (p
// continues the line left -> q), and so are p, q and q's right neighbour; both must hold, or with eitherSide
// one of them (at the ends of a car's side the other neighbour is off the car). Range noise lies along the
// beams, nearly along such a surface, so the line holds to millimetres. Used by the range-image segments and
// the ring links.
inline bool ringNeighboursOnGrazingLine(const PointCloud& cloud, const RangeImage& image, std::int32_t p,
                                        std::int32_t q, float tolerance2, float ratio, bool eitherSide) {
  const std::int32_t left = image.neighbourOf(p, kLeft), right = image.neighbourOf(q, kRight);
  const Point3f* points = cloud.points.data();
  const bool leftLine = left >= 0 && continuesLine(points[left], points[p], points[q], tolerance2, ratio);
  if (leftLine && eitherSide) return true;
  if (!leftLine && !eitherSide) return false;
  return right >= 0 && continuesLine(points[p], points[q], points[right], tolerance2, ratio);
}

}  // namespace sieve

// depth_clustering's criterion (Bogoslavskyi & Stachniss 2016, "Fast range image-based segmentation of sparse
// 3D laser scans for online operation", eq. 1): neighbouring returns at ranges d1 >= d2 whose beams are alpha
// apart belong to one surface when beta = atan2(d2 sin(alpha), d1 - d2 cos(alpha)) exceeds theta. Used by the
// range-image segments and by the scan links of the voxel segments.
#pragma once

#include <algorithm>

namespace sieve {

// beta > theta  <=>  d2 sin(alpha) > tan(theta) (d1 - d2 cos(alpha)), without the atan2 (either order of
// ranges).
inline bool depthClusteringJoins(double rangeA, double rangeB, double sinAlpha, double cosAlpha,
                                 double tanTheta) {
  const double d1 = std::max(rangeA, rangeB), d2 = std::min(rangeA, rangeB);
  return d2 * sinAlpha > tanTheta * (d1 - d2 * cosAlpha);
}

}  // namespace sieve

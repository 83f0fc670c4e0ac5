// What the segmentation tells about each segment (object): the plain record every stage after it reads.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace sieve {

struct SegmentSummary {
  std::uint32_t id = 0;
  std::size_t points = 0;
  std::array<double, 3> centroid{0, 0, 0};                       // m, relative to the cloud's origin
  std::array<double, 3> eigenvalues{0, 0, 0};                    // of the covariance, descending (m^2)
  std::array<double, 3> boundsMin{0, 0, 0}, boundsMax{0, 0, 0};  // m, relative to the cloud's origin
  double heightAboveGround = 0;  // m, top of the segment above the ground elevation under its centroid
  double groundZ = 0;            // m, that ground elevation (relative to the origin)
};

}  // namespace sieve

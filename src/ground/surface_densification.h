// Airborne ground by progressive densification of a terrain surface (docs/ground.md, "Airborne ground by
// densification"), after Axelsson's progressive TIN densification (Axelsson 2000, "DEM generation from laser
// scanner data using adaptive TIN models", IAPRS 33(B4)) with a robust local plane in place of the TIN facet,
// weighted as Kraus and Pfeifer's robust interpolation weights points above the surface down (Kraus & Pfeifer
// 1998, ISPRS J. 53(4)). For clouds seen from above: the lowest point of each large cell is ground, the
// ground grows by the points close to the plane through the ground around them, and the last surface
// classifies every point within a band that follows the ground's own noise.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "../core/parameters.h"
#include "../core/point_cloud.h"

namespace sieve {

struct DensificationParams {
  // m, densify-seed-cell (0 = off): the lowest point of each cell of this size seeds the ground; larger than
  // the largest object (a building, a crown's gap-free cover)
  double seedCell = 0;
  // m, densify-radius: the local plane fits the ground within this, twice and four times this where fewer
  // than 6 ground points lie within it
  double radius = 3.0;
  double tolerance = 0.2;  // m, densify-tolerance: a point joins within this of the plane through the ground
  double angleDeg = 10;    // deg, densify-angle: ...and within this angle of the nearest ground point
  int passes = 6;          // densify-passes: densification passes at most (each adds the points it accepts)
  // densify-noise-factor: the last surface keeps points within this many times the ground's robust spread
  // about its local planes (its noise and the planes' misfit)...
  double noiseFactor = 2.5;
  double minBand = 0.05;  // m, densify-min-band: ...and never less than this
  // m, densify-slope-allowance: the bands grow by the local slope times this (a return's horizontal
  // uncertainty, its footprint)
  double slopeAllowance = 0.25;
  // Roofs (a building wider than a seed cell seeds its roof): ground points within densify-radius join one
  // patch where they rise no steeper than densify-patch-slope (m/m; a wall is steeper); a patch other than
  // the largest lying more than densify-patch-rise (m; 0 = off) above the plane through the largest is not
  // ground.
  double patchSlope = 2.0;
  double patchRise = 1.5;
};

// Adds the densification's parameters to `list` (its prefix and heading), one per field above.
void listDensificationParameters(ParameterList& list, DensificationParams& params);

struct DensificationStats {
  std::size_t seeds = 0, densifiedPoints = 0, raisedPoints = 0, groundPoints = 0;
  int passes = 0;
  double groundNoise = 0;  // m, the ground's robust spread about its local planes
  double band = 0;         // m, the last surface's band above it (before the slope allowance)
};

// Per point 2 ground, 1 not ground, 7 invalid (non-finite coordinates). Throws UsageError for parameters out
// of range.
DensificationStats densifyGround(const PointCloud& cloud, const DensificationParams& params,
                                 std::vector<std::uint8_t>& classification);

}  // namespace sieve

// PTX, the ASCII export of Leica Cyclone, Riegl RiSCAN and FARO software (README, formats): per scan a header
// of columns, rows, the scanner's position and axes and a 4 x 4 registration matrix written for row vectors
// (translation in the last row), then columns x rows point lines "x y z intensity [r g b]", one column of
// `rows` points after another, "0 0 0" where a cell has no return. A file may hold several scans.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../core/rigid_transform.h"

namespace sieve::io {

struct PtxScan {
  PointCloud cloud;             // in the scanner's own frame, file order, no-return cells as (0, 0, 0)
  RigidTransform registration;  // scanner frame -> registered frame (the header's matrix)
  std::array<double, 3> scannerPosition{0, 0, 0};  // as the header gives it (registered frame)
  std::uint32_t columns = 0, rows = 0;
};

// Throws InputError naming the file and line when a header is malformed, lies about the number of point
// lines, or a matrix is not a rigid motion.
std::vector<PtxScan> readPtxScans(const std::string& path);
// Every scan of the file moved into the registered frame, one cloud (its origin near the data).
PointCloud readPtx(const std::string& path);
// One scan: the cloud's points relative to its origin as the scanner frame, the origin as the matrix's
// translation, one column of size() rows.
void writePtx(const PointCloud& cloud, const std::string& path);

}  // namespace sieve::io

// Helpers shared by the tests: where the real data is, scratch folders, synthetic clouds, comparisons.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/point_cloud.h"
#include "ground/column_ground.h"
#include "sim/lidar_sim.h"

namespace sieve::test {

// ../shared/data beside the project root, or $SIEVE_DATA_DIR. Empty when absent.
std::string dataDir();
// Skips the current test with a message when a real data file is absent.
#define SIEVE_REQUIRE_DATA(relative)                                                       \
  std::string dataFile =                                                                   \
      ::sieve::test::dataDir().empty() ? "" : ::sieve::test::dataDir() + "/" + (relative); \
  if (dataFile.empty() || !std::filesystem::exists(dataFile))                              \
  GTEST_SKIP() << "real data absent: " << (relative)

// A fresh empty folder for this test, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  std::string path(const std::string& name) const { return (root_ / name).string(); }
  const std::filesystem::path& root() const { return root_; }
  // Names of the entries in the folder (to prove no temp/partial file was left).
  std::vector<std::string> entries() const;
  static std::vector<std::string> entriesOf(const std::string& folder);  // sorted names in any folder

 private:
  std::filesystem::path root_;
};

// A deterministic cloud with every core attribute and two extras, some NaN and padding points.
PointCloud makeTestCloud(std::size_t n, unsigned seed, bool withInvalid = true);

void writeBytes(const std::string& path, const std::string& bytes);
std::string readBytes(const std::string& path);

// Compares points (bitwise, NaN == NaN) and the listed attributes exactly.
void expectSamePoints(const PointCloud& a, const PointCloud& b);
void expectSameAttribute(const PointCloud& a, const PointCloud& b, const std::string& name);

// The als preset's column parameters as `sieve segment` takes them (configs/als.toml's [segment] table,
// through the library's configuration call).
ColumnGroundParams airborneColumnParams();
// The same with densification off: [B]'s flat columns with the preset's surface test and slope-following join
// (the tests of those stages).
ColumnGroundParams airborneFlatColumnParams();

// Warps an airborne tile onto a synthetic hillside: a 14 deg plane through the tile's centre plus rolling
// relief (1.5 m amplitude, 90 m x 110 m wavelengths), slopes of about 10-19 deg. Returns the smallest and
// largest slope (deg) over the points.
std::pair<double, double> warpOntoHills(PointCloud& tile);
// Steeper hills of one's own: the same plane's rise `tilt` (m/m) plus relief of `amplitude` m at
// `wavelength` m on x (1.2 times that on y), its phase on x `phase` rad. Returns the largest slope (deg).
double warpOntoSteepHills(PointCloud& tile, double amplitude, double wavelength, double tilt, double phase);

// The second frame (of three at 10 Hz) of a simulated drive through a scene of the given kind, with its
// truth.
// A simulated forest-hills airborne tile (80 m across, 0.5 m terrain cells) of the given seed: the airborne
// tests' simulated tile.
sim::SimulatedScan forestHillsTile(std::uint64_t seed);

sim::SimulatedScan simulateDriveFrame(const SensorModel& sensor, std::uint64_t seed,
                                      const std::string& kind = "urban");

}  // namespace sieve::test

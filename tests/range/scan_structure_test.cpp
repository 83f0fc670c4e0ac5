// Organisation and sensor detection on the real scans, and rejection of clouds with no ring structure.
#include <gtest/gtest.h>

#include <cmath>

#include "io/cloud_io.h"
#include "range/scan_structure.h"
#include "support/test_support.h"

namespace sieve {
namespace {

ScanStructure analyse(const PointCloud& cloud) {
  return analyseScanStructure(cloud, loadAllSensorPresets());
}

TEST(ScanStructure, KittiOrderGives64RingsAndHdl64e) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  PointCloud cloud = io::readCloud(dataFile);
  ScanStructure s = analyse(cloud);
  EXPECT_EQ(s.source, RingSource::KittiOrder);
  EXPECT_EQ(s.rings, 64);
  EXPECT_EQ(s.sensor, "hdl64e");
  EXPECT_NEAR(s.azimuthStepDeg, 0.1795, 0.003);  // data/README: median step 0.1795 deg
  auto rings = kittiOrderRings(cloud, 64);
  ASSERT_EQ(rings.size(), cloud.size());
  EXPECT_EQ(rings.front(), 63);  // top beam first
  EXPECT_EQ(rings.back(), 0);
}

TEST(ScanStructure, NuscenesRingFieldIsHdl32eAt20Hz) {
  SIEVE_REQUIRE_DATA("nuscenes_hdl32e/nuscenes_lidar_top.bin");
  ScanStructure s = analyse(io::readKittiBin(dataFile, "xyzir"));
  EXPECT_EQ(s.source, RingSource::RingField);
  EXPECT_EQ(s.rings, 32);
  EXPECT_EQ(s.columns, 1084);
  EXPECT_NEAR(s.azimuthStepDeg, 0.332, 0.003);
  EXPECT_EQ(s.sensor, "hdl32e");
  EXPECT_GT(s.elevationFit, 0.6);
}

TEST(ScanStructure, ElevationsAloneFindTheHdl32e) {
  SIEVE_REQUIRE_DATA("registration_pair/251370668.pcd");
  ScanStructure s = analyse(io::readCloud(dataFile));
  EXPECT_EQ(s.source, RingSource::Elevation);
  EXPECT_EQ(s.sensor, "hdl32e");
  EXPECT_GT(s.elevationFit, 0.9);
}

TEST(ScanStructure, OrganisedOuster) {
  SIEVE_REQUIRE_DATA("ouster128/000000.pcd");
  ScanStructure s = analyse(io::readCloud(dataFile));
  EXPECT_EQ(s.source, RingSource::Organised);
  EXPECT_EQ(s.rings, 128);
  EXPECT_EQ(s.columns, 1875);
  EXPECT_EQ(s.sensor, "ouster128");
}

TEST(ScanStructure, AirborneAndRandomCloudsHaveNoRings) {
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  ScanStructure s = analyse(io::readCloud(dataFile));
  EXPECT_EQ(s.source, RingSource::None);
  EXPECT_TRUE(s.sensor.empty());
  PointCloud random = test::makeTestCloud(20000, 3, false);
  random.ring.clear();  // no ring field: only the elevations could tell
  EXPECT_TRUE(analyse(random).sensor.empty());
  EXPECT_LT(elevationFit(random, loadSensorPreset("hdl32e")), 0.2);
}

// Issue 20: 1,000 copies of one point, and a 10 cm slice of a tree stem, fit one beam perfectly; neither is
// a scan of any preset (they reported "hdl32e (beam fit 1.00)" and 0.81). Real scans keep their preset and
// cover its beams.
TEST(ScanStructure, DetectionNeedsDistinctPointsOnManyBeams) {
  PointCloud same;
  same.points.assign(1000, Point3f{10.0f, 0.0f, -1.0f});
  EXPECT_TRUE(analyse(same).sensor.empty());
  PointCloud stem;
  for (int i = 0; i < 2000; ++i) {
    const double a = i * 0.155;
    stem.points.push_back(
        {float(10 + 0.15 * std::cos(a)), float(0.15 * std::sin(a)), float(-1.0 + 0.1 * (i % 97) / 97.0)});
  }
  EXPECT_TRUE(analyse(stem).sensor.empty());
  const ScanStructure scan =
      analyse(io::readCloud(std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl64e_urban/scans/000000.bin"));
  EXPECT_EQ(scan.sensor, "hdl64e");
  EXPECT_EQ(scan.presetRings, 64);
  EXPECT_GE(scan.ringsCovered, 60);
}

}  // namespace
}  // namespace sieve

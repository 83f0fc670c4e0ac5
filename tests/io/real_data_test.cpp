// The readers on the real files of ../shared/data (skipped when absent): counts and fields as documented in
// data/README.md, and lossless conversion of each.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/classes.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "support/test_support.h"

namespace sieve::io {
namespace {

std::vector<std::string> attributeNames(const PointCloud& cloud) {
  std::vector<std::string> names;
  for (const auto& f : listAttributes(cloud)) names.push_back(f.name);
  return names;
}

TEST(RealData, KittiFrameAndLabels) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 124668u);
  EXPECT_EQ(attributeNames(cloud), std::vector<std::string>{"intensity"});
  auto labels = readSemanticKittiLabels(test::dataDir() + "/kitti00/000000.label", (long long)cloud.size());
  applySemanticKittiLabels(cloud, labels);
  std::size_t ground =
      std::count(cloud.classification.begin(), cloud.classification.end(), code(PointClass::Ground));
  EXPECT_GT(ground, 50000u);  // roughly half of a KITTI frame is road, sidewalk and terrain
  EXPECT_LT(ground, 80000u);
}

// Issue 20: the sweep's 693,760 bytes divide by 16 too; read as KITTI it gave 43,360 points with intensities
// as coordinates. bin-layout auto tells them apart from the data.
TEST(RealData, NuscenesSweepIsToldApartFromKitti) {
  SIEVE_REQUIRE_DATA("nuscenes_hdl32e/nuscenes_lidar_top.bin");
  EXPECT_EQ(detectBinLayout(test::readBytes(dataFile), dataFile), "xyzir");
  EXPECT_EQ(readCloud(dataFile).size(), 34688u);
}

TEST(RealData, KittiFrameCutToBothLayoutsStaysKitti) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  // 124,665 points of 16 bytes: a multiple of 80, so 5-float points fit the size as well.
  const std::string bytes = test::readBytes(dataFile).substr(0, 124665 * 16);
  EXPECT_EQ(detectBinLayout(bytes, dataFile), "xyzi");
}

TEST(RealData, NuscenesSweepWithRing) {
  SIEVE_REQUIRE_DATA("nuscenes_hdl32e/nuscenes_lidar_top.bin");
  PointCloud cloud = readKittiBin(dataFile, "xyzir");
  EXPECT_EQ(cloud.size(), 34688u);
  ASSERT_EQ(cloud.ring.size(), cloud.size());
  EXPECT_EQ(*std::max_element(cloud.ring.begin(), cloud.ring.end()), 31);
  // Firing order: rings interleaved 0..31.
  for (std::uint16_t k = 0; k < 32; ++k) EXPECT_EQ(cloud.ring[k], k);
}

TEST(RealData, RegistrationPairPcdBinaryWithPadding) {
  SIEVE_REQUIRE_DATA("registration_pair/251370668.pcd");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 69088u);
  PointCounts counts = countPoints(cloud);
  EXPECT_NEAR(double(counts.padding) / double(counts.total), 0.08, 0.02);  // ~8 % padding per data/README.md
  PoseSequence relative = readPoses(test::dataDir() + "/registration_pair/relative.txt");
  ASSERT_EQ(relative.poses.size(), 1u);
  EXPECT_NEAR(relative.poses[0](0, 3), 0.485657, 1e-9);
}

TEST(RealData, OusterOrganisedBinaryCompressed) {
  SIEVE_REQUIRE_DATA("ouster128/000000.pcd");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 240000u);
  EXPECT_TRUE(cloud.isOrganised());
  EXPECT_EQ(cloud.width, 1875u);
  EXPECT_EQ(cloud.height, 128u);
  EXPECT_EQ(attributeNames(cloud), (std::vector<std::string>{"intensity", "ring", "timestamp", "azimuth"}));
  EXPECT_EQ(cloud.findExtra("timestamp")->type, ScalarType::Float64);
  // Converting through every writer keeps all of it.
  test::ScratchDir dir;
  for (const char* ext : {".pcd", ".ply"}) {
    writeCloud(cloud, dir.path(std::string("o") + ext));
    PointCloud back = readCloud(dir.path(std::string("o") + ext));
    test::expectSamePoints(cloud, back);
    for (const auto& name : attributeNames(cloud)) test::expectSameAttribute(cloud, back, name);
    EXPECT_TRUE(back.isOrganised());
  }
  WriteOptions compressed;
  compressed.pcdEncoding = "binary_compressed";
  writeCloud(cloud, dir.path("c.pcd"), compressed);
  test::expectSamePoints(cloud, readCloud(dir.path("c.pcd")));
}

TEST(RealData, Vlp16ReferenceFields) {
  SIEVE_REQUIRE_DATA("velodyne_vlp16/reference_1673400472138016708.pcd");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 14831u);
  // "channel" is the elevation-sorted ring.
  ASSERT_FALSE(cloud.ring.empty());
  EXPECT_EQ(*std::max_element(cloud.ring.begin(), cloud.ring.end()), 15);
  EXPECT_NE(cloud.findExtra("time_stamp"), nullptr);
}

TEST(RealData, AirborneLasWithClassesAndCrs) {
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 81590u);
  EXPECT_EQ(std::count(cloud.classification.begin(), cloud.classification.end(), 2), 7389);
  EXPECT_EQ(cloud.metadata.lasPointFormat, 1);
  EXPECT_GE(cloud.metadata.vlrs.size(), 1u);
  EXPECT_NE(cloud.origin[1], 0.0);  // UTM northing needs the double origin
  // LAS -> LAS (1.4 format 6) and back to 1.2 format 1: the integer coordinates are identical.
  test::ScratchDir dir;
  writeCloud(cloud, dir.path("a.las"));
  PointCloud a = readCloud(dir.path("a.las"));
  WriteOptions legacy;
  legacy.lasPointFormat = 1;
  writeCloud(a, dir.path("b.las"), legacy);
  PointCloud b = readCloud(dir.path("b.las"));
  ASSERT_EQ(b.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int axis = 0; axis < 3; ++axis) {
      auto world = [&](const PointCloud& c) {
        const Point3f& p = c.points[i];
        return c.origin[axis] + double(axis == 0 ? p.x : axis == 1 ? p.y : p.z);
      };
      ASSERT_EQ(std::llround(world(cloud) / 0.01), std::llround(world(b) / 0.01)) << "point " << i;
    }
  }
  for (const char* name :
       {"intensity", "return", "classification", "number_of_returns", "gps_time", "scan_angle"})
    test::expectSameAttribute(cloud, b, name);
  // The coordinate reference records travel with the points.
  ASSERT_EQ(b.metadata.vlrs.size(), cloud.metadata.vlrs.size());
  EXPECT_EQ(b.metadata.vlrs[0].data, cloud.metadata.vlrs[0].data);
  // Identical bytes when the same cloud is written twice.
  writeCloud(b, dir.path("c.las"), legacy);
  EXPECT_EQ(test::readBytes(dir.path("b.las")), test::readBytes(dir.path("c.las")));
}

TEST(RealData, TerrestrialLas) {
  SIEVE_REQUIRE_DATA("tls/pine_plot.las");
  PointCloud cloud = readCloud(dataFile);
  EXPECT_EQ(cloud.size(), 114024u);
  EXPECT_EQ(cloud.metadata.lasPointFormat, 0);
  EXPECT_DOUBLE_EQ(cloud.metadata.scale[0], 0.0001);
}

TEST(RealData, ObjectBins) {
  SIEVE_REQUIRE_DATA("objects/0_Pedestrian_0.bin");
  EXPECT_EQ(readCloud(dataFile).size(), 377u);
  PointCloud car = readKittiBin(test::dataDir() + "/objects/0_Car_0.bin", "xyzie");
  EXPECT_EQ(car.size(), 303u);
  EXPECT_NE(car.findExtra("elongation"), nullptr);
}

}  // namespace
}  // namespace sieve::io

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/errors.h"
#include "io/cloud_io.h"
#include "io/ptx.h"
#include "io/scan_source.h"
#include "support/test_support.h"

namespace sieve {
namespace {

// Two scans as Cyclone writes them: columns x rows points column after column, a no-return cell as 0 0 0,
// the registration matrix for row vectors (translation in the last row).
std::string twoScanPtx() {
  return "2\n2\n10 20 1.5\n1 0 0\n0 1 0\n0 0 1\n"
         "0 1 0 0\n-1 0 0 0\n0 0 1 0\n10 20 1.5 1\n"  // 90 deg about z, then (10, 20, 1.5)
         "1 0 0 0.5 200 100 50\n0 0 0 0 0 0 0\n2 0 0 0.25 10 20 30\n0 3 0 1 255 255 255\n"
         "1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
         "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n"
         "5 6 7 0.1 1 2 3\n";
}

TEST(Ptx, ReadsScansWithTheirRegistrationMatrices) {
  test::ScratchDir dir;
  const std::string path = dir.path("survey.ptx");
  test::writeBytes(path, twoScanPtx());
  const auto scans = io::readPtxScans(path);
  ASSERT_EQ(scans.size(), 2u);
  EXPECT_EQ(scans[0].columns, 2u);
  EXPECT_EQ(scans[0].rows, 2u);
  ASSERT_EQ(scans[0].cloud.size(), 4u);
  EXPECT_TRUE(isPaddingPoint(scans[0].cloud.points[1]));  // no return
  EXPECT_FLOAT_EQ(scans[0].cloud.intensity[2], 0.25f);
  ASSERT_NE(scans[0].cloud.findExtra("red"), nullptr);
  EXPECT_EQ(scans[0].cloud.findExtra("green")->values[0], 100.0);
  // Row-vector matrix: (1, 0, 0) * M = (0, 1, 0) + t.
  const Eigen::Vector3d moved = scans[0].registration * Eigen::Vector3d(1, 0, 0);
  EXPECT_NEAR(moved.x(), 10.0, 1e-12);
  EXPECT_NEAR(moved.y(), 21.0, 1e-12);
  EXPECT_NEAR(moved.z(), 1.5, 1e-12);
  // readCloud: every scan in the registered frame, no-return cells kept in place as padding.
  const PointCloud all = io::readCloud(path);
  ASSERT_EQ(all.size(), 5u);
  EXPECT_NEAR(all.origin[0] + all.points[0].x, 10.0, 1e-5);
  EXPECT_NEAR(all.origin[1] + all.points[0].y, 21.0, 1e-5);
  EXPECT_TRUE(isPaddingPoint(all.points[1]));
  EXPECT_NEAR(all.origin[0] + all.points[4].x, 5.0, 1e-5);
  // A scan source hands out each scan in its scanner frame with the matrix as its pose.
  io::ScanSource source({path}, {});
  io::ScanItem item;
  ASSERT_TRUE(source.next(item));
  ASSERT_TRUE(item.givenPose.has_value());
  EXPECT_EQ(item.name, "survey_000000");
  EXPECT_FLOAT_EQ(item.cloud.points[0].x, 1.0f);
  ASSERT_TRUE(source.next(item));
  EXPECT_EQ(item.name, "survey_000001");
  EXPECT_FALSE(source.next(item));
}

TEST(Ptx, WritesWhatItReadsBack) {
  test::ScratchDir dir;
  PointCloud cloud;
  cloud.origin = {500000, 5000000, 100};
  cloud.points = {{0.5f, -0.25f, 1.0f}, {0, 0, 0}, {3.0f, 4.0f, -2.0f}};
  cloud.intensity = {0.5f, 0, 1.0f};
  io::writeCloud(cloud, dir.path("one.ptx"));
  const PointCloud back = io::readCloud(dir.path("one.ptx"));
  ASSERT_EQ(back.size(), 3u);
  for (std::size_t i = 0; i < 3; ++i) {
    if (i == 1) {
      EXPECT_TRUE(isPaddingPoint(back.points[i]));
      continue;
    }
    EXPECT_NEAR(back.origin[0] + back.points[i].x, cloud.origin[0] + cloud.points[i].x, 1e-4);
    EXPECT_NEAR(back.origin[1] + back.points[i].y, cloud.origin[1] + cloud.points[i].y, 1e-4);
    EXPECT_NEAR(back.origin[2] + back.points[i].z, cloud.origin[2] + cloud.points[i].z, 1e-4);
  }
  EXPECT_EQ(back.intensity, cloud.intensity);
}

TEST(Ptx, RefusesHeadersThatLie) {
  test::ScratchDir dir;
  const std::string header = "3\n1000\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  auto refuse = [&](const std::string& text, const std::string& says) {
    test::writeBytes(dir.path("bad.ptx"), text);
    try {
      io::readPtxScans(dir.path("bad.ptx"));
      ADD_FAILURE() << "accepted: " << says;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("bad.ptx"), std::string::npos) << e.what();
    }
  };
  refuse(header + "1 2 3 0.5\n", "cannot hold them");  // 3000 claimed
  refuse(
      "2\n2\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 2 3 0\n"  //
      "1 2 3 0\n1 2 3 0\n",
      "the file ends after 3");
  refuse("2\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n2 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 2 3 0\n1 2 3 0\n",
         "not a rigid motion");
  refuse("2.5\n1\n", "whole number");
  refuse("1\n1\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n1 2\n", "x y z intensity");
  refuse("", "holds no PTX scan");
}

}  // namespace
}  // namespace sieve

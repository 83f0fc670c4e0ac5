// Format details beyond plain round trips: PLY elements and lists, XYZ headers and column mapping, poses.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstring>

#include "core/errors.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "support/test_support.h"

namespace sieve::io {
namespace {

TEST(Ply, SkipsFacesAndListsAndReadsBigEndian) {
  test::ScratchDir dir;
  std::string header =
      "ply\nformat binary_big_endian 1.0\ncomment made by hand\nelement vertex 2\nproperty double "
      "x\nproperty double y\n"
      "property double z\nproperty list uchar int vertex_indices\nproperty uchar classification\nelement "
      "face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  std::string body;
  auto putDouble = [&](double v) {
    unsigned char b[8];
    std::memcpy(b, &v, 8);
    for (int k = 7; k >= 0; --k) body.push_back(char(b[k]));
  };
  auto putInt = [&](std::int32_t v) {
    unsigned char b[4];
    std::memcpy(b, &v, 4);
    for (int k = 3; k >= 0; --k) body.push_back(char(b[k]));
  };
  for (int i = 0; i < 2; ++i) {
    putDouble(500000.25 + i);
    putDouble(5000000.5);
    putDouble(12.0 + i);
    body.push_back(char(2));  // list of 2 ints
    putInt(7);
    putInt(8);
    body.push_back(char(i == 0 ? 2 : 6));
  }
  body.push_back(char(3));
  putInt(0);
  putInt(1);
  putInt(0);
  test::writeBytes(dir.path("a.ply"), header + body);
  PointCloud cloud = readCloud(dir.path("a.ply"));
  ASSERT_EQ(cloud.size(), 2u);
  EXPECT_EQ(cloud.classification, (std::vector<std::uint8_t>{2, 6}));
  EXPECT_NEAR(cloud.origin[0] + cloud.points[1].x, 500001.25, 1e-6);
  EXPECT_NEAR(cloud.origin[1] + cloud.points[0].y, 5000000.5, 1e-6);
  EXPECT_NEAR(cloud.origin[2] + cloud.points[1].z, 13.0, 1e-6);
}

TEST(Ply, OutputContractHeader) {
  test::ScratchDir dir;
  PointCloud cloud;
  cloud.points = {{1, 2, 3}};
  cloud.intensity = {5};
  cloud.classification = {2};
  cloud.segment = {0};
  cloud.origin = {10, 20, 0};
  writeCloud(cloud, dir.path("g.ply"));
  std::string text = test::readBytes(dir.path("g.ply"));
  std::string header = text.substr(0, text.find("end_header"));
  EXPECT_NE(header.find("format binary_little_endian 1.0"), std::string::npos);
  EXPECT_NE(header.find("comment origin 10 20 0"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\nproperty float intensity\n"
                        "property uchar classification\nproperty uint segment\n"),
            std::string::npos)
      << header;
  EXPECT_EQ(text.size(), text.find("end_header") + 11 + 12 + 4 + 1 + 4);
}

TEST(Xyz, HeaderNamesDelimitersAndColumnMapping) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("a.csv"), "X,Y,Z,Intensity,Classification\n1.5,2.5,3.5,10,2\n4,5,6,20,6\n");
  PointCloud a = readCloud(dir.path("a.csv"));
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a.intensity, (std::vector<float>{10, 20}));
  EXPECT_EQ(a.classification, (std::vector<std::uint8_t>{2, 6}));
  test::writeBytes(dir.path("b.txt"), "// some scanner export\n7 1 2 3\n8 4 5 6\n");
  ReadOptions options;
  options.xyzColumns = {"segment", "x", "y", "z"};
  PointCloud b = readCloud(dir.path("b.txt"), options);
  EXPECT_EQ(b.segment, (std::vector<std::uint32_t>{7, 8}));
  EXPECT_EQ(b.points[1].z, 6.0f);
  options.xyzColumns = {"skip", "x", "y", "z"};
  EXPECT_TRUE(readCloud(dir.path("b.txt"), options).segment.empty());
  options.xyzColumns = {"x", "y"};
  EXPECT_THROW(readCloud(dir.path("b.txt"), options), InputError);
  test::writeBytes(dir.path("c.xyz"), "1;2;3\n4;5;6\n");
  EXPECT_EQ(readCloud(dir.path("c.xyz")).size(), 2u);
}

TEST(Xyz, UtmCoordinatesRoundTripAtTheFilesPrecision) {
  test::ScratchDir dir;
  const std::string text =
      "# x y z\n684766.39 5018007.25 0.00\n684993.29 5017773.08 29.97\n684880.01 5017890.12 15.55\n";
  test::writeBytes(dir.path("utm.xyz"), text);
  PointCloud cloud = readCloud(dir.path("utm.xyz"));
  EXPECT_EQ(cloud.metadata.asciiDecimals, 2);
  writeCloud(cloud, dir.path("back.xyz"));
  EXPECT_EQ(test::readBytes(dir.path("back.xyz")), text);
}

TEST(Poses, KittiTumAndMatrixRoundTrip) {
  test::ScratchDir dir;
  PoseSequence seq;
  for (int k = 0; k < 5; ++k) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.1 * k, Eigen::Vector3d(0.2, 0.3, 1).normalized()).toRotationMatrix();
    m.topRightCorner<3, 1>() = Eigen::Vector3d(1.5 * k, -0.25 * k, 0.01 * k);
    seq.poses.push_back(m);
    seq.timestamps.push_back(1000.0 + 0.1 * k);
  }
  for (PoseFormat format : {PoseFormat::Kitti, PoseFormat::Tum}) {
    writePoses(dir.path("p.txt"), seq, format);
    PoseFormat detected;
    PoseSequence back = readPoses(dir.path("p.txt"), &detected);
    EXPECT_EQ(detected, format);
    ASSERT_EQ(back.poses.size(), 5u);
    for (int k = 0; k < 5; ++k) EXPECT_LT((back.poses[k] - seq.poses[k]).cwiseAbs().maxCoeff(), 1e-8);
    if (format == PoseFormat::Tum) {
      EXPECT_NEAR(back.timestamps[3], 1000.3, 1e-9);
    }
  }
  PoseSequence one;
  one.poses.push_back(seq.poses[2]);
  writePoses(dir.path("m.txt"), one, PoseFormat::Matrix4x4);
  PoseFormat detected;
  EXPECT_EQ(readPoses(dir.path("m.txt"), &detected).poses.size(), 1u);
  EXPECT_EQ(detected, PoseFormat::Matrix4x4);
}

TEST(Poses, MalformedFilesAreErrors) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("a.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0 0 1 0\n");
  EXPECT_THROW(readPoses(dir.path("a.txt")), InputError);
  test::writeBytes(dir.path("b.txt"), "2 0 0 0 0 1 0 0 0 0 1 0\n");  // not a rotation
  EXPECT_THROW(readPoses(dir.path("b.txt")), InputError);
  test::writeBytes(dir.path("c.txt"), "0 1 2 3 0 0 0 2\n");  // quaternion of norm 2
  EXPECT_THROW(readPoses(dir.path("c.txt")), InputError);
  test::writeBytes(dir.path("d.txt"), "1 0 0 nan 0 1 0 0 0 0 1 0\n");
  EXPECT_THROW(readPoses(dir.path("d.txt")), InputError);
}

}  // namespace
}  // namespace sieve::io

namespace sieve::io {
namespace {

// bin-layout auto on clouds whose size fits both 4 and 5 floats per point (a multiple of 80 bytes).
TEST(BinLayout, AutoTellsFourFromFiveFloatsByTheData) {
  test::ScratchDir dir;
  PointCloud cloud = test::makeTestCloud(4000, 5, false);  // 4000 x 16 and 4000 x 20: both multiples of 80
  WriteOptions four, fiveRing, fiveElongation;
  four.binLayout = "xyzi";
  fiveRing.binLayout = "xyzir";
  writeCloud(cloud, dir.path("four.bin"), four);
  writeCloud(cloud, dir.path("ring.bin"), fiveRing);
  cloud.extras.push_back({"elongation", ScalarType::Float32, std::vector<double>(cloud.size(), 0.37)});
  fiveElongation.binLayout = "xyzie";
  writeCloud(cloud, dir.path("elongation.pcd.bin"), fiveElongation);  // .pcd.bin names count as .bin
  EXPECT_EQ(readCloud(dir.path("four.bin")).size(), 4000u);
  EXPECT_TRUE(readCloud(dir.path("four.bin")).ring.empty());
  const PointCloud ring = readCloud(dir.path("ring.bin"));
  ASSERT_EQ(ring.size(), 4000u);
  EXPECT_EQ(ring.ring, cloud.ring);
  const PointCloud elongation = readCloud(dir.path("elongation.pcd.bin"));
  ASSERT_EQ(elongation.size(), 4000u);
  EXPECT_NE(elongation.findExtra("elongation"), nullptr);
  // Too few points to tell: refused with the suggestion, not read one way.
  test::writeBytes(dir.path("tiny.bin"), test::readBytes(dir.path("four.bin")).substr(0, 80));
  try {
    readCloud(dir.path("tiny.bin"));
    ADD_FAILURE() << "tiny.bin read";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--bin-layout"), std::string::npos) << e.what();
  }
  // An explicit layout is obeyed.
  ReadOptions forced;
  forced.binLayout = "xyzi";
  EXPECT_EQ(readCloud(dir.path("tiny.bin"), forced).size(), 5u);
  EXPECT_EQ(readCloud(dir.path("ring.bin"), forced).size(), 5000u);
}

}  // namespace
}  // namespace sieve::io

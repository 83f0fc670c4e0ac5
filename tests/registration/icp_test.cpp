#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "core/angles.h"
#include "core/config.h"
#include "core/rigid_transform.h"
#include "ground/scan_segmenter.h"
#include "registration/icp.h"
#include "registration/local_map.h"
#include "registration/scan_registration.h"
#include "registration/surface_points.h"
#include "support/test_support.h"

namespace sieve {
namespace {

RigidTransform motion(double x, double y, double z, double yawDeg, double pitchDeg = 0, double rollDeg = 0) {
  RigidTransform t;
  t.rotation = (Eigen::AngleAxisd(yawDeg * kDegToRad, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitchDeg * kDegToRad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(rollDeg * kDegToRad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  t.translation = Eigen::Vector3d(x, y, z);
  return t;
}

TEST(RigidTransform, ExpInvertsLogAndScalesAlongTheScrew) {
  const RigidTransform t = motion(1.2, -0.4, 0.3, 25, -4, 7);
  const RigidTransform back = RigidTransform::exp(t.log());
  EXPECT_LT((back.matrix() - t.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  const RigidTransform half = t.scaled(0.5);
  EXPECT_LT(((half * half).matrix() - t.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(t.angleRad(), t.log().tail<3>().norm(), 1e-12);
  EXPECT_LT(((t * t.inverse()).matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(RigidTransform, MovesACloudKeepingItsDoubleOrigin) {
  // A UTM-sized cloud: float alone would be 0.5 m coarse at y = 5e6; relative to a near origin it stays exact.
  PointCloud cloud;
  cloud.origin = {500000, 5000000, 100};
  cloud.points = {{0.25f, -0.5f, 1.0f}, {0, 0, 0}, {NAN, 0, 0}};
  const RigidTransform t = motion(10, 20, 0.5, 90);
  const std::array<double, 3> target{-4999990, 500020, 100};  // where the moved points are
  const PointCloud moved = transformedCloud(cloud, t, target);
  const Eigen::Vector3d expected = t * Eigen::Vector3d(500000.25, 4999999.5, 101.0);
  EXPECT_NEAR(moved.origin[0] + moved.points[0].x, expected.x(), 1e-6);
  EXPECT_NEAR(moved.origin[1] + moved.points[0].y, expected.y(), 1e-6);
  EXPECT_NEAR(moved.origin[2] + moved.points[0].z, expected.z(), 1e-6);
  EXPECT_TRUE(isPaddingPoint(moved.points[1]));  // invalid points stay as they are
  EXPECT_TRUE(std::isnan(moved.points[2].x));
}

// One simulated HDL-32E scan as the map, the same scan moved as the source: each metric recovers the motion.
class IcpMetrics : public ::testing::TestWithParam<IcpMetric> {};

TEST_P(IcpMetrics, RecoverAKnownMotionOfAScan) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  const auto scan = test::simulateDriveFrame(sensor, 7, "urban");
  std::vector<std::uint32_t> all(scan.cloud.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::uint32_t(i);
  std::vector<std::uint32_t> kept;
  thinToVoxels(scan.cloud.points, all, 0.4, kept);
  std::vector<Point3f> chosen;
  for (auto i : kept) chosen.push_back(scan.cloud.points[i]);
  std::vector<SurfacePoint> surfaces;
  estimateSurfaces(chosen, SurfaceParams{}, surfaces);
  LocalMap map;
  map.add(surfaces, RigidTransform{});
  const RigidTransform truth = motion(0.35, -0.2, 0.05, 2.0, 0.5, -0.3);
  IcpParams params;
  params.metric = GetParam();
  params.maxDistance = 1.0;
  params.kernelScale = 0.3;
  // The source is the map's points seen from the moved sensor: registering them from the identity must
  // give the motion back.
  std::vector<SurfacePoint> source = surfaces;
  const RigidTransform inverse = truth.inverse();
  for (auto& s : source) {
    const Eigen::Vector3d p = inverse * Eigen::Vector3d(s.position.x, s.position.y, s.position.z);
    s.position = {float(p.x()), float(p.y()), float(p.z())};
  }
  estimateSurfaces(std::vector<Point3f>([&] {
                     std::vector<Point3f> v;
                     for (auto& s : source) v.push_back(s.position);
                     return v;
                   }()),
                   SurfaceParams{}, source);
  const IcpResult r = alignToMap(source, map, RigidTransform{}, params);
  EXPECT_TRUE(r.converged) << icpMetricName(GetParam()) << " " << r.iterations;
  const RigidTransform error = truth.inverse() * r.transform;
  EXPECT_LT(error.distance(), 0.002) << icpMetricName(GetParam());
  EXPECT_LT(error.angleRad() * kRadToDeg, 0.01) << icpMetricName(GetParam());
}

INSTANTIATE_TEST_SUITE_P(AllMetrics, IcpMetrics,
                         ::testing::Values(IcpMetric::PointToPoint, IcpMetric::PointToPlane, IcpMetric::Gicp));

}  // namespace
}  // namespace sieve

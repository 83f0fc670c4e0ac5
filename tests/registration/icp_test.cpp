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
#include "voxel/voxel_hash.h"

#include <algorithm>
#include <map>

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
  // A UTM-sized cloud: float alone would be 0.5 m coarse at y = 5e6; relative to a near origin it stays
  // exact.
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
                         ::testing::Values(IcpMetric::PointToPoint, IcpMetric::PointToPlane, IcpMetric::Gicp),
                         [](const ::testing::TestParamInfo<IcpMetric>& metric) {
                           std::string name = icpMetricName(metric.param);
                           std::replace(name.begin(), name.end(), '-', '_');
                           return name;
                         });

TEST(VoxelHash, AgreesWithAMapThroughInsertsAndErases) {
  VoxelHash hash;
  std::map<std::uint64_t, std::uint32_t> reference;
  std::uint64_t state = 12345;
  auto next = [&] { return state = state * 6364136223846793005ULL + 1442695040888963407ULL; };
  for (int step = 0; step < 20000; ++step) {
    const std::uint64_t r = next();
    const std::uint64_t key = packVoxelKey(std::int64_t(r % 41) - 20, std::int64_t((r >> 8) % 41) - 20,
                                           std::int64_t((r >> 16) % 9) - 4);
    if ((r >> 32) % 3 == 0) {
      hash.erase(key);
      reference.erase(key);
    } else {
      const std::uint32_t value = std::uint32_t(step);
      const std::uint32_t stored = hash.insert(key, value);
      const auto [it, fresh] = reference.emplace(key, value);
      EXPECT_EQ(stored, it->second);
      (void)fresh;
    }
  }
  EXPECT_EQ(hash.size(), reference.size());
  for (const auto& [key, value] : reference) EXPECT_EQ(hash.find(key), value);
  std::size_t seen = 0;
  hash.forEach([&](std::uint64_t key, std::uint32_t value) {
    ++seen;
    EXPECT_EQ(reference.at(key), value);
  });
  EXPECT_EQ(seen, reference.size());
  EXPECT_EQ(hash.find(packVoxelKey(1000, 1000, 1000)), VoxelHash::kAbsent);
}

TEST(LocalMap, NearestMatchesBruteForceAtEveryReach) {
  std::vector<SurfacePoint> points;
  std::uint64_t state = 99;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return double(state >> 11) / double(1ULL << 53);
  };
  for (int i = 0; i < 3000; ++i) {
    SurfacePoint s;
    s.position = {float(uniform() * 20 - 10), float(uniform() * 20 - 10), float(uniform() * 4 - 2)};
    points.push_back(s);
  }
  LocalMap map(LocalMapParams{1.0, 255, 0.0, 1e9});
  map.add(points, RigidTransform{});
  ASSERT_EQ(map.size(), points.size());
  for (double reach : {0.3, 0.5, 0.9, 1.7, 3.0})
    for (int q = 0; q < 300; ++q) {
      const Eigen::Vector3f query(float(uniform() * 22 - 11), float(uniform() * 22 - 11),
                                  float(uniform() * 5 - 2.5));
      const float r2 = float(reach * reach);
      const SurfacePoint* best = nullptr;
      float bestDistance = r2;
      for (const auto& p : points) {
        const float d = (Eigen::Vector3f(p.position.x, p.position.y, p.position.z) - query).squaredNorm();
        if (d < bestDistance) bestDistance = d, best = &p;
      }
      const SurfacePoint* found = map.nearest(query, r2);
      ASSERT_EQ(found == nullptr, best == nullptr) << reach;
      if (best) {
        EXPECT_FLOAT_EQ(found->position.x, best->position.x);
        EXPECT_FLOAT_EQ(found->position.y, best->position.y);
      }
    }
  // Dropped beyond the radius from a position.
  LocalMap bounded(LocalMapParams{1.0, 255, 0.0, 5.0});
  bounded.add(points, RigidTransform{});
  bounded.removeFarFrom(Eigen::Vector3d(8, 8, 0));
  EXPECT_LT(bounded.size(), points.size() / 4);
  EXPECT_EQ(bounded.nearest(Eigen::Vector3f(-9, -9, 0), 1.0f), nullptr);
}

// A wall and the ground swept by a sensor moving at 10 m/s during a 0.1 s scan: deskewing with the scan's
// motion puts every point back where the sensor at the scan's start sees it.
TEST(Deskew, UndoesAConstantMotionDuringTheScan) {
  const RigidTransform perScan = motion(1.0, 0.05, 0.0, 3.0);  // per scan (0.1 s)
  std::vector<Point3f> truth, measured;
  std::vector<double> time;
  for (int k = 0; k < 2000; ++k) {
    const double t = 0.1 * k / 2000;
    const Eigen::Vector3d world(5 + 0.01 * k, k % 2 ? 8.0 : -3.0, (k % 7) * 0.3 - 1.5);
    // The point in the sensor frame at its own time t: sensor pose exp(t / 0.1 * log(motion)).
    const Eigen::Vector3d seen = perScan.scaled(t / 0.1).inverse() * world;
    truth.push_back({float(world.x()), float(world.y()), float(world.z())});
    measured.push_back({float(seen.x()), float(seen.y()), float(seen.z())});
    time.push_back(t);
  }
  std::vector<Point3f> deskewed;
  deskewPoints(measured, time, perScan, 0.1, deskewed);
  double worst = 0;
  for (std::size_t i = 0; i < truth.size(); ++i)
    worst = std::max(worst, double(std::hypot(deskewed[i].x - truth[i].x, deskewed[i].y - truth[i].y,
                                              deskewed[i].z - truth[i].z)));
  EXPECT_LT(worst, 0.001);  // the 4096-step table: within 1/8192 of the 1 m motion
  // Without times nothing moves.
  deskewPoints(measured, {}, perScan, 0.1, deskewed);
  EXPECT_EQ(deskewed[100].x, measured[100].x);
}

TEST(RegistrationPoints, LargeSegmentsAndThinnedGround) {
  // Two segments: one 10 m long (large), one 1 m (small); ground over 20 x 20 m; a noise point.
  std::vector<Point3f> points;
  std::vector<std::uint8_t> classes;
  std::vector<std::uint32_t> segment;
  for (int i = 0; i < 200; ++i)
    points.push_back({float(i * 0.05), 5, 1}), classes.push_back(1), segment.push_back(1);
  for (int i = 0; i < 20; ++i)
    points.push_back({float(i * 0.05), -5, 1}), classes.push_back(1), segment.push_back(2);
  for (int x = 0; x < 100; ++x)
    for (int y = 0; y < 100; ++y)
      points.push_back({float(x * 0.2 - 10), float(y * 0.2 - 10), -1.7f}), classes.push_back(2),
          segment.push_back(0);
  points.push_back({0, 0, 0.5f}), classes.push_back(7), segment.push_back(0);
  std::vector<SegmentSummary> segments(2);
  segments[0].id = 1, segments[0].eigenvalues = {8.3, 0, 0};  // sqrt = 2.9 m > 2 m
  segments[1].id = 2, segments[1].eigenvalues = {0.08, 0, 0};
  RegistrationParams params;
  params.voxel = 0.5;
  params.groundSpacing = 1.0;
  std::vector<std::uint32_t> selected;
  selectRegistrationPoints(points, classes, segment, segments, params, false, selected);
  std::size_t large = 0, small = 0, ground = 0, noise = 0;
  for (auto i : selected) {
    large += segment[i] == 1, small += segment[i] == 2, ground += classes[i] == 2, noise += classes[i] == 7;
  }
  EXPECT_EQ(large, 20u);    // 10 m at one point per 0.5 m voxel
  EXPECT_EQ(small, 0u);     // not a large segment
  EXPECT_EQ(ground, 400u);  // 20 x 20 m at one per 1 m cell
  EXPECT_EQ(noise, 0u);
  selectRegistrationPoints(points, classes, segment, segments, params, true, selected);
  small = ground = 0;
  for (auto i : selected) small += segment[i] == 2, ground += classes[i] == 2;
  EXPECT_EQ(small, 2u);      // all points: every segment, at the register voxel
  EXPECT_EQ(ground, 1600u);  // ... the ground too
}

}  // namespace
}  // namespace sieve

// The simulator's truth is exact: ground points lie on the terrain, each point sits on its beam and column,
// instances are stable across frames, and the poses map every frame onto the same static world.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <map>

#include "core/angles.h"
#include "core/classes.h"
#include "core/config.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "sim/simulate.h"
#include "support/test_support.h"

namespace sieve::sim {
namespace {


struct Fixture {
  Scene scene;
  SpinningOptions options;
};

Fixture makeFixture(const std::string& kind, double noise, const std::string& order = "firing",
                    double speed = 5.0) {
  SceneOptions so;
  so.kind = kind;
  so.seed = 7;
  so.speed = speed;
  so.duration = 1.2;
  so.mountingHeight = 1.8;
  so.extent = 60;
  Fixture f{generateScene(so), {}};
  f.options.sensor = loadSensorPreset("hdl32e");
  f.options.sensor.rangeNoiseSigma = noise;
  f.options.rateHz = 10;
  f.options.columns = columnsForRate(f.options.sensor, 10);
  f.options.order = order;
  f.options.dropout = 0;
  return f;
}

Eigen::Vector3d toWorld(const Scene& scene, const Point3f& p, double absoluteTime) {
  const Eigen::Matrix4d pose = scene.sensorPose(absoluteTime);
  return pose.topLeftCorner<3, 3>() * Eigen::Vector3d(p.x, p.y, p.z) + pose.topRightCorner<3, 1>();
}

TEST(Simulator, ColumnsFollowTheRotationRate) {
  SensorModel hdl32 = loadSensorPreset("hdl32e");
  EXPECT_EQ(columnsForRate(hdl32, 10), 2160);
  EXPECT_EQ(columnsForRate(hdl32, 20), 1084);
  EXPECT_EQ(columnsForRate(loadSensorPreset("vlp16"), 10), 1800);
}

TEST(Simulator, GroundPointsLieOnTheTerrain) {
  for (const char* kind : {"urban", "park", "rural"}) {
    Fixture f = makeFixture(kind, 0.0);
    RayCaster caster(f.scene);
    SimulatedScan scan = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
      const std::uint16_t id = scan.labels[i] & 0xFFFF;
      if (id != 40 && id != 72) continue;  // terrain surface (sidewalk slabs are boxes on top of it)
      const Eigen::Vector3d w =
          toWorld(f.scene, scan.cloud.points[i], scan.cloud.time[i] + scan.referenceTime);
      ASSERT_NEAR(w.z(), f.scene.terrain.height(w.x(), w.y()), 2e-4) << kind << " point " << i;
      ++checked;
    }
    EXPECT_GT(checked, 10000u) << kind;
  }
}

TEST(Simulator, RangeNoiseHasTheSensorsSigma) {
  Fixture f = makeFixture("urban", 0.02);
  RayCaster caster(f.scene);
  SimulatedScan scan = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  double sum = 0, sum2 = 0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    if ((scan.labels[i] & 0xFFFF) != 40) continue;
    const Eigen::Vector3d w = toWorld(f.scene, scan.cloud.points[i], scan.cloud.time[i] + scan.referenceTime);
    // Vertical residual along a ray of elevation e is the range error times |sin e|: divide it back.
    const auto& p = scan.cloud.points[i];
    const double sine = std::abs(p.z) / std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    if (sine < 0.2) continue;
    const double rangeError = (w.z() - f.scene.terrain.height(w.x(), w.y())) / -sine;
    sum += rangeError;
    sum2 += rangeError * rangeError;
    ++n;
  }
  ASSERT_GT(n, 1000u);
  const double mean = sum / double(n), sigma = std::sqrt(sum2 / double(n) - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(sigma, 0.02, 0.003);
}

TEST(Simulator, EachPointSitsOnItsBeamAndColumn) {
  Fixture f = makeFixture("urban", 0.0);
  RayCaster caster(f.scene);
  SimulatedScan scan = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  const auto& beams = f.options.sensor.elevationDeg;
  const int columns = f.options.columns;
  for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
    const auto& p = scan.cloud.points[i];
    const double elevation = std::atan2(p.z, std::hypot(p.x, p.y)) * 180 / kPi;
    ASSERT_NEAR(elevation, beams[scan.cloud.ring[i]], 1e-3) << i;
    // Column from the firing time less the beam's place in the firing (firing-offsets-us); HDL-32E turns
    // clockwise from azimuth 0 and keeps turning while the beams of one firing fire.
    const double delay = f.options.sensor.firingOffsetsUs.at(scan.cloud.ring[i]) * 1e-6;
    const int column = int(std::lround((scan.cloud.time[i] - delay) * 10.0 * columns));
    double expected = -column * 2 * kPi / columns - 2 * kPi * 10.0 * delay;
    double azimuth = std::atan2(p.y, p.x);
    double difference = std::remainder(azimuth - expected, 2 * kPi);
    ASSERT_NEAR(difference, 0.0, 1e-5) << i;
  }
  // Firing order: firings ascend, rings ascend within a firing.
  auto firingTime = [&](std::size_t i) {
    return scan.cloud.time[i] - f.options.sensor.firingOffsetsUs.at(scan.cloud.ring[i]) * 1e-6;
  };
  for (std::size_t i = 1; i < scan.cloud.size(); ++i) {
    ASSERT_GE(firingTime(i), firingTime(i - 1) - 1e-12);
    if (std::abs(firingTime(i) - firingTime(i - 1)) < 1e-9) {
      ASSERT_GT(scan.cloud.ring[i], scan.cloud.ring[i - 1]);
    }
  }
}

TEST(Simulator, KittiOrderAndReversedLines) {
  Fixture f = makeFixture("urban", 0.0, "kitti");
  f.options.sensor = loadSensorPreset("hdl64e");
  f.options.sensor.rangeNoiseSigma = 0;
  f.options.columns = columnsForRate(f.options.sensor, 10);
  RayCaster caster(f.scene);
  SimulatedScan kitti = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  EXPECT_EQ(kitti.cloud.ring.front(), 63);  // top beam first
  EXPECT_EQ(kitti.cloud.ring.back(), 0);
  f.options.order = "ring";
  f.options.reverseAlternateLines = true;
  SimulatedScan reversed = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  // Within ring 1 the stored order runs backwards in time.
  std::vector<double> times;
  for (std::size_t i = 0; i < reversed.cloud.size(); ++i)
    if (reversed.cloud.ring[i] == 1) times.push_back(reversed.cloud.time[i]);
  ASSERT_GT(times.size(), 100u);
  EXPECT_TRUE(std::is_sorted(times.rbegin(), times.rend()));
}

TEST(Simulator, OrganisedOutputPadsMissingReturns) {
  Fixture f = makeFixture("rural", 0.0, "organised");
  f.options.dropout = 0.05;
  RayCaster caster(f.scene);
  SimulatedScan scan = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  EXPECT_TRUE(scan.cloud.isOrganised());
  EXPECT_EQ(scan.cloud.size(), std::size_t(32) * std::size_t(f.options.columns));
  PointCounts counts = countPoints(scan.cloud);
  EXPECT_GT(double(counts.padding) / double(counts.total), 0.05);  // dropout plus sky
  for (std::size_t i = 0; i < scan.cloud.size(); ++i)
    if (isPaddingPoint(scan.cloud.points[i])) {
      ASSERT_EQ(scan.labels[i], 0u);
    }
}

TEST(Simulator, InstancesAreStableAcrossFrames) {
  Fixture f = makeFixture("urban", 0.0);
  RayCaster caster(f.scene);
  SimulatedScan a = simulateSpinningScan(f.scene, caster, f.options, 0, 1);
  SimulatedScan b = simulateSpinningScan(f.scene, caster, f.options, 10, 1);
  struct Box {
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = Eigen::Vector3d::Constant(-1e9);
    std::uint16_t cls = 0;
  };
  auto boxes = [&](const SimulatedScan& s) {
    std::map<std::uint32_t, Box> out;
    for (std::size_t i = 0; i < s.cloud.size(); ++i) {
      const std::uint32_t instance = s.labels[i] >> 16;
      if (!instance) continue;
      const Eigen::Vector3d w = toWorld(f.scene, s.cloud.points[i], s.cloud.time[i] + s.referenceTime);
      Box& box = out[instance];
      box.lo = box.lo.cwiseMin(w);
      box.hi = box.hi.cwiseMax(w);
      box.cls = s.labels[i] & 0xFFFF;
    }
    return out;
  };
  auto boxesA = boxes(a), boxesB = boxes(b);
  std::size_t shared = 0;
  for (const auto& [instance, box] : boxesA) {
    auto it = boxesB.find(instance);
    if (it == boxesB.end()) continue;
    ++shared;
    // The same object: boxes overlap in the world (or touch, for thin objects seen from two places).
    EXPECT_TRUE(((box.lo.array() - 0.3) <= it->second.hi.array()).all() &&
                ((it->second.lo.array() - 0.3) <= box.hi.array()).all())
        << "instance " << instance;
  }
  EXPECT_GT(shared, 20u);
}

TEST(Simulator, PosesReproduceTheStaticWorld) {
  // Each frame's ground points, mapped through its ground-truth pose (interpolated per point time, as a
  // constant-velocity deskew would) and frame 0's world pose, land on the terrain.
  test::ScratchDir dir;
  SimulationOptions o;
  o.scene.kind = "park";
  o.scene.seed = 3;
  o.scene.speed = 4;
  o.scene.extent = 60;
  o.sensor = loadSensorPreset("vlp16");
  o.sensor.rangeNoiseSigma = 0;
  o.frames = 6;
  o.dropout = 0;
  o.sceneDescription = "";
  runSimulation(o, dir.path("out"));
  auto poses = io::readPoses(dir.path("out/poses.txt"));
  ASSERT_EQ(poses.poses.size(), 6u);
  EXPECT_LT((poses.poses[0] - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
  SceneOptions so = o.scene;
  so.duration = (o.frames + 1) / 10.0;
  so.mountingHeight = o.sensor.mountingHeight;
  const Scene scene = generateScene(so);
  const Eigen::Matrix4d world0 = scene.sensorPose(0.0);
  for (int frame : {2, 5}) {
    char name[64];
    std::snprintf(name, sizeof name, "out/scans/%06d.bin", frame);
    PointCloud cloud = io::readKittiBin(dir.path(name), "xyzir");
    std::snprintf(name, sizeof name, "out/labels/%06d.label", frame);
    auto labels = io::readSemanticKittiLabels(dir.path(name), (long long)cloud.size());
    // The point times are not in .bin; recover each point's column time from its azimuth (clockwise from 0).
    std::size_t checked = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if ((labels[i] & 0xFFFF) != 72) continue;
      const auto& p = cloud.points[i];
      double fraction = std::fmod(-std::atan2(double(p.y), double(p.x)) / (2 * kPi) + 1.0, 1.0);
      // Constant velocity between this frame's pose and the next (the last frame extrapolates the previous
      // step).
      const Eigen::Matrix4d& a = poses.poses[std::size_t(frame)];
      const Eigen::Matrix4d b = frame + 1 < 6
                                    ? poses.poses[std::size_t(frame + 1)]
                                    : Eigen::Matrix4d(a * poses.poses[std::size_t(frame - 1)].inverse() * a);
      Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
      const Eigen::Quaterniond qa(Eigen::Matrix3d(a.topLeftCorner<3, 3>())),
          qb(Eigen::Matrix3d(b.topLeftCorner<3, 3>()));
      pose.topLeftCorner<3, 3>() = qa.slerp(fraction, qb).toRotationMatrix();
      pose.topRightCorner<3, 1>() =
          (1 - fraction) * a.topRightCorner<3, 1>() + fraction * b.topRightCorner<3, 1>();
      const Eigen::Vector4d w = world0 * pose * Eigen::Vector4d(p.x, p.y, p.z, 1);
      // Within a sweep the robot's pitch follows the terrain, not a constant rate: a little slack with range.
      ASSERT_NEAR(w.z(), scene.terrain.height(w.x(), w.y()), 0.01 + 0.001 * std::hypot(p.x, p.y))
          << frame << " " << i;
      ++checked;
    }
    EXPECT_GT(checked, 3000u);
  }
}

TEST(Simulator, SameSeedGivesIdenticalFilesWhateverTheThreads) {
  test::ScratchDir dir;
  SimulationOptions o;
  o.scene.kind = "urban";
  o.scene.seed = 11;
  o.scene.extent = 50;
  o.sensor = loadSensorPreset("hdl32e");
  o.frames = 3;
  o.sceneDescription = "x";
  o.threads = 1;
  runSimulation(o, dir.path("a"));
  o.threads = 3;
  runSimulation(o, dir.path("b"));
  o.scene.seed = 12;
  runSimulation(o, dir.path("c"));
  for (const char* file : {"scans/000002.bin", "labels/000001.label", "poses.txt"}) {
    EXPECT_EQ(test::readBytes(dir.path(std::string("a/") + file)),
              test::readBytes(dir.path(std::string("b/") + file)))
        << file;
  }
  EXPECT_NE(test::readBytes(dir.path("a/scans/000000.bin")), test::readBytes(dir.path("c/scans/000000.bin")));
}

TEST(Simulator, TerrestrialAndAirborneScans) {
  SceneOptions so;
  so.kind = "forest-hills";
  so.seed = 2;
  so.speed = 0;
  so.extent = 60;
  so.terrainCell = 0.5;
  const Scene scene = generateScene(so);
  RayCaster caster(scene);
  AirborneOptions air;
  air.density = 2.0;
  SimulatedScan als = simulateAirborneScan(scene, caster, air, 1);
  const HeightField& t = scene.terrain;
  const double area =
      ((t.nx - 1) * t.cell - 30) * ((t.ny - 1) * t.cell - 30);  // the flight covers all but a 15 m border
  EXPECT_NEAR(double(als.cloud.size()) / area, 2.0, 0.6);       // about the asked density
  std::size_t ground = 0;
  for (std::size_t i = 0; i < als.cloud.size(); ++i) {
    if ((als.labels[i] & 0xFFFF) != 72) continue;
    ++ground;
    const auto& p = als.cloud.points[i];
    ASSERT_NEAR(p.z, scene.terrain.height(p.x, p.y), 0.2);  // 3 cm noise along near-vertical rays
  }
  EXPECT_GT(ground, als.cloud.size() / 10);  // the canopy lets some pulses through to the ground
  // The Sieve-class truth agrees with the SemanticKITTI labels, except that it can tell bushes (3) from
  // trees.
  ASSERT_EQ(als.truthClass.size(), als.labels.size());
  std::size_t bushes = 0;
  for (std::size_t i = 0; i < als.labels.size(); ++i) {
    const std::uint8_t fromLabel = asprsFromSemanticKitti(std::uint16_t(als.labels[i] & 0xFFFF));
    if (als.truthClass[i] == 3) {
      ++bushes;
      ASSERT_EQ(fromLabel, 5);
    } else {
      ASSERT_EQ(als.truthClass[i], fromLabel) << i;
    }
  }
  EXPECT_GT(bushes, 0u);
}

}  // namespace
}  // namespace sieve::sim

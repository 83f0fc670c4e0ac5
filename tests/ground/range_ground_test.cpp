// Range-image ground ([A]) on simulated scenes with exact truth and on the real KITTI frame: quality floors a
// little under what it reaches (docs/ground.md has the measurements), [A]'s effect over the naive baseline,
// and the hard cases of issue 4.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "core/angles.h"
#include "core/config.h"
#include "core/errors.h"
#include "eval/metrics.h"
#include "ground/range_ground.h"
#include "io/cloud_io.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace sieve {
namespace {

struct SimulatedRun {
  sim::Scene scene;
  std::vector<sim::SimulatedScan> scans;
};

SimulatedRun simulate(const std::string& kind, int frames, std::uint64_t seed,
                      const std::string& sensorName = "hdl32e", double mountingHeight = 1.8) {
  sim::SceneOptions so;
  so.kind = kind;
  so.seed = seed;
  so.duration = (frames + 1) / 10.0;
  so.mountingHeight = mountingHeight;
  SimulatedRun run{sim::generateScene(so), {}};
  sim::RayCaster caster(run.scene);
  sim::SpinningOptions options;
  options.sensor = loadSensorPreset(sensorName);
  options.columns = sim::columnsForRate(options.sensor, 10);
  for (int f = 0; f < frames; ++f)
    run.scans.push_back(sim::simulateSpinningScan(run.scene, caster, options, f, seed));
  return run;
}

struct Scored {
  eval::BinaryConfusion all, far;  // far: beyond 30 m
};

Scored score(const SimulatedRun& run, RangeGroundParams params, const std::string& sensorName = "hdl32e") {
  RangeGroundSegmenter segmenter(params);
  const SensorModel sensor = loadSensorPreset(sensorName);
  Scored s;
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
  for (const auto& scan : run.scans) {
    segmenter.segment(scan.cloud, organiseScan(scan.cloud, sensor, "sim"), sensor, classification, segment);
    std::vector<bool> predicted(classification.size());
    for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = classification[i] == 2;
    const auto truth = eval::groundTruthFromLabels(scan.labels, eval::GroundProtocol::Exact);
    s.all += eval::scoreGround(predicted, truth);
    std::vector<eval::GroundTruth> farTruth = truth;
    for (std::size_t i = 0; i < farTruth.size(); ++i) {
      const auto& p = scan.cloud.points[i];
      if (std::hypot(p.x, p.y) <= 30.0f) farTruth[i] = eval::GroundTruth::NotScored;
    }
    s.far += eval::scoreGround(predicted, farTruth);
  }
  return s;
}

Scored score(const SimulatedRun& run, const std::string& method) {
  RangeGroundParams params;
  if (method == "naive") params = naiveBaseline(params);
  return score(run, params);
}

TEST(RangeGround, SimulatedScenesReachTheirFloors) {
  // Measured (docs/ground.md, seed 21, 3 frames; session 8): urban 0.9937, park 0.9973, rural 0.9944; issue 4
  // asks for 0.97 / 0.95 / 0.95.
  const std::vector<std::pair<std::string, double>> floors = {
      {"urban", 0.985}, {"park", 0.982}, {"rural", 0.96}};
  for (const auto& [kind, floor] : floors) {
    SimulatedRun run = simulate(kind, 3, 21);
    Scored range = score(run, "range");
    std::printf("%s: range F1 %.4f (P %.4f R %.4f)\n", kind.c_str(), range.all.f1(), range.all.precision(),
                range.all.recall());
    EXPECT_GT(range.all.f1(), floor) << kind;
    EXPECT_GT(range.all.precision(), 0.97) << kind;
  }
}

TEST(RangeGround, AdaptiveStagesBeatTheNaiveBaselineFarAway) {
  // [A]'s effect: beyond 30 m the full method finds more ground at equal or better precision. [A]'s stages
  // (our far seeds off) show it: park 0.759 recall at 0.980 precision against naive 0.572 at 0.976. The far
  // seeds reach most of the rest (0.968), with ground in the undergrowth too (precision 0.969); urban: naive
  // finds no ground beyond 30 m (parked cars and curbs cut it off), the others 0.944 at 0.947.
  RangeGroundParams adaptive;
  adaptive.farSeedSlope = 0;
  for (const char* kind : {"urban", "park"}) {
    SimulatedRun run = simulate(kind, 3, 22);
    Scored range = score(run, "range"), naive = score(run, "naive"), stages = score(run, adaptive);
    std::printf(
        "%s beyond 30 m: range R %.4f P %.4f, without the far seeds R %.4f P %.4f, naive R %.4f P %.4f\n",
        kind, range.far.recall(), range.far.precision(), stages.far.recall(), stages.far.precision(),
        naive.far.recall(), naive.far.precision());
    EXPECT_GT(stages.far.recall(), naive.far.recall() + 0.05) << kind;
    EXPECT_GE(stages.far.precision(), naive.far.precision()) << kind;
    EXPECT_GE(range.far.recall(), stages.far.recall()) << kind;
    EXPECT_GT(range.far.precision(), naive.far.precision() - 0.01) << kind;
    EXPECT_GE(range.all.f1(), stages.all.f1()) << kind;
    EXPECT_GT(stages.all.f1(), naive.all.f1()) << kind;
  }
}

// Fraction of truth points of `semantic` that a predicate selects and the method called ground.
TEST(RangeGround, HardCases) {
  RangeGroundSegmenter segmenter{RangeGroundParams{}};
  const SensorModel sensor = loadSensorPreset("hdl32e");
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
  struct Count {
    std::size_t total = 0, ground = 0;
    double fraction() const { return total ? double(ground) / double(total) : 0.0; }
  };
  auto count = [&](const SimulatedRun& run, auto select) {
    Count c;
    for (const auto& scan : run.scans) {
      segmenter.segment(scan.cloud, organiseScan(scan.cloud, sensor, "sim"), sensor, classification, segment);
      for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
        const Eigen::Matrix4d pose = run.scene.sensorPose(scan.referenceTime + scan.cloud.time[i]);
        const auto& p = scan.cloud.points[i];
        const Eigen::Vector3d w =
            pose.topLeftCorner<3, 3>() * Eigen::Vector3d(p.x, p.y, p.z) + pose.topRightCorner<3, 1>();
        if (!select(scan.labels[i] & 0xFFFF, w)) continue;
        ++c.total;
        c.ground += classification[i] == 2;
      }
    }
    return c;
  };
  SimulatedRun park = simulate("park", 2, 23);
  // Ground under canopies stays ground: terrain points with a canopy above them.
  auto underCanopy = [&](std::uint16_t id, const Eigen::Vector3d& w) {
    if (id != 72) return false;
    for (const auto& prim : park.scene.primitives)
      if (prim.semanticId == 70 && prim.shape == sim::Shape::Ellipsoid && prim.asprsClass == 5) {
        const double dx = (w.x() - prim.center.x()) / prim.halfSize.x(),
                     dy = (w.y() - prim.center.y()) / prim.halfSize.y();
        if (dx * dx + dy * dy < 1.0 && w.z() < prim.center.z()) return true;
      }
    return false;
  };
  Count canopy = count(park, underCanopy);
  // The ditch beside the path (offset -8 m) and the hillside (offset 14-40 m); the drive is straight along x.
  Count ditch = count(park, [](std::uint16_t id, const Eigen::Vector3d& w) {
    return id == 72 && w.y() > -9.5 && w.y() < -6.5;
  });
  Count slope = count(
      park, [](std::uint16_t id, const Eigen::Vector3d& w) { return id == 72 && w.y() > 16 && w.y() < 36; });
  SimulatedRun urban = simulate("urban", 2, 24);
  Count curb = count(urban, [](std::uint16_t id, const Eigen::Vector3d&) { return id == 48; });
  SimulatedRun rural = simulate("rural", 2, 25);
  Count cars = count(rural, [](std::uint16_t id, const Eigen::Vector3d&) { return id == 10; });
  Count people = count(urban, [](std::uint16_t id, const Eigen::Vector3d&) { return id == 30; });
  std::printf(
      "under canopy %.3f of %zu, ditch %.3f of %zu, hillside %.3f of %zu, sidewalk %.3f of %zu, cars %.3f of "
      "%zu, people %.3f of %zu\n",
      canopy.fraction(), canopy.total, ditch.fraction(), ditch.total, slope.fraction(), slope.total,
      curb.fraction(), curb.total, cars.fraction(), cars.total, people.fraction(), people.total);
  EXPECT_GT(canopy.total, 100u);
  EXPECT_GT(canopy.fraction(), 0.9);
  EXPECT_GT(ditch.fraction(), 0.95);  // measured 0.994 (0.957 before the steep banks)
  EXPECT_GT(slope.fraction(), 0.9);
  EXPECT_GT(curb.fraction(), 0.9);
  EXPECT_GT(cars.total, 50u);
  EXPECT_LT(cars.fraction(), 0.02);    // measured 0.002: a car on rolling ground stays an object
  EXPECT_LT(people.fraction(), 0.06);  // measured 0.009: the lowest returns of a foot are at ground height
}

TEST(RangeGround, KittiFrameAndTiltedCopies) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  const PointCloud cloud = io::readCloud(dataFile);
  const auto labels =
      io::readSemanticKittiLabels(test::dataDir() + "/kitti00/000000.label", (long long)cloud.size());
  const SensorModel sensor = loadSensorPreset("hdl64e");
  RangeGroundSegmenter segmenter{RangeGroundParams{}};
  auto f1 = [&](const PointCloud& c) {
    std::vector<std::uint8_t> classification;
    std::vector<std::uint32_t> segment;
    segmenter.segment(c, organiseScan(c, sensor, "kitti"), sensor, classification, segment);
    std::vector<bool> predicted(classification.size());
    for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = classification[i] == 2;
    return eval::scoreGround(predicted,
                             eval::groundTruthFromLabels(labels, eval::GroundProtocol::PatchworkPlusPlus))
        .f1();
  };
  const double level = f1(cloud);
  std::printf("KITTI 00/000000 F1 %.4f (Patchwork++ protocol)\n", level);
  EXPECT_GT(level, 0.988);  // measured 0.9934; Patchwork++ 0.991, RANSAC with margin 0.983 (data/README.md)
  // A robot on a slope: the same frame tilted about x and y.
  for (double degrees : {3.0, 5.0}) {
    PointCloud tilted = cloud;
    const Eigen::Matrix3f r = (Eigen::AngleAxisf(float(degrees * kPi / 180), Eigen::Vector3f::UnitY()) *
                               Eigen::AngleAxisf(float(degrees * kPi / 180), Eigen::Vector3f::UnitX()))
                                  .toRotationMatrix();
    for (auto& p : tilted.points) {
      const Eigen::Vector3f q = r * Eigen::Vector3f(p.x, p.y, p.z);
      p = {q.x(), q.y(), q.z()};
    }
    const double f = f1(tilted);
    std::printf("tilted %.0f deg about x and y: F1 %.4f\n", degrees, f);
    EXPECT_GT(f, level - 0.01) << degrees;  // measured 0.9937 (3 deg), 0.9927 (5 deg)
  }
}

// A dense sensor (VLS-128, rings 0.11 deg apart) looking down a street: the walls are level along each ring,
// and the next ring hits them a few cm higher and farther along, so each walk alone reads flat and both
// growth and the break-point joins climbed the walls (urban F1 0.825, precision 0.73). The face tests stop
// that: grazing-face-slope in stage 1 (on in the vls128 and hdl64e presets), break-max-face-slope and
// break-max-foot-slope in stage 3 (the second keeps the joins off the foot of a wall, where a ring runs level
// just above the ground in front of it). Measured (seed 31): all off F1 0.825 (P 0.708 R 0.983); stage 1 and
// the face slope on 0.947 (P 0.924 R 0.971); all on 0.981 (P 0.990 R 0.972). KITTI 00/000000 0.9908 ->
// 0.9925 with the hdl64e preset's grazing face test. The occluder test (below) stops part of the climb too
// (with it on both sides: off P 0.860, on F1 0.991), so it is off here, as when these were measured.
TEST(RangeGround, DenseRingsDoNotClimbWallsSeenAtAGrazingAngle) {
  SimulatedRun run = simulate("urban", 1, 31, "vls128");
  RangeGroundParams off;
  off.breakMaxFaceSlopeDeg = off.breakMaxFootSlopeDeg = 90;  // no test
  off.occluderMargin = 0;
  RangeGroundParams on;
  on.grazingFaceSlopeDeg = 45;
  on.occluderMargin = 0;
  const Scored before = score(run, off, "vls128"), after = score(run, on, "vls128");
  std::printf("vls128 urban: face tests off F1 %.4f (P %.4f), on F1 %.4f (P %.4f R %.4f)\n", before.all.f1(),
              before.all.precision(), after.all.f1(), after.all.precision(), after.all.recall());
  EXPECT_GT(after.all.precision(), before.all.precision() + 0.2);
  EXPECT_GT(after.all.recall(), before.all.recall() - 0.02);  // measured 0.983 -> 0.972
  EXPECT_GT(after.all.f1(), 0.97);
}

// A return whose walk down the rings lands farther from the sensor stands in front of the beam below it, so
// it is not flat (occluder-margin, gradient_field.cpp): a fence's rails and the grass blades over the soil
// read level along the ring and across to the ground seen behind or under them. On scenes made after the
// margin was chosen (seed 44), off -> on: HDL-32E rural P 0.9872 -> 0.9978 (fence returns called ground 538
// -> 90), VLS-128 park P 0.9898 -> 0.9961 (with the vls128 preset 0.9912 -> 0.9964: vegetation called ground
// 1,083 -> 380); recall within 0.0001.
TEST(RangeGround, ReturnsInFrontOfTheBeamBelowAreNotGround) {
  RangeGroundParams off;
  off.occluderMargin = 0;
  for (const auto& [kind, sensorName] :
       {std::pair<std::string, std::string>{"rural", "hdl32e"}, {"park", "vls128"}}) {
    SimulatedRun run = simulate(kind, 1, 44, sensorName);
    const Scored before = score(run, off, sensorName), after = score(run, RangeGroundParams{}, sensorName);
    std::printf("%s %s: occluder test off F1 %.4f (P %.4f R %.4f), on %.4f (P %.4f R %.4f)\n",
                sensorName.c_str(), kind.c_str(), before.all.f1(), before.all.precision(),
                before.all.recall(), after.all.f1(), after.all.precision(), after.all.recall());
    EXPECT_GT(after.all.precision(), before.all.precision() + 0.003) << kind;
    EXPECT_GT(after.all.recall(), before.all.recall() - 0.002) << kind;
    EXPECT_GT(after.all.f1(), before.all.f1() + 0.001) << kind;
  }
}

// Ground the seed ring cannot see. In two of three simulated streets (HDL-32E, seeds 35 and 36) a vehicle
// ahead and the objects beside it take the lowest rings on that side, and the ground beyond shows only on
// higher rings whose runs end at those objects: no edge joins them to the grown ground, and half the street
// was missed. plane-seed-tolerance seeds such runs (region_growing.cpp). Measured, off -> on: seed 35 F1
// 0.877 -> 0.983 (R 0.782 -> 0.969), seed 36 0.871 -> 0.984, seed 37 (nothing hidden) 0.9826 -> 0.9833;
// precision 0.998-0.999 throughout.
TEST(RangeGround, PlaneSeedsReachGroundTheSeedRingCannotSee) {
  RangeGroundParams off;
  off.planeSeedTolerance = 0;
  for (std::uint64_t seed : {35u, 36u, 37u}) {
    SimulatedRun run = simulate("urban", 1, seed);
    const Scored before = score(run, off), after = score(run, RangeGroundParams{});
    std::printf("seed %d: plane seeds off F1 %.4f (P %.4f R %.4f), on %.4f (P %.4f R %.4f)\n", int(seed),
                before.all.f1(), before.all.precision(), before.all.recall(), after.all.f1(),
                after.all.precision(), after.all.recall());
    if (seed != 37) {
      EXPECT_GT(after.all.recall(), before.all.recall() + 0.15) << seed;
    }
    EXPECT_GT(after.all.precision(), before.all.precision() - 0.002) << seed;
    EXPECT_GT(after.all.f1(), before.all.f1() - 0.001) << seed;
    EXPECT_GT(after.all.f1(), 0.975) << seed;
  }
}

// Hillsides a sparse sensor sees on rings metres apart: no edge links them to the grown ground, and the
// mean-height window's ground lies rings below on another part of the slope. far-seed-slope seeds runs that
// rise gently from the ground return below them and lie beyond it (region_growing.cpp).
TEST(RangeGround, FarSeedsReachHillsidesBetweenSparseRings) {
  const RangeGroundParams on;
  RangeGroundParams off;
  off.farSeedSlope = 0;
  for (std::uint64_t seed : {26u, 27u}) {
    SimulatedRun rural = simulate("rural", 1, seed, "vlp16");
    const Scored before = score(rural, off, "vlp16"), after = score(rural, on, "vlp16");
    std::printf(
        "vlp16 rural seed %d: far seeds off F1 %.4f (P %.4f R %.4f, beyond 30 m R %.4f P %.4f), on %.4f "
        "(P %.4f R %.4f, beyond 30 m R %.4f P %.4f)\n",
        int(seed), before.all.f1(), before.all.precision(), before.all.recall(), before.far.recall(),
        before.far.precision(), after.all.f1(), after.all.precision(), after.all.recall(), after.far.recall(),
        after.far.precision());
    EXPECT_GT(after.far.recall(), before.far.recall() + 0.03) << seed;  // measured +0.100 / +0.051
    EXPECT_GT(after.all.precision(), before.all.precision() - 0.002) << seed;
    EXPECT_GT(after.all.f1(), 0.98) << seed;  // measured 0.9906 / 0.9908
  }
  // Where the rings are not sparse nothing much moves: a street with walls all round.
  SimulatedRun urban = simulate("urban", 1, 26, "vlp16");
  const Scored before = score(urban, off, "vlp16"), after = score(urban, on, "vlp16");
  std::printf("vlp16 urban seed 26: off F1 %.4f, on %.4f\n", before.all.f1(), after.all.f1());
  EXPECT_GT(after.all.f1(), before.all.f1() - 0.001);
}

// The sides of the rural scenes' roadside ditches, 30-40 deg steep, are steeper than gradient-threshold;
// the steep banks join them between the road and the field above (steep_banks.cpp). Seeds made after the
// parameters were chosen.
TEST(RangeGround, SteepBanksOfDitchesAreGround) {
  for (const char* sensor : {"vlp16", "hdl32e"}) {
    const bool vlp16 = std::string(sensor) == "vlp16";
    RangeGroundParams with;
    RangeGroundParams without = with;
    without.bankMaxSlopeDeg = 0;
    for (std::uint64_t seed : {28u, 29u}) {
      // The VLP-16 at its preset's 0.7 m: its rings meet the near ditch sides at a steep slant.
      SimulatedRun rural = simulate("rural", 1, seed, sensor, vlp16 ? 0.7 : 1.8);
      const Scored before = score(rural, without, sensor), after = score(rural, with, sensor);
      std::printf("%s rural seed %d: banks off F1 %.4f (P %.4f R %.4f), on %.4f (P %.4f R %.4f)\n", sensor,
                  int(seed), before.all.f1(), before.all.precision(), before.all.recall(), after.all.f1(),
                  after.all.precision(), after.all.recall());
      // Measured recall +0.025 / +0.024 (VLP-16), +0.016 / +0.007 (HDL-32E); precision within 0.001.
      EXPECT_GT(after.all.recall(), before.all.recall() + 0.005) << sensor << " " << seed;
      EXPECT_GT(after.all.precision(), before.all.precision() - 0.002) << sensor << " " << seed;
      EXPECT_GT(after.all.f1(), 0.975) << sensor << " " << seed;
    }
  }
}

// Ground at the foot of walls, cars and curbs: the ring above hits the object, so the walk up reads steep and
// [A]'s maximum over the directions calls the point steep; a ring lying along a wall's foot was missed whole.
// foot-level-slope and foot-max-step drop the walk up there (gradient_field.cpp). Measured, off -> on:
// HDL-32E urban (seed 21, 3 frames) F1 0.9811 -> 0.9937 (P 0.9990 -> 0.9940, R 0.9639 -> 0.9934);
// VLP-32C urban seed 34 0.952 -> 0.974. HardCases keeps the cars on rolling ground off the ground (the
// lowest ring of a car 30 m away lies 0.15-0.3 m above the ground in front: foot-max-step).
TEST(RangeGround, GroundAtTheFootOfObjectsIsFlat) {
  RangeGroundParams off;
  off.footLevelSlopeDeg = 0;
  SimulatedRun urban = simulate("urban", 3, 21);
  const Scored before = score(urban, off), after = score(urban, RangeGroundParams{});
  std::printf("hdl32e urban: foot test off F1 %.4f (P %.4f R %.4f), on %.4f (P %.4f R %.4f)\n",
              before.all.f1(), before.all.precision(), before.all.recall(), after.all.f1(),
              after.all.precision(), after.all.recall());
  EXPECT_GT(after.all.recall(), before.all.recall() + 0.02);
  EXPECT_GT(after.all.precision(), before.all.precision() - 0.01);
  EXPECT_GT(after.all.f1(), 0.99);
  SimulatedRun dense = simulate("urban", 1, 34, "vlp32c");
  const Scored denseBefore = score(dense, off, "vlp32c"),
               denseAfter = score(dense, RangeGroundParams{}, "vlp32c");
  std::printf("vlp32c urban: off F1 %.4f, on %.4f\n", denseBefore.all.f1(), denseAfter.all.f1());
  EXPECT_GT(denseAfter.all.f1(), denseBefore.all.f1() + 0.005);
}

// Stage 3 takes a ring run that breaks from the ground on both sides and lies in front of it out as an
// obstacle; the sidewalk by a pedestrian's feet looked like one. obstacle-min-rise keeps runs at the ground's
// height. HDL-32E sample frame 12: ground returns within 0.8 m of a pedestrian called ground, measured 219 of
// 263 at rise 0, 262 at 0.2 m (and the sample's pedestrians' segment IoU 0.94 -> 0.98 in `sieve segment`).
TEST(RangeGround, GroundBesideAPedestrianStaysGround) {
  const std::string set = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl32e_urban";
  const PointCloud cloud = io::readKittiBin(set + "/scans/000012.bin", "xyzir");
  const auto labels = io::readSemanticKittiLabels(set + "/labels/000012.label", (long long)cloud.size());
  const SensorModel sensor = loadSensorPreset("hdl32e");
  std::vector<std::size_t> beside;  // truth ground within 0.8 m (horizontally) of a pedestrian's return
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t id = labels[i] & 0xFFFF;
    if (id != 40 && id != 48 && id != 72) continue;
    for (std::size_t j = 0; j < cloud.size(); ++j) {
      if ((labels[j] & 0xFFFF) != 30) continue;
      const float dx = cloud.points[i].x - cloud.points[j].x, dy = cloud.points[i].y - cloud.points[j].y;
      if (dx * dx + dy * dy < 0.64f) {
        beside.push_back(i);
        break;
      }
    }
  }
  ASSERT_GT(beside.size(), 200u);
  auto groundBeside = [&](double rise) {
    RangeGroundParams params;
    params.obstacleMinRise = rise;
    params.bankMaxSlopeDeg =
        0;  // the steep banks keep some of it too (0.913 at rise 0): this is stage 3's test
    RangeGroundSegmenter segmenter(params);
    std::vector<std::uint8_t> classification;
    std::vector<std::uint32_t> segment;
    segmenter.segment(cloud, organiseScan(cloud, sensor, "sample"), sensor, classification, segment);
    std::size_t ground = 0;
    for (std::size_t i : beside) ground += classification[i] == 2;
    return double(ground) / double(beside.size());
  };
  const double before = groundBeside(0), after = groundBeside(0.2);
  std::printf("ground beside pedestrians: %.3f at rise 0, %.3f at 0.2 m\n", before, after);
  EXPECT_LT(before, 0.9);
  EXPECT_GT(after, 0.98);
}

// The range-image segments against the sample sets' truth instances (sample_scans/, simulated). The HDL-64E
// sample measures 2005 columns for its 2000 firings, so every ~400 columns one stays empty: components over
// adjacent cells cut every wall there (ARI 0.355, walls 0.54, trees 0.76); over the graph's edges, which skip
// empty cells, ARI 0.579, walls 0.61 (what still splits them is the shadow of a pole or tree), trees 0.94.
// With session 6's ground: HDL-64E ARI 0.606, mean IoU 0.861; VLP-16 park 0.941, 0.701. Since the park's rope
// hangs across the drive 6 m ahead (issue 21's planning scene), the VLP-16 park scores 0.827 and 0.759 with
// these library defaults (its posts stand beside the path's trees); `sieve --sensor vlp16 segment` with the
// preset scores ARI 0.984, mean IoU 0.882 on it.
TEST(RangeGround, SegmentsOfTheSampleSetsMatchTheInstances) {
  struct Case {
    const char* set;
    const char* sensor;
    const char* layout;
    double ari, meanIou;
  };
  for (const Case c : {Case{"hdl64e_urban", "hdl64e", "xyzi", 0.58, 0.84},
                       Case{"vlp16_park", "vlp16", "xyzir", 0.80, 0.72}}) {
    const std::string dir = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/" + c.set;
    const PointCloud cloud = io::readKittiBin(dir + "/scans/000000.bin", c.layout);
    const auto labels = io::readSemanticKittiLabels(dir + "/labels/000000.label", (long long)cloud.size());
    const SensorModel sensor = loadSensorPreset(c.sensor);
    RangeGroundSegmenter segmenter{RangeGroundParams{}};
    std::vector<std::uint8_t> classification;
    std::vector<std::uint32_t> segment;
    segmenter.segment(cloud, organiseScan(cloud, sensor, c.set), sensor, classification, segment);
    const auto scores = eval::evaluateSegments(labels, segment, eval::kSemanticKittiMinInstancePoints);
    std::printf("%s: %d columns, segments ARI %.4f, mean instance IoU %.3f\n", c.set,
                segmenter.image().columns, scores.adjustedRandIndex, scores.meanIou);
    EXPECT_GT(scores.adjustedRandIndex, c.ari) << c.set;  // measured 0.606, 0.827
    EXPECT_GT(scores.meanIou, c.meanIou) << c.set;        // measured 0.870, 0.759
  }
}

// An organised cloud a few columns wide, with a column gap wider than the turn: the ring edges, the
// break-point walks, the ring runs and the links stayed within a row only for gaps below the width (column +
// gap wrapped once; a read past the image crashed stage 3). Every valid return gets a class, and a box face
// on the floor is not ground.
TEST(RangeGround, NarrowOrganisedCloudWithAWideColumnGap) {
  const SensorModel sensor = loadSensorPreset("vlp16");
  PointCloud cloud;
  cloud.width = 8;
  cloud.height = std::uint32_t(sensor.rings);
  std::size_t boxPoints = 0;
  for (int r = 0; r < sensor.rings; ++r)
    for (int c = 0; c < 8; ++c) {
      const double elevation = sensor.elevationDeg[std::size_t(r)] * kPi / 180.0,
                   azimuth = (c - 3.5) * kPi / 180.0;
      // The floor 1.8 m below the sensor for the beams that reach it before a box face 16 m out, the box for
      // the beams up to 0.6 m above the floor, nothing above that.
      const double floorRange = elevation < 0 ? 1.8 / std::sin(-elevation) : 1e9;
      const double boxRange = 16.0 / (std::cos(elevation) * std::cos(azimuth));
      const double boxZ = boxRange * std::sin(elevation);
      double t = -1;
      if (floorRange < boxRange) {
        t = floorRange;
      } else if (boxZ > -1.8 && boxZ < -1.2) {
        t = boxRange;
        ++boxPoints;
      }
      if (t < 0) {
        cloud.points.push_back({0, 0, 0});
        continue;
      }
      cloud.points.push_back({float(t * std::cos(elevation) * std::cos(azimuth)),
                              float(t * std::cos(elevation) * std::sin(azimuth)),
                              float(t * std::sin(elevation))});
    }
  cloud.intensity.assign(cloud.size(), 0.0f);
  ASSERT_TRUE(cloud.isOrganised());
  RangeGroundParams params;
  params.image.maxColumnGap = 64;
  params.seedMinRun = 4;  // a ring holds 8 returns
  RangeGroundSegmenter segmenter(params);
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
  segmenter.segment(cloud, organiseScan(cloud, sensor, "narrow"), sensor, classification, segment);
  std::size_t floorPoints = 0, classified = 0, boxGround = 0, valid = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!isValidPoint(cloud.points[i])) {
      EXPECT_EQ(classification[i], 7) << i;  // noise
      continue;
    }
    ++valid;
    const bool onFloor = cloud.points[i].z < -1.79f;
    floorPoints += onFloor;
    classified += classification[i] == 1 || classification[i] == 2;
    boxGround += !onFloor && classification[i] == 2;
  }
  EXPECT_EQ(floorPoints, 40u);  // the five lowest rings
  EXPECT_EQ(boxPoints, 8u);
  EXPECT_EQ(classified, valid);
  EXPECT_EQ(boxGround, 0u);
}

TEST(RangeGround, FrameWithoutValidPointsIsAllNoise) {
  PointCloud cloud;
  cloud.points = {{0, 0, 0}, {NAN, 1, 2}, {0, 0, 0}};
  cloud.ring = {0, 1, 2};
  const SensorModel sensor = loadSensorPreset("hdl32e");
  RangeGroundSegmenter segmenter{RangeGroundParams{}};
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
  segmenter.segment(cloud, organiseScan(cloud, sensor, "empty"), sensor, classification, segment);
  EXPECT_EQ(classification, (std::vector<std::uint8_t>{7, 7, 7}));
  EXPECT_EQ(segment, (std::vector<std::uint32_t>{0, 0, 0}));
}

TEST(RangeGround, CloudWithoutRingsIsAClearError) {
  PointCloud random = test::makeTestCloud(5000, 2, false);
  random.ring.clear();
  try {
    organiseScan(random, loadSensorPreset("hdl32e"), "random.xyz");
    FAIL();
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("--method column"), std::string::npos) << e.what();
  }
}

TEST(RangeImage, ReversedLinesAreRepaired) {
  // Two lines of a ring-ordered scan: the second stored backwards.
  PointCloud cloud;
  for (int line = 0; line < 2; ++line)
    for (int k = 0; k < 50; ++k) {
      const int column = line == 1 ? 49 - k : k;
      const double az = column * 0.01;
      const double range = 10.0 + line;
      cloud.points.push_back(
          {float(range * std::cos(az)), float(range * std::sin(az)), float(-1.0 + 0.2 * line)});
    }
  std::size_t reversed = 0;
  auto order = repairReversedLines(cloud, {0, 50}, 0.1, reversed);
  EXPECT_EQ(reversed, 1u);
  EXPECT_EQ(order[50], 99u);  // the second line now starts with what was stored last
  EXPECT_EQ(order[99], 50u);
  EXPECT_NEAR(fastAtan2(1.0f, -1.0f), 3 * kPi / 4, 3e-4);
  EXPECT_NEAR(fastAtan2(-0.3f, 0.9f), std::atan2(-0.3, 0.9), 3e-4);
}

}  // namespace
}  // namespace sieve

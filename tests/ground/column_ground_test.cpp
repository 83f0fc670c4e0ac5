// Voxel-column ground and segments ([B]) on simulated scenes with exact truth and the real KITTI frame,
// against a brute-force voxel connected-components reference, and on degenerate input.
#include <gtest/gtest.h>

#include <limits>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "core/angles.h"
#include "core/classes.h"
#include "core/config.h"
#include "core/errors.h"
#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "ground/scan_segmenter.h"
#include "io/cloud_io.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace sieve {
namespace {

eval::BinaryConfusion scoreColumns(const PointCloud& cloud, const std::vector<std::uint32_t>& labels,
                                   ColumnGroundResult& r, const ColumnGroundParams& params = {}) {
  segmentByColumns(cloud, params, r);
  std::vector<bool> predicted(cloud.size());
  for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
  return eval::scoreGround(predicted, eval::groundTruthFromLabels(labels, eval::GroundProtocol::Exact));
}

sim::SimulatedScan spinningFrame(const std::string& kind, std::uint64_t seed) {
  return test::simulateDriveFrame(loadSensorPreset("hdl32e"), seed, kind);
}

// One terrestrial station on a scene of the given kind (extent 0: the scene's default).
sim::SimulatedScan station(const std::string& kind, std::uint64_t seed, double extent, double azimuthStepDeg,
                           double elevationStepDeg) {
  sim::SceneOptions so;
  so.kind = kind;
  so.seed = seed;
  so.speed = 0;
  if (extent > 0) so.extent = extent;
  const sim::Scene scene = sim::generateScene(so);
  sim::RayCaster caster(scene);
  sim::TerrestrialOptions t;
  t.azimuthStepDeg = azimuthStepDeg;
  t.elevationStepDeg = elevationStepDeg;
  return sim::simulateTerrestrialScan(scene, caster, t, seed);
}

sim::SimulatedScan parkStation(std::uint64_t seed, double extent, double azimuthStepDeg,
                               double elevationStepDeg) {
  return station("park", seed, extent, azimuthStepDeg, elevationStepDeg);
}

TEST(ColumnGround, SimulatedUrbanFrameAndTerrestrialStation) {
  ColumnGroundResult r;
  const auto urban = spinningFrame("urban", 31);
  const auto c = scoreColumns(urban.cloud, urban.labels, r);
  std::printf("urban HDL-32E frame: F1 %.4f (P %.4f R %.4f), %zu segments\n", c.f1(), c.precision(),
              c.recall(), r.stats.segments);
  EXPECT_GT(c.f1(), 0.97);  // measured 0.979
  // Segments against the truth instances: a single spinning frame is too sparse for 26-adjacency at 0.2 m
  // (rings 0.5 m apart on a wall 20 m away); the terrestrial station below is the case [B] is made for.
  const auto scores = eval::evaluateSegments(urban.labels, r.segment, eval::kSemanticKittiMinInstancePoints);
  std::printf("urban segments: ARI %.3f, mean instance IoU %.3f\n", scores.adjustedRandIndex, scores.meanIou);
  EXPECT_GT(scores.adjustedRandIndex, 0.5);  // measured 0.574
  const auto tls = parkStation(32, 60, 0.4, 0.25);
  const auto ct = scoreColumns(tls.cloud, tls.labels, r);
  std::printf("terrestrial park station: F1 %.4f (P %.4f R %.4f)\n", ct.f1(), ct.precision(), ct.recall());
  EXPECT_GT(ct.f1(), 0.985);  // measured 0.995 on the sample station
}

// Segments of one terrestrial station on the urban scene against the truth instances (SemanticKITTI protocol:
// instances of at least 30 points), per class, for the objects within 20 m of the station and beyond.
// The default station is 0.2 deg x 0.1 deg; the tests mostly use a coarser one to stay quick.
sim::SimulatedScan urbanStation(std::uint64_t seed, double azimuthStepDeg = 0.3,
                                double elevationStepDeg = 0.15) {
  return station("urban", seed, 0, azimuthStepDeg, elevationStepDeg);
}

// Mean instance IoU per class and distance band (instance centroid within 20 m of the station, or beyond).
struct StationSegments {
  double groundF1 = 0, adjustedRandIndex = 0;
  std::map<std::pair<std::string, bool>, std::pair<double, int>> byClass;
  double meanIou(const std::string& name, bool near) const {
    const auto it = byClass.find({name, near});
    return it == byClass.end() ? -1.0 : it->second.first / it->second.second;
  }
};

StationSegments scoreStation(const sim::SimulatedScan& tls, const ColumnGroundParams& params,
                             const char* title) {
  ColumnGroundResult r;
  StationSegments out;
  out.groundF1 = scoreColumns(tls.cloud, tls.labels, r, params).f1();
  const auto scores = eval::evaluateSegments(tls.labels, r.segment, eval::kSemanticKittiMinInstancePoints);
  out.adjustedRandIndex = scores.adjustedRandIndex;
  std::printf(
      "%s: %zu points, ground F1 %.4f, ARI %.4f, mean instance IoU %.3f (%zu instances, %zu under 30 "
      "points)\n",
      title, tls.cloud.size(), out.groundF1, scores.adjustedRandIndex, scores.meanIou, scores.truthInstances,
      scores.ignoredInstances);
  std::map<std::uint32_t, std::array<double, 3>> centroid;  // x, y, points
  for (std::size_t i = 0; i < tls.cloud.size(); ++i) {
    auto& c = centroid[tls.labels[i] >> 16];
    c[0] += tls.cloud.points[i].x;
    c[1] += tls.cloud.points[i].y;
    c[2] += 1;
  }
  for (const auto& s : scores.instances) {
    const auto& c = centroid[s.instance];
    const bool near = std::hypot(c[0] / c[2], c[1] / c[2]) <= 20.0;
    const std::string name = className(asprsFromSemanticKitti(s.semanticId));
    out.byClass[{name, near}].first += s.iou;
    ++out.byClass[{name, near}].second;
  }
  for (const auto& [key, v] : out.byClass)
    std::printf("  %-10s %s: mean IoU %.3f over %d\n", key.first.c_str(), key.second ? "<= 20 m" : " > 20 m",
                v.first / v.second, v.second);
  return out;
}

TEST(ColumnGround, TerrestrialUrbanSegmentsMatchTheInstances) {
  const auto s = scoreStation(urbanStation(21), {}, "urban station, [B]");
  EXPECT_GT(s.groundF1, 0.97);
  EXPECT_GT(s.adjustedRandIndex, 0.95);
  // Measured: poles 0.983 / 0.844, walls 0.989 / 0.378, trees 0.997 / 0.938, cars 0.707 / 0.471 (near / far).
  EXPECT_GT(s.meanIou("pole", true), 0.95);
  EXPECT_GT(s.meanIou("wall", true), 0.95);
  EXPECT_GT(s.meanIou("tree", true), 0.95);
  EXPECT_GT(s.meanIou("tree", false), 0.9);
  // Cars, and far walls, split where a surface is seen at a grazing angle: its columns of returns lie more
  // than a voxel apart.
  EXPECT_GT(s.meanIou("car", true), 0.6);
}

// The ground at an object's foot: a column an object's side stands in has a lowest run too thick or too
// uneven to be flat ([B] A2.3), so its ground returns were objects and joined the object's segment (a car 3 m
// from the station: 8,000 road returns). edge-band takes those within 2 cm of the ground beside them.
// Station seed 22, made after the band was chosen, off -> on: F1 0.9919 -> 0.9987 (P 0.9989 -> 0.9974, R
// 0.9849 -> 0.9999), mean instance IoU 0.818 -> 0.824, ARI 0.9771 -> 0.9754 (the feet of walls and poles,
// within 2 cm of the ground, leave their segments).
TEST(ColumnGround, GroundAtTheFootOfObjectsInThickColumns) {
  const auto tls = urbanStation(22);
  ColumnGroundParams off;
  off.edgeBand = 0;
  ColumnGroundResult r;
  const auto before = scoreColumns(tls.cloud, tls.labels, r, off);
  const auto segmentsBefore =
      eval::evaluateSegments(tls.labels, r.segment, eval::kSemanticKittiMinInstancePoints);
  const auto after = scoreColumns(tls.cloud, tls.labels, r, ColumnGroundParams{});
  const auto segmentsAfter =
      eval::evaluateSegments(tls.labels, r.segment, eval::kSemanticKittiMinInstancePoints);
  std::printf(
      "urban station seed 22: edge band off F1 %.4f (P %.4f R %.4f), IoU %.3f, ARI %.4f; on F1 %.4f (P %.4f "
      "R "
      "%.4f), IoU %.3f, ARI %.4f\n",
      before.f1(), before.precision(), before.recall(), segmentsBefore.meanIou,
      segmentsBefore.adjustedRandIndex, after.f1(), after.precision(), after.recall(), segmentsAfter.meanIou,
      segmentsAfter.adjustedRandIndex);
  EXPECT_GT(after.recall(), before.recall() + 0.005);
  EXPECT_GT(after.precision(), before.precision() - 0.003);
  EXPECT_GT(segmentsAfter.meanIou, segmentsBefore.meanIou);
  EXPECT_GT(segmentsAfter.adjustedRandIndex, segmentsBefore.adjustedRandIndex - 0.005);
}

// The scan-link settings of configs/tls.toml's [segment] table, as `sieve --sensor tls segment` uses them.
ScanLinkParams tlsPresetScanLinks() {
  const SensorModel tls = loadSensorPreset("tls");
  return scanSegmentationParamsFor(&tls).columns.scanLinks;
}

// The tls preset's scan links (scan_links.h) join the strips of a car side seen at a grazing angle, and must
// not merge what [B] keeps apart: no class may lose IoU. Seed 23 has a person beside a tree that a line test
// without the spacing check merges. Measured near / far cars, [B] -> links: coarse 0.3 deg x 0.15 deg station
// seed 21 0.71 / 0.47 -> 0.93 / 0.62, seed 23 0.69 / 0.42 -> 0.85 / 0.54 (a bonnet unseen at grazing
// incidence leaves a car's front apart); the default 0.2 deg x 0.1 deg station, seed 21, 0.75 / 0.49 -> 0.92
// / 0.64.
TEST(ColumnGround, ScanLinksJoinGrazingSurfacesAndKeepObjectsApart) {
  struct Case {
    std::uint64_t seed;
    double azimuthStepDeg, elevationStepDeg, nearCarFloor;
  };
  for (const Case c : {Case{21, 0.3, 0.15, 0.9}, Case{23, 0.3, 0.15, 0.82}, Case{21, 0.2, 0.1, 0.9}}) {
    const auto tls = urbanStation(c.seed, c.azimuthStepDeg, c.elevationStepDeg);
    ColumnGroundParams linked;
    linked.scanLinks = tlsPresetScanLinks();
    const auto base = scoreStation(tls, {}, "urban station, [B]");
    const auto with = scoreStation(tls, linked, "urban station, scan links");
    const std::string what =
        "seed " + std::to_string(c.seed) + ", " + std::to_string(c.azimuthStepDeg) + " deg";
    EXPECT_GT(with.meanIou("car", true), c.nearCarFloor) << what;
    EXPECT_GT(with.meanIou("car", true), base.meanIou("car", true) + 0.1) << what;
    EXPECT_GT(with.meanIou("car", false), base.meanIou("car", false) + 0.08) << what;
    for (const auto& [key, v] : base.byClass) {
      if (key.first == "car") continue;
      EXPECT_GT(with.meanIou(key.first, key.second), base.meanIou(key.first, key.second) - 0.01)
          << key.first << (key.second ? " near, " : " far, ") << what;
    }
    EXPECT_GE(with.adjustedRandIndex, base.adjustedRandIndex - 0.005) << what;
  }
}

// A car 30-40 m from the station seen end on: its rear face and, 1.3 m behind it with no return on the boot
// lid between, its cabin. scan-link-setback (line_runs.h) joins them. Station seed 22 (made after the
// choice), 0.2 deg x 0.1 deg, setback off -> on: cars beyond 20 m 0.724 -> 0.904 (all cars 0.863 -> 0.941
// with `sieve --sensor tls segment`); nothing else moves.
TEST(ColumnGround, ScanLinksJoinCabinsSetBackAboveTheirCars) {
  const auto tls = urbanStation(22, 0.2, 0.1);
  ColumnGroundParams off, on;
  on.scanLinks = tlsPresetScanLinks();
  off.scanLinks = on.scanLinks;
  off.scanLinks.setback = 0;
  const auto before = scoreStation(tls, off, "urban station seed 22, no set-back links");
  const auto after = scoreStation(tls, on, "urban station seed 22, set-back links");
  EXPECT_GT(after.meanIou("car", false), before.meanIou("car", false) + 0.1);
  for (const auto& [key, v] : before.byClass) {
    if (key.first == "car") continue;
    EXPECT_GT(after.meanIou(key.first, key.second), before.meanIou(key.first, key.second) - 0.005)
        << key.first << (key.second ? " near" : " far");
  }
  EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex - 0.001);
}

TEST(ColumnGround, GroundUnderTheRopeAndOverhangsStayAbove) {
  // The park's rope crosses the path 2.4 m up: the ground under it is ground, the rope is not. The rope's
  // instance holds its two posts too, whose feet stand in the ground's band: the rope is what lies more than
  // 1 m above its lowest return.
  const auto tls = parkStation(33, 40, 0.3, 0.2);
  ColumnGroundResult r;
  segmentByColumns(tls.cloud, {}, r);
  float ropeFoot = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < tls.cloud.size(); ++i)
    if ((tls.labels[i] & 0xFFFF) == 51) ropeFoot = std::min(ropeFoot, tls.cloud.points[i].z);
  std::size_t rope = 0, ropeGround = 0, canopy = 0, canopyGround = 0;
  for (std::size_t i = 0; i < tls.cloud.size(); ++i) {
    const std::uint16_t id = tls.labels[i] & 0xFFFF;
    if (id == 51 && tls.cloud.points[i].z > ropeFoot + 1.0f) {
      ++rope;
      ropeGround += r.classification[i] == 2;
    }
    if (id == 70) {
      ++canopy;
      canopyGround += r.classification[i] == 2;
    }
  }
  EXPECT_GT(rope, 0u);
  EXPECT_EQ(ropeGround, 0u);
  EXPECT_LT(double(canopyGround), 0.01 * double(canopy) + 1);
}

TEST(ColumnGround, SegmentsEqualBruteForceVoxelComponents) {
  const auto scan = spinningFrame("urban", 34);
  // [B]'s 26-adjacency (link-radius 1) and the wider link of sparse data (2).
  for (int radius : {1, 2}) {
    ColumnGroundParams params;
    params.minSegmentPoints = 1;
    params.linkRadius = radius;
    ColumnGroundResult r;
    segmentByColumns(scan.cloud, params, r);
    // Reference: every non-ground point's voxel, components of voxels within `radius` on each axis, with a
    // plain map and BFS.
    const double res = params.resolution;
    std::map<std::array<int, 3>, std::vector<std::size_t>> voxels;
    for (std::size_t i = 0; i < scan.cloud.size(); ++i) {
      if (r.classification[i] != 1) continue;
      const auto& p = scan.cloud.points[i];
      voxels[{int(std::floor(p.x / res)), int(std::floor(p.y / res)), int(std::floor(p.z / res))}].push_back(
          i);
    }
    std::map<std::array<int, 3>, int> component;
    int next = 0;
    for (const auto& [key, points] : voxels) {
      if (component.count(key)) continue;
      std::vector<std::array<int, 3>> stack = {key};
      component[key] = ++next;
      while (!stack.empty()) {
        auto k = stack.back();
        stack.pop_back();
        for (int dx = -radius; dx <= radius; ++dx)
          for (int dy = -radius; dy <= radius; ++dy)
            for (int dz = -radius; dz <= radius; ++dz) {
              std::array<int, 3> o = {k[0] + dx, k[1] + dy, k[2] + dz};
              if (!voxels.count(o) || component.count(o)) continue;
              component[o] = next;
              stack.push_back(o);
            }
      }
    }
    // Equal up to relabelling: a bijection between reference components and segment ids.
    std::map<int, std::set<std::uint32_t>> toOurs;
    std::map<std::uint32_t, std::set<int>> toReference;
    for (const auto& [key, points] : voxels)
      for (std::size_t i : points) {
        toOurs[component[key]].insert(r.segment[i]);
        toReference[r.segment[i]].insert(component[key]);
      }
    for (const auto& [ref, ours] : toOurs)
      EXPECT_EQ(ours.size(), 1u) << "radius " << radius << ", component " << ref;
    for (const auto& [ours, refs] : toReference)
      EXPECT_EQ(refs.size(), 1u) << "radius " << radius << ", segment " << ours;
    EXPECT_GT(toOurs.size(), 20u);
  }
}

TEST(ColumnGround, KittiFrame) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  const PointCloud cloud = io::readCloud(dataFile);
  const auto labels =
      io::readSemanticKittiLabels(test::dataDir() + "/kitti00/000000.label", (long long)cloud.size());
  ColumnGroundResult r;
  segmentByColumns(cloud, {}, r);
  std::vector<bool> predicted(cloud.size());
  for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
  const double f1 = eval::scoreGround(predicted, eval::groundTruthFromLabels(
                                                     labels, eval::GroundProtocol::PatchworkPlusPlus))
                        .f1();
  std::printf("KITTI 00/000000 voxel-column F1 %.4f (Patchwork++ protocol)\n", f1);
  EXPECT_GT(f1, 0.985);  // measured 0.9903; Patchwork++ 0.9908
}

TEST(ColumnGround, DegenerateInput) {
  ColumnGroundResult r;
  PointCloud empty;
  segmentByColumns(empty, {}, r);
  EXPECT_TRUE(r.classification.empty());
  PointCloud one;
  one.points.assign(50, Point3f{1.01f, 2.02f, 0.05f});  // all points in one voxel
  segmentByColumns(one, {}, r);
  EXPECT_EQ(r.stats.voxels, 1u);
  EXPECT_EQ(r.classification[0], 2);  // a single flat cell is the ground
  ColumnGroundParams bad;
  bad.resolution = 0.0;
  EXPECT_THROW(segmentByColumns(one, bad, r), UsageError);
  bad.resolution = 1e-4;
  EXPECT_THROW(segmentByColumns(one, bad, r), UsageError);
  PointCloud wide;
  wide.points = {{0, 0, 0.5f}, {4.0e5f, 0, 0}};
  ColumnGroundParams fine;
  fine.resolution = 0.1;  // 4e6 voxels along x: beyond the 21-bit keys
  EXPECT_THROW(segmentByColumns(wide, fine, r), UsageError);
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

// The surface test on a synthetic airborne tile: a 20 deg slope keeps every column, a 2 m x 2 m shrub top
// 0.3 m above the slope (flat, and within the 0.4 m height threshold, so [B]'s partitions take it in)
// leaves the ground.
TEST(ColumnGround, SurfaceTestRemovesShrubTopsAndKeepsSlopes) {
  const double slope = std::tan(20.0 * kPi / 180.0);
  PointCloud tile;
  std::vector<bool> shrub;
  for (double x = 0.05; x < 30; x += 0.25)
    for (double y = 0.05; y < 30; y += 0.25) {
      const bool onShrub = x > 14 && x < 16 && y > 14 && y < 16;
      tile.points.push_back({float(x), float(y), float(slope * x + (onShrub ? 0.3 : 0.0))});
      shrub.push_back(onShrub);
    }
  ColumnGroundParams params = test::airborneFlatColumnParams();
  ColumnGroundResult without, with;
  params.surfaceTolerance = 0;
  segmentByColumns(tile, params, without);
  params = test::airborneFlatColumnParams();
  segmentByColumns(tile, params, with);
  std::size_t shrubGroundWithout = 0, shrubGroundWith = 0, slopeLost = 0, shrubPoints = 0;
  for (std::size_t i = 0; i < tile.size(); ++i) {
    if (shrub[i]) {
      ++shrubPoints;
      shrubGroundWithout += without.classification[i] == 2;
      shrubGroundWith += with.classification[i] == 2;
    } else {
      slopeLost += without.classification[i] == 2 && with.classification[i] != 2;
    }
  }
  EXPECT_GT(shrubGroundWithout, shrubPoints / 2);  // [B] alone takes the shrub top in
  EXPECT_EQ(shrubGroundWith, 0u);
  EXPECT_EQ(slopeLost, 0u);
  EXPECT_GT(with.stats.surfaceRemovedColumns, 0u);
}

// The surface test's tolerance follows the terrain's own spread about its planes (surface-noise-factor): on
// a smooth 15 deg slope, shrub tops 8 cm up leave the ground, which a fixed 0.1 m tolerance keeps; on a slope
// with six times the noise the surface test leaves the ground be, where a fixed 0.05 m tolerance demotes
// part of it.
TEST(ColumnGround, SurfaceToleranceFollowsTheTerrainsSpread) {
  const double slope = std::tan(15.0 * kPi / 180.0);
  auto makeTile = [&](double noise, std::vector<bool>& shrub) {
    std::mt19937 random(7);
    std::normal_distribution<double> gauss(0.0, noise);
    PointCloud tile;
    shrub.clear();
    for (double x = 0.05; x < 40; x += 0.25)
      for (double y = 0.05; y < 40; y += 0.25) {
        const bool onShrub = std::fmod(x, 8.0) > 3 && std::fmod(x, 8.0) < 4.5 && std::fmod(y, 8.0) > 3 &&
                             std::fmod(y, 8.0) < 4.5;
        tile.points.push_back(
            {float(x), float(y), float(slope * x + (onShrub ? 0.08 : 0.0) + gauss(random))});
        shrub.push_back(onShrub);
      }
    return tile;
  };
  struct Outcome {
    double shrubGround = 0, slopeLost = 0, tolerance = 0;
  };
  auto run = [](const PointCloud& tile, const std::vector<bool>& shrub, double tolerance, double factor) {
    ColumnGroundParams params = test::airborneFlatColumnParams();
    params.surfaceTolerance = tolerance;
    params.surfaceNoiseFactor = factor;
    ColumnGroundResult r;
    segmentByColumns(tile, params, r);
    std::size_t shrubPoints = 0, shrubGround = 0, slopePoints = 0, slopeLost = 0;
    for (std::size_t i = 0; i < tile.size(); ++i) {
      const bool ground = r.classification[i] == 2;
      if (shrub[i]) {
        ++shrubPoints;
        shrubGround += ground;
      } else {
        ++slopePoints;
        slopeLost += !ground;
      }
    }
    return Outcome{double(shrubGround) / double(shrubPoints), double(slopeLost) / double(slopePoints),
                   r.stats.surfaceTolerance};
  };
  std::vector<bool> smoothShrubs, noisyShrubs;
  const PointCloud smooth = makeTile(0.01, smoothShrubs), noisy = makeTile(0.06, noisyShrubs);
  const Outcome smoothAdaptive = run(smooth, smoothShrubs, 0.05, 2.5),
                smoothFixed = run(smooth, smoothShrubs, 0.1, 0);
  const Outcome noisyAdaptive = run(noisy, noisyShrubs, 0.05, 2.5),
                noisyFixed = run(noisy, noisyShrubs, 0.05, 0), noisyOff = run(noisy, noisyShrubs, 0, 0);
  std::printf(
      "smooth: shrub tops ground %.3f adaptive (tolerance %.3f m) / %.3f fixed 0.1 m; noisy: slope lost %.4f "
      "adaptive (tolerance %.3f m) / %.4f fixed 0.05 m / %.4f without the surface test\n",
      smoothAdaptive.shrubGround, smoothAdaptive.tolerance, smoothFixed.shrubGround, noisyAdaptive.slopeLost,
      noisyAdaptive.tolerance, noisyFixed.slopeLost, noisyOff.slopeLost);
  // Measured: smooth, shrub tops ground 0.126 (tolerance 0.050 m, the floor) against 1.000 with a fixed 0.1
  // m; noisy (tolerance 0.080 m), slope points lost 0.0483 against 0.0918 with a fixed 0.05 m and 0.0457
  // without the surface test (the rest is the flat and ground-band tests on 6 cm noise).
  EXPECT_LT(smoothAdaptive.shrubGround, 0.25);
  EXPECT_GT(smoothFixed.shrubGround, 0.8);
  EXPECT_LT(smoothAdaptive.slopeLost, 0.01);
  EXPECT_LT(noisyAdaptive.slopeLost - noisyOff.slopeLost, 0.01);
  EXPECT_GT(noisyFixed.slopeLost - noisyOff.slopeLost, 0.03);
  EXPECT_GT(noisyAdaptive.tolerance, 0.07);  // above the 0.05 m floor the smooth slope keeps
}

// The airborne preset's densification off the forest: simulated airborne tiles of the town (buildings wider
// than a seed cell, whose roofs densification grows until the raised-patch test drops them), the farmland and
// the park, seed 6 (densification was built on seed 5's tiles). Measured, total error flat columns ->
// densification without the patch test -> with it: seed 5 urban 1.10 -> 2.64 -> 0.56 %, rural 3.83 -> 2.50
// -> 2.50 %, park 4.32 -> 1.70 -> 1.70 %; seed 6 urban 1.54 -> 2.20 -> 0.72 %, rural 3.78 -> 2.42 -> 2.42 %,
// park 4.27 -> 1.77 -> 1.77 %. Under the sanitizers the town alone.
TEST(ColumnGround, AirbornePresetOnTownFarmlandAndPark) {
#ifdef SIEVE_SHORT_QUALITY_TESTS
  const std::vector<const char*> kinds = {"urban"};
#else
  const std::vector<const char*> kinds = {"urban", "rural", "park"};
#endif
  for (const char* kind : kinds) {
    sim::SceneOptions so;
    so.kind = kind;
    so.seed = 6;
    so.speed = 0;
    so.extent = 80;
    so.terrainCell = 0.5;
    const sim::Scene scene = sim::generateScene(so);
    sim::RayCaster caster(scene);
    const auto als = sim::simulateAirborneScan(scene, caster, sim::AirborneOptions{}, 6);
    const auto truth = eval::groundTruthFromClasses(als.truthClass);
    auto score = [&](const ColumnGroundParams& params) {
      ColumnGroundResult r;
      segmentByColumns(als.cloud, params, r);
      std::vector<bool> predicted(als.cloud.size());
      for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
      return eval::scoreGround(predicted, truth);
    };
    ColumnGroundParams noPatchTest = test::airborneColumnParams();
    noPatchTest.densify.patchRise = 0;
    const auto columns = score(test::airborneFlatColumnParams()), unpatched = score(noPatchTest),
               preset = score(test::airborneColumnParams());
    std::printf(
        "airborne %s seed 6: total error flat columns %.4f, densification without the patch test %.4f, "
        "with it %.4f (P %.4f R %.4f)\n",
        kind, columns.totalError(), unpatched.totalError(), preset.totalError(), preset.precision(),
        preset.recall());
    EXPECT_LT(preset.totalError(), columns.totalError()) << kind;
    EXPECT_LE(preset.totalError(), unpatched.totalError()) << kind;
    EXPECT_GT(preset.precision(), 0.99) << kind;
  }
}

TEST(ColumnGround, AirborneSimulatedHillsAndRealTile) {
  const auto als = test::forestHillsTile(35);
  ColumnGroundResult r;
  segmentByColumns(als.cloud, test::airborneColumnParams(), r);
  std::vector<bool> predicted(als.cloud.size());
  for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
  const auto hills = eval::scoreGround(predicted, eval::groundTruthFromClasses(als.truthClass));
  std::printf("simulated forest-hills (4 pts/m^2): F1 %.4f, total error %.4f\n", hills.f1(),
              hills.totalError());
  // Measured F1 0.9979, total error 0.0012 (the voxel columns alone: F1 0.9989, 0.0007; 0.0063 without their
  // slope-following join).
  EXPECT_GT(hills.f1(), 0.995);
  const std::string megaplot = test::dataDir() + "/als/Megaplot.las";
  if (test::dataDir().empty() || !std::filesystem::exists(megaplot))
    GTEST_SKIP() << "real data absent: als/Megaplot.las";
  const PointCloud tile = io::readCloud(megaplot);
  segmentByColumns(tile, test::airborneColumnParams(), r);
  predicted.assign(tile.size(), false);
  for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
  const auto real = eval::scoreGround(predicted, eval::groundTruthFromClasses(tile.classification));
  std::printf("Megaplot.las: total error %.4f, kappa %.4f\n", real.totalError(), real.kappa());
  // Measured 0.0111 (the voxel columns alone 0.0185; 0.0293 in session 8, with a fixed 0.1 m surface
  // tolerance over 1.5 m; 0.0414 without the surface test); data/README.md's CSF 0.024 best-tuned, 0.0405
  // with defaults.
  EXPECT_LT(real.totalError(), 0.014);
}

// The slope-following join (join-slope-radius, ours) on a forest-hills tile of a seed no parameter was
// chosen on: across the gaps trunks and shrubs leave on 10-20 deg slopes, [B]'s test of two elevations takes
// the terrain's own rise for a step, and the ground beyond stays out.
TEST(ColumnGround, SlopeFollowingJoinOnHeldOutHills) {
  const auto als = test::forestHillsTile(70);
  const auto truth = eval::groundTruthFromClasses(als.truthClass);
  auto score = [&](double joinSlopeRadius) {
    ColumnGroundParams params = test::airborneFlatColumnParams();
    params.joinSlopeRadius = joinSlopeRadius;
    ColumnGroundResult r;
    segmentByColumns(als.cloud, params, r);
    std::vector<bool> predicted(als.cloud.size());
    for (std::size_t i = 0; i < predicted.size(); ++i) predicted[i] = r.classification[i] == 2;
    return eval::scoreGround(predicted, truth);
  };
  const auto without = score(0), with = score(4);
  std::printf("forest-hills seed 70: total error %.4f -> %.4f, recall %.4f -> %.4f, precision %.4f -> %.4f\n",
              without.totalError(), with.totalError(), without.recall(), with.recall(), without.precision(),
              with.precision());
  // Measured: total error 0.0072 -> 0.0020, recall 0.9771 -> 0.9939, precision 0.9997 -> 0.9996.
  EXPECT_LT(with.totalError(), 0.5 * without.totalError());
  EXPECT_GT(with.recall(), without.recall() + 0.01);
  EXPECT_GT(with.precision(), without.precision() - 0.001);
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

// Megaplot is height-normalised (its ground is at z = 0), so a bare height threshold already scores well on
// it. Warped onto a synthetic hillside (a 14 deg plane plus rolling relief: slopes of 7-21 deg), the same
// threshold collapses while the voxel columns must keep their score.
TEST(ColumnGround, AirborneTileWarpedOntoHills) {
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  PointCloud tile = io::readCloud(dataFile);
  std::vector<float> flatZ(tile.size());
  for (std::size_t i = 0; i < tile.size(); ++i) flatZ[i] = tile.points[i].z;
  const auto [minSlope, maxSlope] = test::warpOntoHills(tile);
  const auto truth = eval::groundTruthFromClasses(tile.classification);
  ColumnGroundResult r;
  const ColumnGroundParams params = test::airborneColumnParams();
  segmentByColumns(tile, params, r);
  std::vector<bool> predicted(tile.size()), threshold(tile.size()), thresholdFlat(tile.size());
  double minZ = 1e9;
  for (const auto& p : tile.points) minZ = std::min(minZ, double(p.z));
  for (std::size_t i = 0; i < tile.size(); ++i) {
    predicted[i] = r.classification[i] == 2;
    threshold[i] = tile.points[i].z < minZ + 0.5;  // the height threshold that works on the flat tile...
    thresholdFlat[i] = flatZ[i] + tile.origin[2] < 0.5;
  }
  const auto warped = eval::scoreGround(predicted, truth);
  const auto bare = eval::scoreGround(threshold, truth), bareFlat = eval::scoreGround(thresholdFlat, truth);
  std::printf(
      "Megaplot warped (slopes %.0f-%.0f deg): als preset total error %.4f kappa %.4f (P %.3f R %.3f); "
      "a 0.5 m height threshold %.4f / %.4f (on the flat tile %.4f / %.4f)\n",
      minSlope, maxSlope, warped.totalError(), warped.kappa(), warped.precision(), warped.recall(),
      bare.totalError(), bare.kappa(), bareFlat.totalError(), bareFlat.kappa());
  // Measured with densification 0.0219 / 0.879, P 0.809, R 0.992 (flat tile 0.0111). The voxel columns alone:
  // 0.0367 / 0.785, P 0.776, R 0.836 (flat 0.0185 / 0.897): the slopes cost them recall (ground returns lie
  // in 1 column in 10: the ground is partitions of a few columns joined across gaps) and precision (low
  // vegetation within the ground band of sloping columns).
  EXPECT_LT(warped.totalError(), 0.025);
  EXPECT_GT(warped.kappa(), 0.85);
  EXPECT_LT(bare.kappa(), 0.1);  // ...finds nothing on the hills: the warp makes the test mean something
  EXPECT_GT(bareFlat.kappa(), 0.8);
}

}  // namespace
}  // namespace sieve

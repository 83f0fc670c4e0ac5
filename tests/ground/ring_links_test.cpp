// Ring links for the voxel segments of spinning-sensor frames (ground/ring_links.h) on simulated HDL-32E
// urban frames with exact truth instances.
#include <gtest/gtest.h>

#include <map>

#include "core/angles.h"
#include "core/config.h"
#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace sieve {
namespace {

// Mean instance IoU per SemanticKITTI class id.
std::map<int, double> iouByClass(const eval::SegmentScores& scores) {
  std::map<int, double> sum, count;
  for (const auto& s : scores.instances) {
    sum[s.semanticId] += s.iou;
    count[s.semanticId] += 1;
  }
  for (auto& [id, value] : sum) value /= count[id];
  return sum;
}

// Before and after, overall and for walls, cars, trees and poles.
void report(std::uint64_t seed, const eval::SegmentScores& before, const eval::SegmentScores& after) {
  const auto classBefore = iouByClass(before), classAfter = iouByClass(after);
  std::printf(
      "seed %d: ARI %.3f -> %.3f, mean IoU %.3f -> %.3f; wall %.2f -> %.2f, car %.2f -> %.2f, tree %.2f -> "
      "%.2f, pole %.2f -> %.2f\n",
      int(seed), before.adjustedRandIndex, after.adjustedRandIndex, before.meanIou, after.meanIou,
      classBefore.at(50), classAfter.at(50), classBefore.at(10), classAfter.at(10), classBefore.at(70),
      classAfter.at(70), classBefore.at(80), classAfter.at(80));
}

// The rings of an HDL-32E lie 0.5 m and more apart on a wall 20 m away: voxel adjacency cuts walls, cars and
// trees into their rings. Measured (seeds 41 / 42, one frame each; session 8, with the grazing lines, beam
// gaps and set-back links on): mean instance IoU 0.70 / 0.65 -> 0.89 / 0.86; walls 0.53 / 0.50 -> 0.75 /
// 0.78, cars 0.77 / 0.68 -> 0.96 / 0.84, trees 0.65 / 0.51 -> 0.93 / 0.96, poles 0.92 / 0.78 -> 0.97 / 0.95
// (the angle test keeps them off the walls behind them); ARI 0.867 / 0.947 -> 0.880 / 0.943.
TEST(RingLinks, JoinWallsCarsAndTreesAcrossRingsAndKeepPolesApart) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  for (std::uint64_t seed : {41u, 42u}) {
    const sim::SimulatedScan scan = test::simulateDriveFrame(sensor, seed);

    ColumnGroundParams params;
    params.linkRadius = 2;  // the hdl32e preset's
    ColumnGroundResult without, with;
    segmentByColumns(scan.cloud, params, without);
    RingLinkParams ring;
    ring.distance = 1.5;
    RingLinkScratch scratch;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
    findRingLinks(scan.cloud, organiseScan(scan.cloud, sensor, "sim"), sensor, ring, scratch, links);
    ASSERT_GT(links.size(), scan.cloud.size() / 4);
    segmentByColumns(scan.cloud, params, with, &links);
    // Ground is the same: links only join segments.
    EXPECT_EQ(with.classification, without.classification);

    const auto before =
        eval::evaluateSegments(scan.labels, without.segment, eval::kSemanticKittiMinInstancePoints);
    const auto after =
        eval::evaluateSegments(scan.labels, with.segment, eval::kSemanticKittiMinInstancePoints);
    const auto classBefore = iouByClass(before), classAfter = iouByClass(after);
    report(seed, before, after);
    EXPECT_GT(after.meanIou, before.meanIou + 0.1) << seed;
    EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex - 0.005) << seed;
    EXPECT_GT(classAfter.at(50), classBefore.at(50) + 0.1) << seed;   // walls
    EXPECT_GT(classAfter.at(10), classBefore.at(10)) << seed;         // cars
    EXPECT_GE(classAfter.at(80), classBefore.at(80) - 0.01) << seed;  // poles stay apart
  }
}

// Sparse rings lie farther apart than ring-link-distance on a wall or a trunk 30 m away (a VLP-16's 2 deg: 1
// m; a VLP-32C's upper beams, up to 3 deg apart); a link across the rings may also reach
// ring-link-beam-gap-factor times the gap the two beams leave on a vertical surface at that range.
// Measured on scenes made after the factor was chosen (seeds 45 / 46), factor 0 -> 1.5, here (voxel-column
// ground): VLP-16 park mean IoU 0.678 -> 0.728 (trees 0.69 -> 0.75), VLP-32C urban 0.819 -> 0.849 (walls 0.62
// -> 0.75); with `sieve segment`'s range ground 0.797 -> 0.847 (trees 0.79 -> 0.84) and 0.897 -> 0.910 (walls
// 0.87 -> 0.92); ARI no lower.
// The voxel segments of a simulated frame (link radius 2, the presets') with the given ring links (distance
// 1.5 m, the presets'), scored against its truth instances.
eval::SegmentScores scoreWithRingLinks(const sim::SimulatedScan& scan, const SensorModel& sensor,
                                       RingLinkParams ring) {
  ring.distance = 1.5;
  ColumnGroundParams params;
  params.linkRadius = 2;
  RingLinkScratch scratch;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
  findRingLinks(scan.cloud, organiseScan(scan.cloud, sensor, "sim"), sensor, ring, scratch, links);
  ColumnGroundResult result;
  segmentByColumns(scan.cloud, params, result, &links);
  return eval::evaluateSegments(scan.labels, result.segment, eval::kSemanticKittiMinInstancePoints);
}

TEST(RingLinks, SparseRingsJoinAcrossTheirBeamGaps) {
  struct Case {
    const char* kind;
    const char* sensorName;
    std::uint64_t seed;
    int semanticId;  // the class that gains
  };
  for (const Case& c : {Case{"park", "vlp16", 45, 70}, Case{"urban", "vlp32c", 46, 50}}) {
    const SensorModel sensor = loadSensorPreset(c.sensorName);
    const sim::SimulatedScan scan = test::simulateDriveFrame(sensor, c.seed, c.kind);
    RingLinkParams off, on;
    off.beamGapFactor = 0;
    on.beamGapFactor = 1.5;
    const auto before = scoreWithRingLinks(scan, sensor, off), after = scoreWithRingLinks(scan, sensor, on);
    const double classBefore = iouByClass(before).at(c.semanticId),
                 classAfter = iouByClass(after).at(c.semanticId);
    std::printf("%s %s seed %d: ARI %.4f -> %.4f, mean IoU %.3f -> %.3f, class %d %.3f -> %.3f\n",
                c.sensorName, c.kind, int(c.seed), before.adjustedRandIndex, after.adjustedRandIndex,
                before.meanIou, after.meanIou, c.semanticId, classBefore, classAfter);
    EXPECT_GT(after.meanIou, before.meanIou + 0.01) << c.sensorName;
    EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex - 0.002) << c.sensorName;
    EXPECT_GT(classAfter, classBefore + 0.02) << c.sensorName;
  }
}

// A car seen end on 30-40 m away shows its rear face and, 1.4 m behind it with no return on the boot lid
// between, its cabin: to the angle test that is a car in front of a wall. ring-link-setback joins the two
// when the upper run along its ring is no wider than the lower one and their ends agree (line_runs.h).
// HDL-64E urban seed 47 (made after the choice), off -> on: cars 0.929 -> 0.969 here (voxel-column ground),
// 0.921 -> 0.955 with `sieve segment`; ARI unchanged.
TEST(RingLinks, CabinsSetBackAboveTheirCarsJoinThem) {
  const SensorModel sensor = loadSensorPreset("hdl64e");
  const sim::SimulatedScan scan = test::simulateDriveFrame(sensor, 47);
  RingLinkParams off, on;
  off.setback = 0;
  on.setback = 2;
  const auto before = scoreWithRingLinks(scan, sensor, off), after = scoreWithRingLinks(scan, sensor, on);
  const double carsBefore = iouByClass(before).at(10), carsAfter = iouByClass(after).at(10);
  std::printf("hdl64e urban seed 47: ARI %.4f -> %.4f, mean IoU %.3f -> %.3f, cars %.3f -> %.3f\n",
              before.adjustedRandIndex, after.adjustedRandIndex, before.meanIou, after.meanIou, carsBefore,
              carsAfter);
  EXPECT_GT(carsAfter, carsBefore + 0.01);
  EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex - 0.001);
}

// A pole 5 m in front of a surface, seen by an HDL-32E; the surface lies `wallDistance(dx, dy)` along each
// horizontal ray direction. Points of the pole are marked in isPole.
template <typename WallDistance>
PointCloud poleInFrontOf(const SensorModel& sensor, WallDistance wallDistance, std::vector<int>& isPole) {
  PointCloud cloud;
  const double poleX = 5, poleRadius = 0.15;
  const int columns = 1080;
  for (int r = 0; r < sensor.rings; ++r) {
    const double elevation = sensor.elevationDeg[std::size_t(r)] * kPi / 180.0;
    for (int c = 0; c < columns; ++c) {
      const double azimuth = (c - columns / 2) * 2 * kPi / columns;
      if (std::abs(azimuth) > 0.5) continue;  // the wall spans +-28 deg
      const double dx = std::cos(elevation) * std::cos(azimuth), dy = std::cos(elevation) * std::sin(azimuth),
                   dz = std::sin(elevation);
      // The pole: the vertical cylinder about (poleX, 0), hit from outside.
      const double a = dx * dx + dy * dy, b = -2 * poleX * dx, q = poleX * poleX - poleRadius * poleRadius;
      const double disc = b * b - 4 * a * q;
      double t = disc >= 0 ? (-b - std::sqrt(disc)) / (2 * a) : -1;
      const bool pole = t > 0 && std::abs(t * dz) < 3;
      if (!pole) t = wallDistance(dx, dy);
      if (std::abs(t * dz) > 3) continue;  // above or below the wall
      cloud.points.push_back({float(t * dx), float(t * dy), float(t * dz)});
      cloud.ring.push_back(std::uint16_t(r));
      isPole.push_back(pole);
    }
  }
  cloud.intensity.assign(cloud.size(), 0.0f);
  return cloud;
}

// Voxel segments of a synthetic cloud without ground (linkRadius voxels), with the given ring links.
ColumnGroundResult segmentWithRingLinks(const PointCloud& cloud, const SensorModel& sensor,
                                        const RingLinkParams& ring, int linkRadius) {
  ColumnGroundParams params;
  params.noGround = true;
  params.linkRadius = linkRadius;
  RingLinkScratch scratch;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
  findRingLinks(cloud, organiseScan(cloud, sensor, "synthetic"), sensor, ring, scratch, links);
  ColumnGroundResult result;
  segmentByColumns(cloud, params, result, &links);
  return result;
}

struct PoleAndWall {
  std::size_t wallSegments = 0;
  bool poleApart = false;
};

PoleAndWall segmentPoleAndWall(const PointCloud& cloud, const std::vector<int>& isPole,
                               const SensorModel& sensor, double shadowDistance) {
  RingLinkParams ring;
  ring.distance = 1.5;
  ring.shadowDistance = shadowDistance;
  const ColumnGroundResult result = segmentWithRingLinks(cloud, sensor, ring, 2);
  std::map<std::uint32_t, int> wall, pole;
  for (std::size_t i = 0; i < cloud.size(); ++i) (isPole[i] ? pole : wall)[result.segment[i]] += 1;
  PoleAndWall out;
  out.wallSegments = wall.size();
  out.poleApart = true;
  for (const auto& [id, count] : pole) out.poleApart &= id != 0 && !wall.count(id);
  return out;
}

// A wall 10 m away behind the pole: the pole's shadow on the wall is 0.6 m wide, wider than voxel adjacency
// or the ring links reach, so the wall came out as two segments. Shadow links join them and keep the pole
// apart.
TEST(RingLinks, ShadowLinksJoinAWallAcrossThePoleInFrontOfIt) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  std::vector<int> isPole;
  const PointCloud cloud = poleInFrontOf(
      sensor, [](double dx, double) { return 10 / dx; }, isPole);
  const PoleAndWall before = segmentPoleAndWall(cloud, isPole, sensor, 0),
                    after = segmentPoleAndWall(cloud, isPole, sensor, 3);
  EXPECT_EQ(before.wallSegments, 2u);  // cut by the shadow
  EXPECT_EQ(after.wallSegments, 1u);
  EXPECT_TRUE(before.poleApart);
  EXPECT_TRUE(after.poleApart);
}

// A building's corner 10 m away behind the pole, its facades at 45 deg to the line of sight (x = 10 + |y|):
// neither facade's line meets the other side, so only the corner test joins them.
TEST(RingLinks, ShadowLinksJoinTheFacadesOfACornerBehindThePole) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  std::vector<int> isPole;
  const PointCloud cloud = poleInFrontOf(
      sensor, [](double dx, double dy) { return 10 / (dx - std::abs(dy)); }, isPole);
  const PoleAndWall before = segmentPoleAndWall(cloud, isPole, sensor, 0),
                    after = segmentPoleAndWall(cloud, isPole, sensor, 3);
  EXPECT_EQ(before.wallSegments, 2u);
  EXPECT_EQ(after.wallSegments, 1u);
  EXPECT_TRUE(after.poleApart);
}

// A bus side along the street seen at 4-6 deg by an HDL-32E at 10 Hz (the plane y = 2 m, x 20-30 m, 4.2 m
// tall), and 2 m behind it the side of another vehicle in the same row (x 32-40 m): each ring's returns on
// the bus lie 0.6-1.3 m apart, beyond voxel adjacency (26 neighbours here), and at that grazing angle
// depth_clustering's beta is under its 10 deg: the largest piece held 17 of its 89 returns. The line test of
// the ring links joins all 89 (74 when both sides of a pair must continue the line: the returns at the ends
// have their other neighbour off the bus) and keeps the other vehicle apart (the gap is longer than
// ring-link-distance).
TEST(RingLinks, GrazingSurfacesJoinAlongTheirRings) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  PointCloud cloud;
  std::vector<int> side;  // 0 the bus, 1 the vehicle behind it
  const int columns = 2160;
  for (int r = 0; r < sensor.rings; ++r) {
    const double elevation = sensor.elevationDeg[std::size_t(r)] * kPi / 180.0;
    for (int c = 0; c < columns; ++c) {
      const double azimuth = c * 2 * kPi / columns;
      const double dx = std::cos(elevation) * std::cos(azimuth), dy = std::cos(elevation) * std::sin(azimuth),
                   dz = std::sin(elevation);
      if (dy <= 0 || dx <= 0) continue;
      const double t = 2.0 / dy, x = t * dx, z = t * dz;
      if (z < -1.7 || z > 2.5) continue;
      const int which = x >= 20 && x <= 30 ? 0 : x >= 32 && x <= 40 ? 1 : -1;
      if (which < 0) continue;
      cloud.points.push_back({float(x), 2.0f, float(z)});
      cloud.ring.push_back(std::uint16_t(r));
      side.push_back(which);
    }
  }
  cloud.intensity.assign(cloud.size(), 0.0f);
  auto segments = [&](double collinearTolerance, std::map<std::uint32_t, int>(&ids)[2]) {
    RingLinkParams ring;
    ring.distance = 1.5;
    ring.collinearTolerance = collinearTolerance;
    const ColumnGroundResult result = segmentWithRingLinks(cloud, sensor, ring, 1);
    for (std::size_t i = 0; i < cloud.size(); ++i) ids[side[i]][result.segment[i]] += 1;
  };
  std::map<std::uint32_t, int> before[2], after[2];
  segments(0, before);
  segments(0.03, after);
  auto largest = [](const std::map<std::uint32_t, int>& ids) {
    int most = 0;
    for (const auto& [id, count] : ids)
      if (id != 0) most = std::max(most, count);
    return most;
  };
  int bus = 0;
  for (const auto& [id, count] : after[0]) bus += count;
  std::printf(
      "bus side: %d returns, largest segment %d without the line test (%zu ids), %d with it (%zu ids)\n", bus,
      largest(before[0]), before[0].size(), largest(after[0]), after[0].size());
  EXPECT_LT(largest(before[0]), bus / 2);
  EXPECT_GT(largest(after[0]), bus * 9 / 10);
  for (const auto& [id, count] : after[1]) EXPECT_FALSE(id != 0 && after[0].count(id)) << "the two merged";
}

// Shadow links on simulated urban frames (seeds 41 / 42 as above). Measured (session 8): ARI 0.880 / 0.943 ->
// 0.969 / 0.978, mean instance IoU 0.886 / 0.864 -> 0.901 / 0.899, walls 0.75 / 0.78 -> 0.80 / 0.93; cars,
// trees and poles unchanged. The HDL-32E sample sequence in docs/ground.md: ARI 0.916 -> 0.968, walls 0.70 ->
// 0.84.
TEST(RingLinks, ShadowLinksJoinWhatObjectsInFrontCut) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  for (std::uint64_t seed : {41u, 42u}) {
    const sim::SimulatedScan scan = test::simulateDriveFrame(sensor, seed);
    RingLinkParams off, on;
    on.shadowDistance = 3;
    const auto before = scoreWithRingLinks(scan, sensor, off), after = scoreWithRingLinks(scan, sensor, on);
    const auto classBefore = iouByClass(before), classAfter = iouByClass(after);
    report(seed, before, after);
    EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex) << seed;
    EXPECT_GE(after.meanIou, before.meanIou - 0.005) << seed;
    EXPECT_GT(classAfter.at(50), classBefore.at(50) + 0.04) << seed;  // walls
    for (const int id : {10, 70, 80}) EXPECT_GE(classAfter.at(id), classBefore.at(id) - 0.02) << id;
  }
}

}  // namespace
}  // namespace sieve

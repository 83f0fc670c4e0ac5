// Ring links for the voxel segments of spinning-sensor frames (ground/ring_links.h) on simulated HDL-32E
// urban frames with exact truth instances.
#include <gtest/gtest.h>

#include <map>

#include "core/config.h"
#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"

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

// The rings of an HDL-32E lie 0.5 m and more apart on a wall 20 m away: voxel adjacency cuts walls, cars and
// trees into their rings. Measured (seeds 41 / 42, one frame each): mean instance IoU 0.70 / 0.64 -> 0.88 /
// 0.89; walls 0.53 / 0.50 -> 0.75 / 0.78, cars 0.75 / 0.66 -> 0.92 / 0.80, trees 0.65 / 0.51 -> 0.93 / 0.96,
// poles 0.92 / 0.80 -> 0.97 / 0.97 (the angle test keeps them off the walls behind them); ARI 0.878 / 0.950
// -> 0.888 / 0.952.
TEST(RingLinks, JoinWallsCarsAndTreesAcrossRingsAndKeepPolesApart) {
  const SensorModel sensor = loadSensorPreset("hdl32e");
  for (std::uint64_t seed : {41u, 42u}) {
    sim::SceneOptions so;
    so.kind = "urban";
    so.seed = seed;
    so.duration = 0.3;
    const sim::Scene scene = sim::generateScene(so);
    sim::RayCaster caster(scene);
    sim::SpinningOptions o;
    o.sensor = sensor;
    o.columns = sim::columnsForRate(o.sensor, 10);
    const sim::SimulatedScan scan = sim::simulateSpinningScan(scene, caster, o, 1, seed);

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
    std::printf(
        "seed %d: ARI %.3f -> %.3f, mean IoU %.3f -> %.3f; wall %.2f -> %.2f, car %.2f -> %.2f, tree %.2f "
        "-> %.2f, pole %.2f -> %.2f\n",
        int(seed), before.adjustedRandIndex, after.adjustedRandIndex, before.meanIou, after.meanIou,
        classBefore.at(50), classAfter.at(50), classBefore.at(10), classAfter.at(10), classBefore.at(70),
        classAfter.at(70), classBefore.at(80), classAfter.at(80));
    EXPECT_GT(after.meanIou, before.meanIou + 0.1) << seed;
    EXPECT_GE(after.adjustedRandIndex, before.adjustedRandIndex - 0.005) << seed;
    EXPECT_GT(classAfter.at(50), classBefore.at(50) + 0.1) << seed;   // walls
    EXPECT_GT(classAfter.at(10), classBefore.at(10)) << seed;         // cars
    EXPECT_GE(classAfter.at(80), classBefore.at(80) - 0.01) << seed;  // poles stay apart
  }
}

}  // namespace
}  // namespace sieve

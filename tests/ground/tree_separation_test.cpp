// Trees of a terrestrial forest plot told apart at their stems (tree_separation.h): simulated stations in a
// conifer stand whose crowns touch, scored per tree against the simulator's instances; other scenes keep
// their segments; the real pine plot comes apart into its trees.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "eval/metrics.h"
#include "ground/column_ground.h"
#include "io/cloud_io.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"
#include "support/test_support.h"

namespace sieve {
namespace {

sim::SimulatedScan station(const std::string& kind, std::uint64_t seed, double extent) {
  sim::SceneOptions so;
  so.kind = kind;
  so.seed = seed;
  so.speed = 0;
  so.extent = extent;
  const sim::Scene scene = sim::generateScene(so);
  sim::RayCaster caster(scene);
  sim::TerrestrialOptions t;
  t.azimuthStepDeg = 0.3;
  t.elevationStepDeg = 0.15;
  return sim::simulateTerrestrialScan(scene, caster, t, seed);
}

struct TreeScores {
  std::size_t trees = 0, atLeast08 = 0;
  double meanIou = 0;
};

// Trees: instances whose majority class is trunk or vegetation, of at least minPoints points.
TreeScores scoreTrees(const sim::SimulatedScan& scan, const std::vector<std::uint32_t>& segment,
                      std::size_t minPoints) {
  TreeScores t;
  for (const auto& i : eval::evaluateSegments(scan.labels, segment, minPoints).instances) {
    if (i.semanticId != 70 && i.semanticId != 71) continue;
    ++t.trees;
    t.meanIou += i.iou;
    t.atLeast08 += i.iou >= 0.8;
  }
  if (t.trees) t.meanIou /= double(t.trees);
  return t;
}

// Three stands (seeds the parameters were not chosen on but 41), one station each at 0.3 x 0.15 deg. The
// trees the station sees (1,000 points or more; farther ones show only slivers between the near stems, which
// voxel adjacency leaves in pieces). Measured, joined -> separated mean IoU: seed 41 0.699 -> 0.869 (52
// trees), 42 0.676 -> 0.871 (56), 43 0.535 -> 0.849 (55); of 2,000 points or more 0.89-0.91; of 300 or more
// 0.56-0.68 -> 0.74-0.80.
TEST(TreeSeparation, TouchingCrownsOfAStandSplitAtTheirStems) {
  for (std::uint64_t seed : {41u, 42u, 43u}) {
    const auto scan = station("forest", seed, 25);
    ColumnGroundParams joined, separated;
    separated.trees.separate = true;
    ColumnGroundResult a, b;
    segmentByColumns(scan.cloud, joined, a);
    segmentByColumns(scan.cloud, separated, b);
    const auto before = scoreTrees(scan, a.segment, 1000), after = scoreTrees(scan, b.segment, 1000);
    const auto seenLess = scoreTrees(scan, b.segment, 300);
    std::printf("  every tree of 300 points or more: %zu, separated mean IoU %.3f (%zu at 0.8 or more)\n",
                seenLess.trees, seenLess.meanIou, seenLess.atLeast08);
    std::printf(
        "forest station seed %llu: %zu trees of 1,000 points or more, mean IoU joined %.3f (%zu at 0.8 or "
        "more), separated %.3f (%zu); %zu stems in %zu segments split\n",
        static_cast<unsigned long long>(seed), after.trees, before.meanIou, before.atLeast08, after.meanIou,
        after.atLeast08, b.stats.trees.stems, b.stats.trees.segmentsSplit);
    EXPECT_GT(after.trees, 40u) << seed;
    EXPECT_GT(after.meanIou, 0.8) << seed;
    EXPECT_GT(after.meanIou, before.meanIou + 0.1) << seed;
    EXPECT_GT(double(after.atLeast08), 0.7 * double(after.trees)) << seed;
    EXPECT_GT(b.stats.trees.segmentsSplit, 2u) << seed;
  }
}

// Stations of the other scenes: a pole, a person or a tree standing apart is one stem, and posts joined by a
// wire or a rope have no crowns: nothing splits. Without the crown test urban seed 21 lost 0.011 of mean
// instance IoU (5 segments split) and park seed 33 0.015 (the rope's two posts); with it nothing splits, and
// the crown pieces joined to their trees lift them a little: 0.8229 -> 0.8255, 0.7291 -> 0.7311.
TEST(TreeSeparation, OtherScenesKeepTheirSegments) {
  for (const auto& [kind, seed] : {std::pair<std::string, std::uint64_t>{"urban", 21}, {"park", 33}}) {
    const auto scan = station(kind, seed, 40);
    ColumnGroundParams joined, separated;
    separated.trees.separate = true;
    ColumnGroundResult a, b;
    segmentByColumns(scan.cloud, joined, a);
    segmentByColumns(scan.cloud, separated, b);
    const auto before = eval::evaluateSegments(scan.labels, a.segment, eval::kSemanticKittiMinInstancePoints),
               after = eval::evaluateSegments(scan.labels, b.segment, eval::kSemanticKittiMinInstancePoints);
    std::printf("%s station seed %llu: mean instance IoU joined %.4f, separated %.4f (%zu segments split)\n",
                kind.c_str(), static_cast<unsigned long long>(seed), before.meanIou, after.meanIou,
                b.stats.trees.segmentsSplit);
    EXPECT_GT(after.meanIou, before.meanIou - 0.005) << kind;
    EXPECT_GT(after.adjustedRandIndex, before.adjustedRandIndex - 0.01) << kind;
  }
}

// The real pine plot (no truth): its 94,648 object points were one segment of 89,532; split at its stems, no
// segment holds more than 15 % of them and a dozen trees of 3,000 points or more stand apart.
TEST(TreeSeparation, PinePlotComesApartIntoItsTrees) {
  SIEVE_REQUIRE_DATA("tls/pine_plot.las");
  const PointCloud plot = io::readCloud(dataFile);
  ColumnGroundParams p;
  p.trees.separate = true;
  ColumnGroundResult r;
  segmentByColumns(plot, p, r);
  std::size_t objectPoints = 0, largest = 0, trees = 0;
  for (const auto c : r.classification) objectPoints += c == 1;
  for (const auto& s : r.segments) {
    largest = std::max(largest, s.points);
    trees += s.points >= 3000 && s.heightAboveGround > 8.0;
  }
  std::printf(
      "pine plot: %zu segments, largest %zu of %zu object points, %zu trees of 3,000 points or more\n",
      r.segments.size(), largest, objectPoints, trees);
  EXPECT_LT(double(largest), 0.15 * double(objectPoints));
  EXPECT_GE(trees, 10u);
}

}  // namespace
}  // namespace sieve

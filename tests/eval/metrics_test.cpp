// The evaluators against hand-computed cases.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "eval/metrics.h"

namespace sieve::eval {
namespace {

TEST(GroundMetrics, HandComputedConfusion) {
  // 3 TP, 1 FP, 2 FN, 4 TN, 1 not scored.
  std::vector<bool> predicted = {true, true, true, true, false, false, false, false, false, false, true};
  using G = GroundTruth;
  std::vector<GroundTruth> truth = {G::Ground,    G::Ground,    G::Ground,    G::NonGround,
                                    G::Ground,    G::Ground,    G::NonGround, G::NonGround,
                                    G::NonGround, G::NonGround, G::NotScored};
  BinaryConfusion c = scoreGround(predicted, truth);
  EXPECT_EQ(c.truePositive, 3u);
  EXPECT_EQ(c.falsePositive, 1u);
  EXPECT_EQ(c.falseNegative, 2u);
  EXPECT_EQ(c.trueNegative, 4u);
  EXPECT_EQ(c.notScored, 1u);
  EXPECT_DOUBLE_EQ(c.precision(), 0.75);
  EXPECT_DOUBLE_EQ(c.recall(), 0.6);
  EXPECT_NEAR(c.f1(), 2.0 / 3.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.iou(), 0.5);
  EXPECT_DOUBLE_EQ(c.accuracy(), 0.7);
  EXPECT_NEAR(c.totalError(), 0.3, 1e-12);
  // p_o = 0.7, p_e = 0.4 * 0.5 + 0.6 * 0.5 = 0.5 -> kappa = 0.4
  EXPECT_NEAR(c.kappa(), 0.4, 1e-12);
}

TEST(GroundMetrics, Protocols) {
  const std::vector<std::uint32_t> labels = {40, 72, 70, 70, 1, 0, 10, 48u | (5u << 16)};
  std::vector<Point3f> points(labels.size(), Point3f{0, 0, 0});
  points[2].z = -1.5f;  // low vegetation
  points[3].z = 0.5f;
  using G = GroundTruth;
  EXPECT_EQ(groundTruthFromLabels(labels, GroundProtocol::Exact),
            (std::vector<G>{G::Ground, G::Ground, G::NonGround, G::NonGround, G::NonGround, G::NotScored,
                            G::NonGround, G::Ground}));
  EXPECT_EQ(groundTruthFromLabels(labels, GroundProtocol::PatchworkPlusPlus),
            (std::vector<G>{G::Ground, G::Ground, G::NotScored, G::NotScored, G::NotScored, G::NotScored,
                            G::NonGround, G::Ground}));
  EXPECT_EQ(groundTruthFromLabels(labels, GroundProtocol::Patchwork, &points),
            (std::vector<G>{G::Ground, G::Ground, G::Ground, G::NonGround, G::NotScored, G::NotScored,
                            G::NonGround, G::Ground}));
  EXPECT_THROW(groundTruthFromLabels(labels, GroundProtocol::Patchwork), std::invalid_argument);
}

TEST(SegmentMetrics, AdjustedRandIndexHandCase) {
  // Contingency {2, 1, 1}: index 1, rows 2, columns 1, expected 1/3 -> (1 - 1/3) / (1.5 - 1/3) = 4/7.
  EXPECT_NEAR(adjustedRandIndex({0, 0, 1, 1}, {0, 0, 1, 2}), 4.0 / 7.0, 1e-12);
  EXPECT_DOUBLE_EQ(adjustedRandIndex({3, 3, 8, 8, 8}, {1, 1, 2, 2, 2}), 1.0);  // relabelling does not matter
  EXPECT_LT(adjustedRandIndex({0, 0, 0, 1, 1, 1}, {0, 1, 0, 1, 0, 1}), 0.0);   // worse than chance
}

TEST(SegmentMetrics, InstanceIou) {
  // Instance 1 (car): 4 points, segment 7 covers 3 of them plus 1 ground point -> IoU 3 / 5.
  // Instance 2 (pole): 2 points, segment 9 exactly -> IoU 1.
  const std::vector<std::uint32_t> labels = {
      10u | 1u << 16, 10u | 1u << 16, 10u | 1u << 16, 10u | 1u << 16, 80u | 2u << 16, 80u | 2u << 16, 40u};
  const std::vector<std::uint32_t> segments = {7, 7, 7, 0, 9, 9, 7};
  SegmentScores s = evaluateSegments(labels, segments);
  ASSERT_EQ(s.instances.size(), 2u);
  EXPECT_NEAR(s.instances[0].iou, 0.6, 1e-12);
  EXPECT_EQ(s.instances[0].semanticId, 10);
  EXPECT_DOUBLE_EQ(s.instances[1].iou, 1.0);
  EXPECT_NEAR(s.meanIou, 0.8, 1e-12);
  // With a 3-point minimum the pole is left out of the IoU (counted as ignored), not out of the ARI.
  const SegmentScores minimum = evaluateSegments(labels, segments, 3);
  ASSERT_EQ(minimum.instances.size(), 1u);
  EXPECT_EQ(minimum.instances[0].instance, 1u);
  EXPECT_EQ(minimum.ignoredInstances, 1u);
  EXPECT_NEAR(minimum.meanIou, 0.6, 1e-12);
  EXPECT_DOUBLE_EQ(minimum.adjustedRandIndex, s.adjustedRandIndex);
}

io::PoseSequence line(double step, int n) {
  io::PoseSequence s;
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m(0, 3) = step * k;
    s.poses.push_back(m);
  }
  return s;
}

TEST(PoseMetrics, RigidOffsetHasNoErrorAndScaleDriftIsTenPercent) {
  io::PoseSequence truth = line(1.0, 30);
  io::PoseSequence shifted = truth;
  Eigen::Matrix4d offset = Eigen::Matrix4d::Identity();
  offset.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  offset.topRightCorner<3, 1>() = Eigen::Vector3d(5, -2, 1);
  for (auto& p : shifted.poses) p = offset * p;
  PoseErrors e = evaluatePoses(shifted, truth);
  EXPECT_LT(e.ateRmse, 1e-9);
  for (const auto& r : e.relative) EXPECT_LT(r.translationPercent, 1e-9);
  PoseErrors drift = evaluatePoses(line(1.1, 30), truth);
  ASSERT_FALSE(drift.relative.empty());
  for (const auto& r : drift.relative) EXPECT_NEAR(r.translationPercent, 10.0, 1e-9) << r.segmentLength;
  EXPECT_NEAR(drift.pathLength, 29.0, 1e-12);
  EXPECT_THROW(evaluatePoses(line(1.0, 3), truth), std::invalid_argument);
}

}  // namespace
}  // namespace sieve::eval

// Scores of every later stage against the truth (issue 3): ground (binary confusion), poses (ATE, relative
// errors), segments (per-instance IoU, adjusted Rand index).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../io/poses.h"

namespace sieve::eval {

// ---- Ground ----

enum class GroundProtocol { Exact, PatchworkPlusPlus, Patchwork };
GroundProtocol groundProtocolFromName(const std::string& name);  // exact | patchworkpp | patchwork
const char* groundProtocolName(GroundProtocol protocol);

// Truth per point: ground, non-ground, or not scored.
enum class GroundTruth : std::uint8_t { NotScored, Ground, NonGround };

// From SemanticKITTI labels (lower 16 bits) under a protocol (docs/ground.md, "Measured"):
//   exact: ground ids {40 44 48 49 60 72} are ground, 0 is not scored, everything else (vegetation included)
//   is not ground; patchworkpp: as exact, but 70 (vegetation) and 1 (outlier) are not scored; patchwork: as
//   patchworkpp, but vegetation below z = -1.3 m (sensor frame) counts as ground, other vegetation not.
std::vector<GroundTruth> groundTruthFromLabels(const std::vector<std::uint32_t>& labels,
                                               GroundProtocol protocol,
                                               const std::vector<Point3f>* points = nullptr);
// From ASPRS classification: 2 ground, 0 not scored, the rest not ground.
std::vector<GroundTruth> groundTruthFromClasses(const std::vector<std::uint8_t>& classes);

struct BinaryConfusion {
  std::uint64_t truePositive = 0, falsePositive = 0, falseNegative = 0, trueNegative = 0, notScored = 0;
  BinaryConfusion& operator+=(const BinaryConfusion& o);
  std::uint64_t scored() const { return truePositive + falsePositive + falseNegative + trueNegative; }
  double precision() const;
  double recall() const;
  double f1() const;
  double iou() const;
  double accuracy() const;
  double totalError() const;  // (FP + FN) / scored, as in ISPRS filter tests
  double kappa() const;       // Cohen's kappa
};

// predictedGround[i]: the method called point i ground.
BinaryConfusion scoreGround(const std::vector<bool>& predictedGround, const std::vector<GroundTruth>& truth);

// ---- Poses ----

struct RelativeError {
  double segmentLength = 0;  // m
  std::size_t pairs = 0;
  double translationPercent = 0;  // mean |translation error| / length * 100
  double rotationDegPerMeter = 0;
};

struct PoseErrors {
  std::size_t frames = 0;
  double pathLength = 0;  // m, of the truth
  double ateRmse = 0;     // m, after the best rigid alignment of the positions
  double ateMax = 0;
  std::vector<RelativeError> relative;
};

// Throws std::invalid_argument when the sequences differ in length or are empty.
PoseErrors evaluatePoses(const io::PoseSequence& predicted, const io::PoseSequence& truth);

// ---- Segments ----

struct InstanceScore {
  std::uint32_t instance = 0;
  std::uint16_t semanticId = 0;  // the instance's majority class
  std::size_t points = 0;
  double iou = 0;  // with the predicted segment overlapping it most
};

struct SegmentScores {
  std::vector<InstanceScore> instances;  // the instances scored (at least minInstancePoints points)
  double adjustedRandIndex = 0;          // over all truth object points (instance > 0)
  double meanIou = 0;
  std::size_t predictedSegments = 0, truthInstances = 0;
  std::size_t ignoredInstances = 0;  // instances with fewer truth points than minInstancePoints
};

// The SemanticKITTI panoptic protocol scores only truth instances of at least 30 points (semantic-kitti-api,
// PanopticEval's min_points): an object hit by a handful of returns cannot be segmented by any method.
constexpr std::size_t kSemanticKittiMinInstancePoints = 30;

// labels: SemanticKITTI truth (class | instance << 16); segments: predicted ids (0 = none). Points whose
// truth instance is 0 (ground, stuff, no return) are left out. Instances with fewer than minInstancePoints
// truth points get no IoU (counted in ignoredInstances) but their points stay in the ARI.
SegmentScores evaluateSegments(const std::vector<std::uint32_t>& labels,
                               const std::vector<std::uint32_t>& segments, std::size_t minInstancePoints = 0);
// ARI of two labelings of the same items.
double adjustedRandIndex(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b);

}  // namespace sieve::eval

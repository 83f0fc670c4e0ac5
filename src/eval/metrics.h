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

// Which SemanticKITTI classes count as ground, and which are not scored (groundTruthFromLabels).
enum class GroundProtocol { Exact, PatchworkPlusPlus, Patchwork };
GroundProtocol groundProtocolFromName(const std::string& name);  // exact | patchworkpp | patchwork
const char* groundProtocolName(GroundProtocol protocol);         // the name groundProtocolFromName takes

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

// Points counted by prediction (positive: called ground, or the class scored) against truth. The ratios
// are 0 where their denominator is.
struct BinaryConfusion {
  std::uint64_t truePositive = 0, falsePositive = 0, falseNegative = 0, trueNegative = 0, notScored = 0;
  BinaryConfusion& operator+=(const BinaryConfusion& o);  // adds the counts (scans into a sequence)
  std::uint64_t scored() const { return truePositive + falsePositive + falseNegative + trueNegative; }
  double precision() const;   // TP / (TP + FP)
  double recall() const;      // TP / (TP + FN)
  double f1() const;          // 2 TP / (2 TP + FP + FN)
  double iou() const;         // TP / (TP + FP + FN)
  double accuracy() const;    // (TP + TN) / scored
  double totalError() const;  // (FP + FN) / scored, as in ISPRS filter tests
  double kappa() const;       // Cohen's kappa
};

// predictedGround[i]: the method called point i ground.
BinaryConfusion scoreGround(const std::vector<bool>& predictedGround, const std::vector<GroundTruth>& truth);

// ---- Poses ----

// The relative pose error over path segments of one length (KITTI odometry's protocol).
struct RelativeError {
  double segmentLength = 0;        // m
  std::size_t pairs = 0;           // frame pairs that far apart along the path
  double translationPercent = 0;   // mean |translation error| / length * 100
  double rotationDegPerMeter = 0;  // mean rotation error, deg per m of path
};

// A registered trajectory against the true one.
struct PoseErrors {
  std::size_t frames = 0;               // poses compared
  double pathLength = 0;                // m, of the truth
  double ateRmse = 0;                   // m, after the best rigid alignment of the positions
  double ateMax = 0;                    // m, the largest position error after that alignment
  std::vector<RelativeError> relative;  // per segment length: 1, 5, 10 m, and 100 .. 800 m on paths of 100 m+
};

// Throws std::invalid_argument when the sequences differ in length or are empty.
PoseErrors evaluatePoses(const io::PoseSequence& predicted, const io::PoseSequence& truth);

// ---- Segments ----

// One truth object and how well one segment covers it.
struct InstanceScore {
  std::uint32_t instance = 0;    // its SemanticKITTI instance id
  std::uint16_t semanticId = 0;  // the instance's majority class
  std::size_t points = 0;        // its truth points
  double iou = 0;                // with the predicted segment overlapping it most
};

// A segmentation scored against truth instances (evaluateSegments).
struct SegmentScores {
  std::vector<InstanceScore> instances;  // the instances scored (at least minInstancePoints points)
  double adjustedRandIndex = 0;          // over all truth object points (instance > 0)
  double meanIou = 0;                    // of the instances scored
  std::size_t predictedSegments = 0, truthInstances = 0;  // segments predicted; truth instances seen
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

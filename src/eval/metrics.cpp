#include "metrics.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

#include "../core/angles.h"
#include "../core/classes.h"

namespace sieve::eval {

GroundProtocol groundProtocolFromName(const std::string& name) {
  if (name == "exact") return GroundProtocol::Exact;
  if (name == "patchworkpp") return GroundProtocol::PatchworkPlusPlus;
  if (name == "patchwork") return GroundProtocol::Patchwork;
  throw std::invalid_argument("protocol must be exact, patchworkpp or patchwork");
}

const char* groundProtocolName(GroundProtocol protocol) {
  switch (protocol) {
    case GroundProtocol::Exact:
      return "exact";
    case GroundProtocol::PatchworkPlusPlus:
      return "patchworkpp";
    case GroundProtocol::Patchwork:
      return "patchwork";
  }
  return "exact";
}

std::vector<GroundTruth> groundTruthFromLabels(const std::vector<std::uint32_t>& labels,
                                               GroundProtocol protocol, const std::vector<Point3f>* points) {
  if (protocol == GroundProtocol::Patchwork && (!points || points->size() != labels.size()))
    throw std::invalid_argument("the patchwork protocol needs the points");
  std::vector<GroundTruth> truth(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint16_t id = std::uint16_t(labels[i] & 0xFFFFu);
    GroundTruth t;
    if (id == 0)
      t = GroundTruth::NotScored;
    else if (isGroundSemanticKitti(id))
      t = GroundTruth::Ground;
    else
      t = GroundTruth::NonGround;
    if (protocol != GroundProtocol::Exact) {
      if (id == 1) t = GroundTruth::NotScored;
      if (id == 70) {
        if (protocol == GroundProtocol::PatchworkPlusPlus)
          t = GroundTruth::NotScored;
        else
          t = (*points)[i].z < -1.3f ? GroundTruth::Ground : GroundTruth::NonGround;
      }
    }
    truth[i] = t;
  }
  return truth;
}

std::vector<GroundTruth> groundTruthFromClasses(const std::vector<std::uint8_t>& classes) {
  std::vector<GroundTruth> truth(classes.size());
  for (std::size_t i = 0; i < classes.size(); ++i)
    truth[i] = classes[i] == 0                          ? GroundTruth::NotScored
               : classes[i] == code(PointClass::Ground) ? GroundTruth::Ground
                                                        : GroundTruth::NonGround;
  return truth;
}

BinaryConfusion& BinaryConfusion::operator+=(const BinaryConfusion& o) {
  truePositive += o.truePositive;
  falsePositive += o.falsePositive;
  falseNegative += o.falseNegative;
  trueNegative += o.trueNegative;
  notScored += o.notScored;
  return *this;
}

namespace {
double ratio(double a, double b) {
  return b > 0 ? a / b : 0.0;
}
}  // namespace

double BinaryConfusion::precision() const {
  return ratio(double(truePositive), double(truePositive + falsePositive));
}
double BinaryConfusion::recall() const {
  return ratio(double(truePositive), double(truePositive + falseNegative));
}
double BinaryConfusion::f1() const {
  return ratio(2.0 * double(truePositive), double(2 * truePositive + falsePositive + falseNegative));
}
double BinaryConfusion::iou() const {
  return ratio(double(truePositive), double(truePositive + falsePositive + falseNegative));
}
double BinaryConfusion::accuracy() const {
  return ratio(double(truePositive + trueNegative), double(scored()));
}
double BinaryConfusion::totalError() const {
  return ratio(double(falsePositive + falseNegative), double(scored()));
}
double BinaryConfusion::kappa() const {
  const double n = double(scored());
  if (n == 0) return 0;
  const double observed = accuracy();
  const double predictedYes = double(truePositive + falsePositive) / n,
               actualYes = double(truePositive + falseNegative) / n;
  const double expected = predictedYes * actualYes + (1 - predictedYes) * (1 - actualYes);
  return expected < 1 ? (observed - expected) / (1 - expected) : 1.0;
}

BinaryConfusion scoreGround(const std::vector<bool>& predicted, const std::vector<GroundTruth>& truth) {
  if (predicted.size() != truth.size())
    throw std::invalid_argument("prediction and truth differ in point count");
  BinaryConfusion c;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    switch (truth[i]) {
      case GroundTruth::NotScored:
        ++c.notScored;
        break;
      case GroundTruth::Ground:
        ++(predicted[i] ? c.truePositive : c.falseNegative);
        break;
      case GroundTruth::NonGround:
        ++(predicted[i] ? c.falsePositive : c.trueNegative);
        break;
    }
  }
  return c;
}

PoseErrors evaluatePoses(const io::PoseSequence& predicted, const io::PoseSequence& truth) {
  const std::size_t n = truth.poses.size();
  if (n == 0 || predicted.poses.size() != n)
    throw std::invalid_argument("pose files hold " + std::to_string(predicted.poses.size()) + " and " +
                                std::to_string(n) + " poses: they must match and not be empty");
  PoseErrors errors;
  errors.frames = n;
  // ATE: positions aligned by the rigid transform that best maps predicted onto truth (Umeyama, no scale).
  Eigen::Matrix3Xd p(3, long(n)), q(3, long(n));
  for (std::size_t i = 0; i < n; ++i) {
    p.col(long(i)) = predicted.poses[i].topRightCorner<3, 1>();
    q.col(long(i)) = truth.poses[i].topRightCorner<3, 1>();
  }
  Eigen::Matrix4d align = n >= 3 ? Eigen::umeyama(p, q, false) : Eigen::Matrix4d::Identity();
  if (n < 3) align.topRightCorner<3, 1>() = q.rowwise().mean() - p.rowwise().mean();
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d aligned =
        align.topLeftCorner<3, 3>() * p.col(long(i)) + align.topRightCorner<3, 1>();
    const double e = (aligned - q.col(long(i))).norm();
    sum += e * e;
    errors.ateMax = std::max(errors.ateMax, e);
  }
  errors.ateRmse = std::sqrt(sum / double(n));
  // Relative errors over path segments (KITTI odometry metric).
  std::vector<double> distance(n, 0.0);
  for (std::size_t i = 1; i < n; ++i)
    distance[i] = distance[i - 1] +
                  (truth.poses[i].topRightCorner<3, 1>() - truth.poses[i - 1].topRightCorner<3, 1>()).norm();
  errors.pathLength = distance.back();
  std::vector<double> lengths = {1, 5, 10};
  if (errors.pathLength >= 100)
    for (double l : {100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0}) lengths.push_back(l);
  for (double length : lengths) {
    RelativeError r;
    r.segmentLength = length;
    double translation = 0, rotation = 0;
    std::size_t j = 0;
    for (std::size_t i = 0; i < n; ++i) {
      j = std::max(j, i);
      while (j < n && distance[j] - distance[i] < length) ++j;
      if (j >= n) break;
      const Eigen::Matrix4d deltaTruth = truth.poses[i].inverse() * truth.poses[j];
      const Eigen::Matrix4d deltaPredicted = predicted.poses[i].inverse() * predicted.poses[j];
      const Eigen::Matrix4d e = deltaTruth.inverse() * deltaPredicted;
      const double actual = distance[j] - distance[i];
      translation += e.topRightCorner<3, 1>().norm() / actual;
      const double cosine = std::clamp((e.topLeftCorner<3, 3>().trace() - 1) / 2, -1.0, 1.0);
      rotation += std::acos(cosine) * 180.0 / kPi / actual;
      ++r.pairs;
    }
    if (r.pairs == 0) continue;
    r.translationPercent = 100.0 * translation / double(r.pairs);
    r.rotationDegPerMeter = rotation / double(r.pairs);
    errors.relative.push_back(r);
  }
  return errors;
}

double adjustedRandIndex(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("labelings differ in size");
  const double n = double(a.size());
  if (a.size() < 2) return 1.0;
  std::unordered_map<std::uint64_t, double> rows, cols;
  std::unordered_map<std::uint64_t, std::unordered_map<std::uint64_t, double>> cells;
  for (std::size_t i = 0; i < a.size(); ++i) {
    rows[a[i]] += 1;
    cols[b[i]] += 1;
    cells[a[i]][b[i]] += 1;
  }
  auto pairs = [](double k) { return k * (k - 1) / 2; };
  double index = 0, sumRows = 0, sumCols = 0;
  for (const auto& [key, row] : cells)
    for (const auto& [other, count] : row) index += pairs(count);
  for (const auto& [key, count] : rows) sumRows += pairs(count);
  for (const auto& [key, count] : cols) sumCols += pairs(count);
  const double expected = sumRows * sumCols / pairs(n);
  const double maximum = 0.5 * (sumRows + sumCols);
  if (maximum == expected) return 1.0;  // both labelings put everything in one cluster, or all apart
  return (index - expected) / (maximum - expected);
}

SegmentScores evaluateSegments(const std::vector<std::uint32_t>& labels,
                               const std::vector<std::uint32_t>& segments, std::size_t minInstancePoints) {
  if (labels.size() != segments.size())
    throw std::invalid_argument("labels and segments differ in point count");
  SegmentScores scores;
  std::unordered_map<std::uint32_t, std::size_t> instanceSize, segmentSize;
  std::unordered_map<std::uint64_t, std::size_t> overlap;  // instance << 32 | segment
  std::unordered_map<std::uint32_t, std::unordered_map<std::uint16_t, std::size_t>> instanceClasses;
  std::vector<std::uint64_t> truthIds, predictedIds;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    const std::uint32_t instance = labels[i] >> 16;
    if (segments[i] != 0) ++segmentSize[segments[i]];
    if (instance == 0) continue;
    ++instanceSize[instance];
    ++instanceClasses[instance][std::uint16_t(labels[i] & 0xFFFFu)];
    if (segments[i] != 0) ++overlap[(std::uint64_t(instance) << 32) | segments[i]];
    truthIds.push_back(instance);
    // An unsegmented point is a cluster of its own.
    predictedIds.push_back(segments[i] != 0 ? segments[i] : (std::uint64_t(1) << 40) + i);
  }
  std::unordered_map<std::uint32_t, std::pair<std::size_t, std::uint32_t>>
      best;  // instance -> (overlap, segment)
  for (const auto& [key, count] : overlap) {
    const std::uint32_t instance = std::uint32_t(key >> 32), segment = std::uint32_t(key & 0xFFFFFFFFu);
    auto& b = best[instance];
    if (count > b.first || (count == b.first && segment < b.second)) b = {count, segment};
  }
  std::vector<std::uint32_t> ids;
  for (const auto& [instance, size] : instanceSize) {
    if (size >= minInstancePoints)
      ids.push_back(instance);
    else
      ++scores.ignoredInstances;
  }
  std::sort(ids.begin(), ids.end());
  double iouSum = 0;
  for (std::uint32_t instance : ids) {
    InstanceScore s;
    s.instance = instance;
    s.points = instanceSize[instance];
    std::size_t top = 0;
    for (const auto& [cls, count] : instanceClasses[instance])
      if (count > top || (count == top && cls < s.semanticId)) {
        top = count;
        s.semanticId = cls;
      }
    auto b = best.find(instance);
    if (b != best.end()) {
      const double intersection = double(b->second.first);
      s.iou = intersection / (double(s.points) + double(segmentSize[b->second.second]) - intersection);
    }
    iouSum += s.iou;
    scores.instances.push_back(s);
  }
  scores.truthInstances = ids.size();
  scores.predictedSegments = segmentSize.size();
  scores.meanIou = ids.empty() ? 0 : iouSum / double(ids.size());
  scores.adjustedRandIndex = truthIds.empty() ? 0 : adjustedRandIndex(truthIds, predictedIds);
  return scores;
}

}  // namespace sieve::eval

#include "evaluate.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>

#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "../core/timing.h"
#include "../io/cloud_io.h"

namespace sieve::eval {

namespace fs = std::filesystem;

namespace {

struct Pair {
  std::string name, predicted, truth;
};

bool isCloudFile(const fs::path& p) {
  return io::formatFromPath(p.string()) != io::CloudFormat::Unknown;
}

// Single files pair directly; folders pair by file stem (000123.ply with 000123.label or 000123.las ...).
std::vector<Pair> pairFiles(const std::string& predicted, const std::string& truth, std::size_t& skipped) {
  std::error_code ec;
  const bool predDir = fs::is_directory(predicted, ec), truthDir = fs::is_directory(truth, ec);
  if (!fs::exists(predicted, ec)) throw InputError(predicted, "no such file or folder");
  if (!fs::exists(truth, ec)) throw InputError(truth, "no such file or folder");
  if (predDir != truthDir)
    throw InputError(truth, "prediction and truth must both be files or both be folders");
  if (!predDir) return {{fs::path(predicted).stem().string(), predicted, truth}};
  std::map<std::string, std::string> truthByStem;
  for (const auto& e : fs::directory_iterator(truth, ec))
    if (e.is_regular_file(ec) && (e.path().extension() == ".label" || isCloudFile(e.path()))) {
      auto& slot = truthByStem[e.path().stem().string()];
      if (slot.empty() || e.path().extension() == ".label") slot = e.path().string();  // .label wins
    }
  std::vector<Pair> pairs;
  std::vector<fs::path> predictions;
  for (const auto& e : fs::directory_iterator(predicted, ec))
    // NAME.segments.csv beside a cloud is the segment table `sieve segment` writes, not a prediction.
    if (e.is_regular_file(ec) && isCloudFile(e.path()) && e.path().stem().extension() != ".segments")
      predictions.push_back(e.path());
  std::sort(predictions.begin(), predictions.end());
  for (const auto& p : predictions) {
    auto t = truthByStem.find(p.stem().string());
    if (t == truthByStem.end()) {
      logWarning(p.string() + ": no truth file of that name in " + truth + ", skipped");
      ++skipped;
      continue;
    }
    pairs.push_back({p.stem().string(), p.string(), t->second});
  }
  if (pairs.empty())
    throw InputError(predicted, "no prediction has a truth file of the same name in " + truth);
  return pairs;
}

std::string fixed(double v, int decimals = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string confusionJson(const BinaryConfusion& c) {
  return "{\"precision\": " + fixed(c.precision(), 6) + ", \"recall\": " + fixed(c.recall(), 6) +
         ", \"f1\": " + fixed(c.f1(), 6) + ", \"iou\": " + fixed(c.iou(), 6) +
         ", \"accuracy\": " + fixed(c.accuracy(), 6) + ", \"total_error\": " + fixed(c.totalError(), 6) +
         ", \"kappa\": " + fixed(c.kappa(), 6) + ", \"tp\": " + std::to_string(c.truePositive) +
         ", \"fp\": " + std::to_string(c.falsePositive) + ", \"fn\": " + std::to_string(c.falseNegative) +
         ", \"tn\": " + std::to_string(c.trueNegative) + ", \"not_scored\": " + std::to_string(c.notScored) +
         "}";
}

struct Means {
  double precision = 0, recall = 0, f1 = 0, iou = 0, accuracy = 0, totalError = 0, kappa = 0;
};
Means macroMeans(const GroundReport& r) {
  Means m;
  for (const auto& f : r.frames) {
    m.precision += f.confusion.precision();
    m.recall += f.confusion.recall();
    m.f1 += f.confusion.f1();
    m.iou += f.confusion.iou();
    m.accuracy += f.confusion.accuracy();
    m.totalError += f.confusion.totalError();
    m.kappa += f.confusion.kappa();
  }
  const double n = std::max<double>(1.0, double(r.frames.size()));
  for (double* v : {&m.precision, &m.recall, &m.f1, &m.iou, &m.accuracy, &m.totalError, &m.kappa}) *v /= n;
  return m;
}

PointCloud readPrediction(const std::string& path, const char* field) {
  PointCloud cloud = io::readCloud(path);
  const bool has =
      std::string(field) == "classification" ? !cloud.classification.empty() : !cloud.segment.empty();
  // A cloud of no point holds no value of any field (README "Exit status": zero points are valid).
  if (!has && !cloud.empty()) throw InputError(path, std::string("prediction has no ") + field + " field");
  return cloud;
}

}  // namespace

GroundReport evaluateGround(const std::string& predicted, const std::string& truth,
                            const std::string& protocolName) {
  GroundReport report;
  auto pairs = pairFiles(predicted, truth, report.skipped);
  for (const auto& pair : pairs) {
    PointCloud prediction = readPrediction(pair.predicted, "classification");
    std::vector<GroundTruth> truthPerPoint;
    const bool labelTruth = fs::path(pair.truth).extension() == ".label";
    GroundProtocol protocol;
    if (protocolName == "auto") {
      const fs::path parent = fs::path(pair.truth).parent_path();
      const bool simulated =
          fs::exists(parent / "scene.toml") || fs::exists(parent.parent_path() / "scene.toml");
      protocol = (!labelTruth || simulated) ? GroundProtocol::Exact : GroundProtocol::PatchworkPlusPlus;
    } else {
      try {
        protocol = groundProtocolFromName(protocolName);
      } catch (const std::invalid_argument& e) {
        throw UsageError(e.what());
      }
    }
    report.protocol = protocol;
    if (labelTruth) {
      auto labels = io::readSemanticKittiLabels(pair.truth, (long long)prediction.size());
      if (!labels.empty() && std::all_of(labels.begin(), labels.end(),
                                         [](std::uint32_t l) { return (l & 0xFFFF) == 0; }))
        throw InputError(pair.truth, "truth has no classes: every label is 0 (unlabeled)");
      truthPerPoint = groundTruthFromLabels(labels, protocol, &prediction.points);
    } else {
      PointCloud t = io::readCloud(pair.truth);
      if (t.classification.empty() && !t.empty())
        throw InputError(pair.truth, "truth has no classification field");
      // A LAS always has the field; all 0 (never classified) or 1 (unclassified) is no truth to score on.
      if (!t.empty() && std::all_of(t.classification.begin(), t.classification.end(), [](std::uint8_t c) {
            return c == code(PointClass::NeverClassified) || c == code(PointClass::Unclassified);
          }))
        throw InputError(pair.truth, "truth has no classes: every point is ASPRS 0 or 1 (not classified)");
      if (t.size() != prediction.size())
        throw InputError(pair.truth, "truth has " + std::to_string(t.size()) + " points, prediction " +
                                         std::to_string(prediction.size()));
      truthPerPoint = groundTruthFromClasses(t.classification);
    }
    std::vector<bool> predictedGround(prediction.size());
    for (std::size_t i = 0; i < prediction.size(); ++i)
      predictedGround[i] = prediction.classification[i] == code(PointClass::Ground);
    FrameGround frame{pair.name, scoreGround(predictedGround, truthPerPoint)};
    report.micro += frame.confusion;
    report.frames.push_back(frame);
  }
  return report;
}

std::string toText(const GroundReport& r) {
  std::string out = "ground, protocol " + std::string(groundProtocolName(r.protocol)) + ", " +
                    std::to_string(r.frames.size()) + " frame(s)\n";
  out += "  frame            precision  recall     F1         IoU        accuracy   total err  kappa\n";
  auto row = [](const std::string& name, double p, double rc, double f, double i, double a, double t,
                double k) {
    char buf[256];
    std::snprintf(buf, sizeof buf, "  %-16s %-10.4f %-10.4f %-10.4f %-10.4f %-10.4f %-10.4f %-10.4f\n",
                  name.substr(0, 16).c_str(), p, rc, f, i, a, t, k);
    return std::string(buf);
  };
  if (r.frames.size() <= 50)
    for (const auto& f : r.frames)
      out += row(f.name, f.confusion.precision(), f.confusion.recall(), f.confusion.f1(), f.confusion.iou(),
                 f.confusion.accuracy(), f.confusion.totalError(), f.confusion.kappa());
  if (r.frames.size() > 1) {
    const Means m = macroMeans(r);
    out += row("macro mean", m.precision, m.recall, m.f1, m.iou, m.accuracy, m.totalError, m.kappa);
    const auto& c = r.micro;
    out += row("micro (pooled)", c.precision(), c.recall(), c.f1(), c.iou(), c.accuracy(), c.totalError(),
               c.kappa());
  }
  return out;
}

std::string toJson(const GroundReport& r) {
  std::string out = "{\"protocol\": \"" + std::string(groundProtocolName(r.protocol)) + "\", \"frames\": [";
  for (std::size_t k = 0; k < r.frames.size(); ++k)
    out += (k ? ", " : "") + std::string("{\"name\": \"") + jsonEscape(r.frames[k].name) +
           "\", \"metrics\": " + confusionJson(r.frames[k].confusion) + "}";
  const Means m = macroMeans(r);
  out += "], \"micro\": " + confusionJson(r.micro) + ", \"macro\": {\"precision\": " + fixed(m.precision, 6) +
         ", \"recall\": " + fixed(m.recall, 6) + ", \"f1\": " + fixed(m.f1, 6) +
         ", \"iou\": " + fixed(m.iou, 6) + ", \"accuracy\": " + fixed(m.accuracy, 6) +
         ", \"total_error\": " + fixed(m.totalError, 6) + ", \"kappa\": " + fixed(m.kappa, 6) +
         "}, \"skipped\": " + std::to_string(r.skipped) + "}";
  return out;
}

PoseErrors evaluatePoseFiles(const std::string& predicted, const std::string& truth) {
  const io::PoseSequence p = io::readPoses(predicted), t = io::readPoses(truth);
  if (p.poses.size() != t.poses.size())
    throw InputError(predicted, "holds " + std::to_string(p.poses.size()) + " poses, the truth " +
                                    std::to_string(t.poses.size()));
  if (t.poses.empty()) throw InputError(truth, "holds no poses");
  return evaluatePoses(p, t);
}

std::string toText(const PoseErrors& e) {
  std::string out = "poses: " + std::to_string(e.frames) + " frames over " + fixed(e.pathLength, 2) + " m\n";
  out += "  ATE (RMSE after rigid alignment): " + fixed(e.ateRmse, 4) + " m (max " + fixed(e.ateMax, 4) +
         " m)\n";
  for (const auto& r : e.relative)
    out += "  over " + fixed(r.segmentLength, 0) + " m: translation " + fixed(r.translationPercent, 3) +
           " %, rotation " + fixed(r.rotationDegPerMeter, 5) + " deg/m (" + std::to_string(r.pairs) +
           " pairs)\n";
  return out;
}

std::string toJson(const PoseErrors& e) {
  std::string out = "{\"frames\": " + std::to_string(e.frames) +
                    ", \"path_length_m\": " + fixed(e.pathLength, 4) +
                    ", \"ate_rmse_m\": " + fixed(e.ateRmse, 6) + ", \"ate_max_m\": " + fixed(e.ateMax, 6) +
                    ", \"relative\": [";
  for (std::size_t k = 0; k < e.relative.size(); ++k) {
    const auto& r = e.relative[k];
    out += (k ? ", " : "") + std::string("{\"length_m\": ") + fixed(r.segmentLength, 1) +
           ", \"pairs\": " + std::to_string(r.pairs) +
           ", \"translation_percent\": " + fixed(r.translationPercent, 6) +
           ", \"rotation_deg_per_m\": " + fixed(r.rotationDegPerMeter, 8) + "}";
  }
  return out + "]}";
}

SegmentReport evaluateSegmentFiles(const std::string& predicted, const std::string& truth,
                                   std::size_t minInstancePoints) {
  SegmentReport report;
  for (const auto& pair : pairFiles(predicted, truth, report.skipped)) {
    PointCloud prediction = readPrediction(pair.predicted, "segment");
    if (fs::path(pair.truth).extension() != ".label")
      throw InputError(pair.truth, "segment truth must be a SemanticKITTI .label file");
    auto labels = io::readSemanticKittiLabels(pair.truth, (long long)prediction.size());
    report.frames.push_back({pair.name, evaluateSegments(labels, prediction.segment, minInstancePoints)});
  }
  return report;
}

namespace {
// Mean IoU per class over all instances of all frames.
std::map<std::string, std::pair<double, std::size_t>> iouByClass(const SegmentReport& r) {
  std::map<std::string, std::pair<double, std::size_t>> byClass;
  for (const auto& f : r.frames)
    for (const auto& i : f.scores.instances) {
      auto& slot = byClass[className(asprsFromSemanticKitti(i.semanticId))];
      slot.first += i.iou;
      ++slot.second;
    }
  return byClass;
}
}  // namespace

std::string toText(const SegmentReport& r) {
  double ari = 0, iou = 0;
  std::size_t ignored = 0;
  for (const auto& f : r.frames) {
    ari += f.scores.adjustedRandIndex;
    iou += f.scores.meanIou;
    ignored += f.scores.ignoredInstances;
  }
  const double n = std::max<double>(1, double(r.frames.size()));
  std::string out = "segments: " + std::to_string(r.frames.size()) + " frame(s), mean ARI " + fixed(ari / n) +
                    ", mean instance IoU " + fixed(iou / n) + " (" + std::to_string(ignored) +
                    " instance(s) under min-instance-points left out)\n";
  for (const auto& [name, v] : iouByClass(r))
    out += "  " + name + ": mean IoU " + fixed(v.first / double(v.second)) + " over " +
           std::to_string(v.second) + " instances\n";
  return out;
}

std::string toJson(const SegmentReport& r) {
  std::string out = "{\"frames\": [";
  double ari = 0, iou = 0;
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    const auto& s = r.frames[k].scores;
    ari += s.adjustedRandIndex;
    iou += s.meanIou;
    out += (k ? ", " : "") + std::string("{\"name\": \"") + jsonEscape(r.frames[k].name) +
           "\", \"ari\": " + fixed(s.adjustedRandIndex, 6) + ", \"mean_iou\": " + fixed(s.meanIou, 6) +
           ", \"truth_instances\": " + std::to_string(s.truthInstances) +
           ", \"ignored_instances\": " + std::to_string(s.ignoredInstances) +
           ", \"predicted_segments\": " + std::to_string(s.predictedSegments) + "}";
  }
  const double n = std::max<double>(1, double(r.frames.size()));
  out += "], \"mean_ari\": " + fixed(ari / n, 6) + ", \"mean_iou\": " + fixed(iou / n, 6) +
         ", \"iou_by_class\": {";
  bool first = true;
  for (const auto& [name, v] : iouByClass(r)) {
    out += (first ? "" : ", ") + std::string("\"") + name + "\": " + fixed(v.first / double(v.second), 6);
    first = false;
  }
  return out + "}, \"skipped\": " + std::to_string(r.skipped) + "}";
}

}  // namespace sieve::eval

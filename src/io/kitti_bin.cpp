// KITTI Velodyne .bin (float32 x y z intensity per point) and its 5-float variant with ring (nuScenes), and
// SemanticKITTI .label files.
#include <algorithm>
#include <cmath>
#include <cstring>

#include "../core/atomic_file.h"
#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "cloud_io.h"

namespace sieve::io {

namespace {
std::size_t floatsPerPoint(const std::string& layout) {
  if (layout == "xyzi") return 4;
  if (layout == "xyzir" || layout == "xyzie") return 5;
  throw UsageError("bin-layout must be auto, xyzi, xyzir or xyzie, not '" + layout + "'");
}
}  // namespace

namespace {

// Fraction of the points (read with `stride` floats each) whose non-coordinate floats (intensity, and ring or
// elongation) are finite and not negative, as every sensor's are; read with the wrong stride those columns
// cycle through x and y, about half of them negative. Sampled over at most 20,000 points.
double nonNegativeAttributes(const std::string& data, std::size_t stride) {
  const std::size_t n = data.size() / (stride * 4);
  const std::size_t step = std::max<std::size_t>(1, n / 20000);
  std::size_t seen = 0, good = 0;
  for (std::size_t i = 0; i < n; i += step) {
    float v[5];
    std::memcpy(v, data.data() + i * stride * 4, stride * 4);
    bool ok = true;
    for (std::size_t c = 3; c < stride; ++c) ok = ok && std::isfinite(v[c]) && v[c] >= 0;
    good += ok;
    ++seen;
  }
  return seen ? double(good) / double(seen) : 1.0;
}

// Whether every sampled 5th float is a whole number below 65536 (a ring index, as nuScenes writes it), not an
// elongation or another measurement.
bool fifthFloatIsRing(const std::string& data) {
  const std::size_t n = data.size() / 20;
  const std::size_t step = std::max<std::size_t>(1, n / 20000);
  for (std::size_t i = 0; i < n; i += step) {
    float v;
    std::memcpy(&v, data.data() + i * 20 + 16, 4);
    if (!(v >= 0 && v < 65536 && v == std::floor(v))) return false;
  }
  return true;
}

constexpr std::size_t kMinPointsToTellLayouts = 50;

}  // namespace

// bin-layout auto: the size decides when one layout fits it; when both do (a multiple of 80 bytes), the data
// does: the right stride keeps intensity (and ring) non-negative on practically every point, the wrong one
// does not. Too few points to tell, or both (or neither) look right: refused with the suggestion, never read
// silently one way.
std::string detectBinLayout(const std::string& data, const std::string& path) {
  const bool four = data.size() % 16 == 0, five = data.size() % 20 == 0;
  if (data.empty()) return "xyzi";
  if (!four && !five)
    throw InputError(path, std::to_string(data.size()) +
                               " bytes is neither a whole number of 4-float (KITTI) nor 5-float points");
  auto fiveFloatLayout = [&] { return fifthFloatIsRing(data) ? "xyzir" : "xyzie"; };
  if (!five) return "xyzi";
  if (!four) return fiveFloatLayout();
  const std::size_t points = data.size() / 20;
  const double asFour = nonNegativeAttributes(data, 4), asFive = nonNegativeAttributes(data, 5);
  constexpr double kPlausible = 0.99, kImplausible = 0.9;
  if (points >= kMinPointsToTellLayouts && asFour >= kPlausible && asFive < kImplausible) return "xyzi";
  // A 5th float that is a ring index on every point is the strongest sign (world coordinates, all positive,
  // pass the sign test either way).
  if (points >= kMinPointsToTellLayouts && asFive >= kPlausible) {
    const bool ring = fifthFloatIsRing(data);  // sampled once: it also names the 5-float layout
    if (asFour < kImplausible || ring) return ring ? "xyzir" : "xyzie";
  }
  throw InputError(path, std::to_string(data.size()) +
                             " bytes fit both 4-float (KITTI) and 5-float points and the data does not tell "
                             "them apart: give --bin-layout xyzi, xyzir or xyzie");
}

PointCloud readKittiBin(const std::string& path, const std::string& requestedLayout) {
  std::string data = readWholeFile(path);
  const std::string layout = requestedLayout == "auto" ? detectBinLayout(data, path) : requestedLayout;
  const std::size_t stride = floatsPerPoint(layout);
  if (data.size() % (stride * 4) != 0) {
    std::string hint = stride == 4 && data.size() % 20 == 0
                           ? " (5 floats per point fit: try --bin-layout xyzir or xyzie)"
                           : "";
    throw InputError(path, std::to_string(data.size()) + " bytes is not a whole number of " +
                               std::to_string(stride) + "-float points (bin-layout " + layout + ")" + hint);
  }
  const std::size_t n = data.size() / (stride * 4);
  PointCloud cloud;
  cloud.points.resize(n);
  cloud.intensity.resize(n);
  const bool withRing = layout == "xyzir", withElongation = layout == "xyzie";
  if (withRing) cloud.ring.resize(n);
  if (withElongation)
    cloud.extras.push_back({"elongation", ScalarType::Float32, std::vector<double>(n, 0.0)});
  std::size_t badRings = 0;
  for (std::size_t i = 0; i < n; ++i) {
    float v[5];
    std::memcpy(v, data.data() + i * stride * 4, stride * 4);
    cloud.points[i] = {v[0], v[1], v[2]};
    cloud.intensity[i] = v[3];
    if (withElongation) cloud.extras[0].values[i] = v[4];
    if (withRing) {
      if (!(v[4] >= 0 && v[4] < 65536 && v[4] == std::floor(v[4]))) {
        ++badRings;
        cloud.ring[i] = 0;
      } else {
        cloud.ring[i] = static_cast<std::uint16_t>(v[4]);
      }
    }
  }
  if (badRings > n / 100 + 1)
    throw InputError(path,
                     std::to_string(badRings) +
                         " points have no valid ring in the 5th float: is this really bin-layout xyzir?");
  return cloud;
}

void writeKittiBin(const PointCloud& cloud, const std::string& path, const std::string& layout) {
  const std::size_t stride = floatsPerPoint(layout);
  const ExtraField* elongation = layout == "xyzie" ? cloud.findExtra("elongation") : nullptr;
  const bool shifted = cloud.origin != std::array<double, 3>{0, 0, 0};
  if (shifted)
    logWarning(path + ": .bin has no origin; coordinates are written as float32 world coordinates");
  std::string out;
  out.resize(cloud.size() * stride * 4);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    float fifth = 0.0f;
    if (layout == "xyzir" && !cloud.ring.empty()) fifth = float(cloud.ring[i]);
    if (elongation) fifth = float(elongation->values[i]);
    float v[5] = {p.x, p.y, p.z, cloud.intensity.empty() ? 0.0f : cloud.intensity[i], fifth};
    if (shifted) {
      v[0] = float(cloud.origin[0] + p.x);
      v[1] = float(cloud.origin[1] + p.y);
      v[2] = float(cloud.origin[2] + p.z);
    }
    std::memcpy(out.data() + i * stride * 4, v, stride * 4);
  }
  AtomicFile file(path);
  file.write(out);
  file.commit();
}

std::vector<std::uint32_t> readSemanticKittiLabels(const std::string& path, long long expectedPoints) {
  std::string data = readWholeFile(path);
  if (data.size() % 4 != 0)
    throw InputError(path, std::to_string(data.size()) + " bytes is not a whole number of uint32 labels");
  const std::size_t n = data.size() / 4;
  if (expectedPoints >= 0 && n != std::size_t(expectedPoints))
    throw InputError(
        path, "holds " + std::to_string(n) + " labels for " + std::to_string(expectedPoints) + " points");
  std::vector<std::uint32_t> labels(n);
  if (n) std::memcpy(labels.data(), data.data(), data.size());
  return labels;
}

void writeSemanticKittiLabels(const std::string& path, const std::vector<std::uint32_t>& labels) {
  AtomicFile file(path);
  file.write(labels.data(), labels.size() * 4);
  file.commit();
}

std::vector<std::uint32_t> semanticKittiLabelsFromCloud(const PointCloud& cloud) {
  std::vector<std::uint32_t> labels(cloud.size(), 0);
  if (const ExtraField* source = cloud.findExtra(kSourceLabelField)) {
    for (std::size_t i = 0; i < cloud.size(); ++i) labels[i] = std::uint32_t(source->values[i]);
    return labels;
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint32_t cls = cloud.classification.empty() ? 0 : semanticKittiFromAsprs(cloud.classification[i]);
    std::uint32_t instance = cloud.segment.empty() ? 0 : (cloud.segment[i] & 0xFFFFu);
    labels[i] = cls | (instance << 16);
  }
  return labels;
}

void applySemanticKittiLabels(PointCloud& cloud, const std::vector<std::uint32_t>& labels,
                              bool keepSourceIds) {
  if (labels.size() != cloud.size())
    throw std::logic_error("applySemanticKittiLabels: label count differs from point count");
  if (keepSourceIds) {
    std::vector<double> ids(labels.begin(), labels.end());
    if (ExtraField* existing = cloud.findExtra(kSourceLabelField))
      existing->values = std::move(ids);
    else
      cloud.extras.push_back({kSourceLabelField, ScalarType::UInt32, std::move(ids)});
  }
  cloud.classification.resize(cloud.size());
  cloud.segment.resize(cloud.size());
  for (std::size_t i = 0; i < labels.size(); ++i) {
    cloud.classification[i] = asprsFromSemanticKitti(std::uint16_t(labels[i] & 0xFFFFu));
    cloud.segment[i] = labels[i] >> 16;
  }
}

}  // namespace sieve::io

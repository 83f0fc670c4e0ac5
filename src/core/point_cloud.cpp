#include "point_cloud.h"

#include <algorithm>
#include <cctype>
#include <limits>
#include <stdexcept>

namespace sieve {

std::size_t scalarSize(ScalarType type) {
  switch (type) {
    case ScalarType::Int8:
    case ScalarType::UInt8:
      return 1;
    case ScalarType::Int16:
    case ScalarType::UInt16:
      return 2;
    case ScalarType::Int32:
    case ScalarType::UInt32:
    case ScalarType::Float32:
      return 4;
    case ScalarType::Int64:
    case ScalarType::UInt64:
    case ScalarType::Float64:
      return 8;
  }
  return 0;
}

const char* scalarTypeName(ScalarType type) {
  switch (type) {
    case ScalarType::Int8:
      return "int8";
    case ScalarType::UInt8:
      return "uint8";
    case ScalarType::Int16:
      return "int16";
    case ScalarType::UInt16:
      return "uint16";
    case ScalarType::Int32:
      return "int32";
    case ScalarType::UInt32:
      return "uint32";
    case ScalarType::Int64:
      return "int64";
    case ScalarType::UInt64:
      return "uint64";
    case ScalarType::Float32:
      return "float32";
    case ScalarType::Float64:
      return "float64";
  }
  return "?";
}

bool isIntegerType(ScalarType type) {
  return type != ScalarType::Float32 && type != ScalarType::Float64;
}

const ExtraField* PointCloud::findExtra(const std::string& name) const {
  for (const auto& field : extras)
    if (field.name == name) return &field;
  return nullptr;
}

ExtraField* PointCloud::findExtra(const std::string& name) {
  for (auto& field : extras)
    if (field.name == name) return &field;
  return nullptr;
}

void PointCloud::checkConsistent() const {
  const std::size_t n = points.size();
  auto check = [n](std::size_t m, const std::string& what) {
    if (m != 0 && m != n)
      throw std::logic_error("attribute '" + what + "' has " + std::to_string(m) + " values for " +
                             std::to_string(n) + " points");
  };
  check(intensity.size(), "intensity");
  check(ring.size(), "ring");
  check(time.size(), "time");
  check(returnNumber.size(), "return");
  check(classification.size(), "classification");
  check(segment.size(), "segment");
  for (const auto& field : extras)
    if (field.values.size() != n)
      throw std::logic_error("extra field '" + field.name + "' has " + std::to_string(field.values.size()) +
                             " values for " + std::to_string(n) + " points");
}

void PointCloud::resize(std::size_t n) {
  points.resize(n);
  auto grow = [n](auto& v) {
    if (!v.empty()) v.resize(n);
  };
  grow(intensity);
  grow(ring);
  grow(time);
  grow(returnNumber);
  grow(classification);
  grow(segment);
  for (auto& field : extras) field.values.resize(n);
}

PointCounts countPoints(const PointCloud& cloud) {
  PointCounts counts;
  counts.total = cloud.size();
  for (const auto& p : cloud.points) {
    if (!isFinitePoint(p))
      ++counts.nonFinite;
    else if (isPaddingPoint(p))
      ++counts.padding;
    else
      ++counts.valid;
  }
  return counts;
}

double FieldView::get(std::size_t i) const {
  if (isExtra) return static_cast<const double*>(data)[i];
  switch (type) {
    case ScalarType::Float32:
      return static_cast<const float*>(data)[i];
    case ScalarType::Float64:
      return static_cast<const double*>(data)[i];
    case ScalarType::UInt8:
      return static_cast<const std::uint8_t*>(data)[i];
    case ScalarType::UInt16:
      return static_cast<const std::uint16_t*>(data)[i];
    case ScalarType::UInt32:
      return static_cast<const std::uint32_t*>(data)[i];
    default:
      break;
  }
  throw std::logic_error("FieldView: unexpected core type");
}

std::vector<FieldView> listAttributes(const PointCloud& cloud) {
  std::vector<FieldView> views;
  if (!cloud.intensity.empty())
    views.push_back({"intensity", ScalarType::Float32, cloud.intensity.data(), false});
  if (!cloud.ring.empty()) views.push_back({"ring", ScalarType::UInt16, cloud.ring.data(), false});
  if (!cloud.time.empty()) views.push_back({"time", ScalarType::Float64, cloud.time.data(), false});
  if (!cloud.returnNumber.empty())
    views.push_back({"return", ScalarType::UInt8, cloud.returnNumber.data(), false});
  if (!cloud.classification.empty())
    views.push_back({"classification", ScalarType::UInt8, cloud.classification.data(), false});
  if (!cloud.segment.empty()) views.push_back({"segment", ScalarType::UInt32, cloud.segment.data(), false});
  for (const auto& field : cloud.extras) views.push_back({field.name, field.type, field.values.data(), true});
  return views;
}

std::string canonicalFieldName(const std::string& name) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower == "intensity" || lower == "reflectance" || lower == "remission" || lower == "i")
    return "intensity";
  if (lower == "ring" || lower == "channel") return "ring";
  if (lower == "time") return "time";
  if (lower == "return" || lower == "return_number") return "return";
  if (lower == "classification") return "classification";
  if (lower == "segment") return "segment";
  return name;
}

FieldSetter::FieldSetter(PointCloud& cloud, const std::string& fileName, ScalarType fileType,
                         std::size_t count)
    : cloud_(&cloud), name_(canonicalFieldName(fileName)) {
  // A core attribute takes the first field that maps to it; a second one ("reflectance" after "intensity")
  // stays an extra under its own name so nothing is lost.
  auto claim = [&](auto& vec, Target target) {
    if (!vec.empty()) return false;
    vec.assign(count, {});
    target_ = target;
    return true;
  };
  bool claimed = false;
  if (name_ == "intensity")
    claimed = claim(cloud.intensity, Target::Intensity);
  else if (name_ == "ring")
    claimed = claim(cloud.ring, Target::Ring);
  else if (name_ == "time")
    claimed = claim(cloud.time, Target::Time);
  else if (name_ == "return")
    claimed = claim(cloud.returnNumber, Target::Return);
  else if (name_ == "classification")
    claimed = claim(cloud.classification, Target::Classification);
  else if (name_ == "segment")
    claimed = claim(cloud.segment, Target::Segment);
  if (!claimed) {
    name_ = fileName;
    target_ = Target::Extra;
    extraIndex_ = cloud.extras.size();
    cloud.extras.push_back({fileName, fileType, std::vector<double>(count, 0.0)});
  }
}

namespace {
template <typename T>
T clampTo(double v) {
  if (!(v >= 0)) return 0;  // NaN and negatives
  if (v > double(std::numeric_limits<T>::max())) return std::numeric_limits<T>::max();
  return static_cast<T>(v);
}
}  // namespace

void FieldSetter::set(std::size_t i, double value) {
  switch (target_) {
    case Target::Intensity:
      cloud_->intensity[i] = static_cast<float>(value);
      break;
    case Target::Ring:
      cloud_->ring[i] = clampTo<std::uint16_t>(value);
      break;
    case Target::Time:
      cloud_->time[i] = value;
      break;
    case Target::Return:
      cloud_->returnNumber[i] = clampTo<std::uint8_t>(value);
      break;
    case Target::Classification:
      cloud_->classification[i] = clampTo<std::uint8_t>(value);
      break;
    case Target::Segment:
      cloud_->segment[i] = clampTo<std::uint32_t>(value);
      break;
    case Target::Extra:
      cloud_->extras[extraIndex_].values[i] = value;
      break;
  }
}

}  // namespace sieve

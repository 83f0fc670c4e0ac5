#include "classes.h"

#include <array>

namespace sieve {
namespace {

struct ClassRow {
  PointClass cls;
  const char* name;
  std::uint16_t semanticKittiId;  // the id written for this class
};

constexpr std::array<ClassRow, 11> kClasses{{
    {PointClass::NeverClassified, "never-classified", 0},
    {PointClass::Unclassified, "unclassified", 0},
    {PointClass::Ground, "ground", 40},
    {PointClass::LowVegetation, "low-vegetation", 70},
    {PointClass::Tree, "tree", 70},
    {PointClass::Wall, "wall", 50},
    {PointClass::Noise, "noise", 1},
    {PointClass::Car, "car", 10},
    {PointClass::Pole, "pole", 80},
    {PointClass::Pedestrian, "pedestrian", 30},
    {PointClass::OtherObject, "other", 99},
}};

}  // namespace

std::string className(std::uint8_t asprsCode) {
  for (const auto& row : kClasses)
    if (code(row.cls) == asprsCode) return row.name;
  return "class_" + std::to_string(asprsCode);
}

std::optional<std::uint8_t> classCodeFromName(const std::string& name) {
  for (const auto& row : kClasses)
    if (name == row.name) return code(row.cls);
  if (name == "bush") return code(PointClass::LowVegetation);
  return std::nullopt;
}

std::uint8_t asprsFromSemanticKitti(std::uint16_t id) {
  switch (id) {
    case 0:
      return code(PointClass::NeverClassified);
    case 1:
      return code(PointClass::Noise);
    case 40:
    case 44:
    case 48:
    case 49:
    case 60:
    case 72:
      return code(PointClass::Ground);
    case 70:
    case 71:
      return code(PointClass::Tree);
    case 50:
    case 51:
    case 52:
      return code(PointClass::Wall);
    case 10:
    case 13:
    case 18:
    case 20:
      return code(PointClass::Car);
    case 80:
    case 81:
      return code(PointClass::Pole);
    case 30:
    case 31:
    case 32:
      return code(PointClass::Pedestrian);
    case 11:
    case 15:
    case 99:
      return code(PointClass::OtherObject);
    default:
      break;
  }
  // SemanticKITTI's moving-object ids (252-259) mirror the static ones.
  switch (id) {
    case 252:
    case 256:
    case 257:
    case 258:
    case 259:
      return code(PointClass::Car);
    case 253:
    case 254:
    case 255:
      return code(PointClass::Pedestrian);
    default:
      return code(PointClass::Unclassified);
  }
}

std::vector<std::uint8_t> asprsFromSemanticKittiLabels(const std::vector<std::uint32_t>& labels) {
  std::vector<std::uint8_t> codes(labels.size());
  for (std::size_t i = 0; i < labels.size(); ++i)
    codes[i] = asprsFromSemanticKitti(std::uint16_t(labels[i] & 0xFFFFu));
  return codes;
}

std::uint16_t semanticKittiFromAsprs(std::uint8_t asprsCode) {
  for (const auto& row : kClasses)
    if (code(row.cls) == asprsCode) return row.semanticKittiId;
  return 0;
}

bool isGroundSemanticKitti(std::uint16_t id) {
  return asprsFromSemanticKitti(id) == code(PointClass::Ground);
}

}  // namespace sieve

// The class table (docs/classes.md): Sieve classes, their ASPRS codes, and the SemanticKITTI ids mapped to
// them. Every reader, writer and evaluator uses this one table.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace sieve {

enum class PointClass : std::uint8_t {
  NeverClassified = 0,
  Unclassified = 1,
  Ground = 2,
  LowVegetation = 3,
  Tree = 5,
  Wall = 6,
  Noise = 7,
  Car = 64,
  Pole = 65,
  Pedestrian = 66,
  OtherObject = 67,
};

constexpr std::uint8_t code(PointClass c) {
  return static_cast<std::uint8_t>(c);
}

// "ground", "car", ... for a code; "class_<n>" for codes outside the table.
std::string className(std::uint8_t asprsCode);
// The code for a Sieve class name (as in labels.csv: car, pole, tree, wall, pedestrian, other, ground, ...).
std::optional<std::uint8_t> classCodeFromName(const std::string& name);
// SemanticKITTI label id (lower 16 bits of a .label entry) -> ASPRS code; unknown ids -> 1 (unclassified).
std::uint8_t asprsFromSemanticKitti(std::uint16_t semanticId);
// The ASPRS code of each SemanticKITTI .label entry (its lower 16 bits), as above.
std::vector<std::uint8_t> asprsFromSemanticKittiLabels(const std::vector<std::uint32_t>& labels);
// ASPRS code -> a representative SemanticKITTI id, for writing our labels in the .label layout.
std::uint16_t semanticKittiFromAsprs(std::uint8_t asprsCode);
bool isGroundSemanticKitti(std::uint16_t semanticId);

}  // namespace sieve

// One colour per class code (docs/classes.md's table), for every picture and coloured export, so that a car is
// the same blue in the OctoMap, the map picture and the report.
#pragma once

#include <array>
#include <cstdint>

namespace sieve {

inline std::array<std::uint8_t, 3> classColour(std::uint8_t code) {
  switch (code) {
    case 2:  // ground
      return {150, 120, 90};
    case 3:  // low vegetation
      return {140, 190, 90};
    case 5:  // tree
      return {40, 140, 50};
    case 6:  // wall
      return {200, 200, 200};
    case 7:  // noise
      return {255, 0, 255};
    case 64:  // car
      return {40, 90, 220};
    case 65:  // pole
      return {240, 200, 30};
    case 66:  // pedestrian
      return {230, 50, 50};
    case 67:  // other object
      return {160, 80, 200};
    default:  // unclassified, unknown
      return {110, 110, 110};
  }
}

}  // namespace sieve

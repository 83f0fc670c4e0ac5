// The one value of pi and the degree conversions every stage uses.
#pragma once

namespace sieve {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;

}  // namespace sieve

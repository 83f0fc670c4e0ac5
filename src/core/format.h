// Number formatting shared by the CSV, JSON and text writers: fixed decimals, locale-independent.
#pragma once

#include <cstdio>
#include <string>

namespace sieve {

inline std::string formatFixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace sieve

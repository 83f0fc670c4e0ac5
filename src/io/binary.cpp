#include "binary.h"

#include <cmath>
#include <limits>

namespace sieve::io {

namespace {
template <typename T>
double load(const unsigned char* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  return double(swap ? byteSwapped(v) : v);
}

template <typename T>
void store(std::string& out, double value, bool swap) {
  T v;
  if constexpr (std::is_integral_v<T>) {
    double r = std::isfinite(value) ? std::nearbyint(value) : 0.0;
    if (r < double(std::numeric_limits<T>::lowest())) r = double(std::numeric_limits<T>::lowest());
    // The double nearest to max() of a 64-bit type rounds up past it; compare with >= and clamp exactly.
    if (r >= double(std::numeric_limits<T>::max()))
      v = std::numeric_limits<T>::max();
    else
      v = static_cast<T>(r);
  } else {
    v = static_cast<T>(value);
  }
  if (swap) v = byteSwapped(v);
  out.append(reinterpret_cast<const char*>(&v), sizeof(T));
}
}  // namespace

double decodeScalar(const unsigned char* p, ScalarType type, bool swap) {
  switch (type) {
    case ScalarType::Int8:
      return load<std::int8_t>(p, swap);
    case ScalarType::UInt8:
      return load<std::uint8_t>(p, swap);
    case ScalarType::Int16:
      return load<std::int16_t>(p, swap);
    case ScalarType::UInt16:
      return load<std::uint16_t>(p, swap);
    case ScalarType::Int32:
      return load<std::int32_t>(p, swap);
    case ScalarType::UInt32:
      return load<std::uint32_t>(p, swap);
    case ScalarType::Int64:
      return load<std::int64_t>(p, swap);
    case ScalarType::UInt64:
      return load<std::uint64_t>(p, swap);
    case ScalarType::Float32:
      return load<float>(p, swap);
    case ScalarType::Float64:
      return load<double>(p, swap);
  }
  return 0;
}

void encodeScalar(std::string& out, double value, ScalarType type, bool swap) {
  switch (type) {
    case ScalarType::Int8:
      store<std::int8_t>(out, value, swap);
      break;
    case ScalarType::UInt8:
      store<std::uint8_t>(out, value, swap);
      break;
    case ScalarType::Int16:
      store<std::int16_t>(out, value, swap);
      break;
    case ScalarType::UInt16:
      store<std::uint16_t>(out, value, swap);
      break;
    case ScalarType::Int32:
      store<std::int32_t>(out, value, swap);
      break;
    case ScalarType::UInt32:
      store<std::uint32_t>(out, value, swap);
      break;
    case ScalarType::Int64:
      store<std::int64_t>(out, value, swap);
      break;
    case ScalarType::UInt64:
      store<std::uint64_t>(out, value, swap);
      break;
    case ScalarType::Float32:
      store<float>(out, value, swap);
      break;
    case ScalarType::Float64:
      store<double>(out, value, swap);
      break;
  }
}

}  // namespace sieve::io

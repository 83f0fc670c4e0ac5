#include "text.h"

#include <cctype>
#include <charconv>
#include <cmath>

#include "../core/errors.h"

namespace sieve::io {

bool parseUnsigned(std::string_view text, std::size_t& value) {
  if (text.empty()) return false;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}

bool parseDouble(std::string_view text, double& value) {
  if (text.empty()) return false;
  const char* begin = text.data();
  if (*begin == '+') ++begin;
  auto [end, ec] = std::from_chars(begin, text.data() + text.size(), value);
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports overflow without a value; keep it as an invalid coordinate rather than failing.
    value = (text[0] == '-') ? -HUGE_VAL : HUGE_VAL;
    return true;
  }
  return ec == std::errc() && end == text.data() + text.size();
}

std::string_view TextCursor::token(const char* what) {
  while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  if (pos_ >= data_.size()) throw InputError(file_, std::string("truncated ") + what);
  std::size_t start = pos_;
  while (pos_ < data_.size() && !std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
  return std::string_view(data_).substr(start, pos_ - start);
}

double TextCursor::number(const char* what) {
  std::string_view t = token(what);
  double v;
  if (!parseDouble(t, v))
    throw InputError(file_, std::string("bad number '") + std::string(t.substr(0, 40)) + "' in " + what);
  return v;
}

void TextCursor::skipLine() {
  while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  if (pos_ < data_.size()) ++pos_;
}

void appendFloat(std::string& out, float value) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, ec == std::errc() ? end : buf);
}

void appendDouble(std::string& out, double value) {
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  out.append(buf, ec == std::errc() ? end : buf);
}

void appendValue(std::string& out, double value, ScalarType type) {
  if (type == ScalarType::Float32) return appendFloat(out, float(value));
  if (type == ScalarType::Float64 || !std::isfinite(value)) return appendDouble(out, value);
  char buf[32];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, static_cast<long long>(std::nearbyint(value)));
  out.append(buf, ec == std::errc() ? end : buf);
}

}  // namespace sieve::io

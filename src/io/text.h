// Text scanning and number printing shared by the ASCII readers and writers (PLY, PCD, XYZ, poses).
// Numbers print in the shortest form that reads back to the same value, so ASCII round trips are exact.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "../core/point_cloud.h"

namespace sieve::io {

bool parseUnsigned(std::string_view text, std::size_t& value);
bool parseDouble(std::string_view text, double& value);  // accepts nan, inf

// Walks whitespace-separated tokens of a text body; a token never crosses a line end unless asked to.
class TextCursor {
 public:
  TextCursor(const std::string& data, std::size_t start, std::string file)
      : data_(data), pos_(start), file_(std::move(file)) {}
  std::size_t position() const { return pos_; }
  std::string_view token(const char* what);  // next token on any line; throws InputError at the end
  double number(const char* what);           // next token as a number
  void skipLine();                           // to the start of the next line

 private:
  const std::string& data_;
  std::size_t pos_;
  std::string file_;
};

void appendFloat(std::string& out, float value);
void appendDouble(std::string& out, double value);
void appendValue(std::string& out, double value, ScalarType type);  // integers without a decimal point

}  // namespace sieve::io

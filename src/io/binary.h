// Bounds-checked little/big-endian access to an in-memory file, shared by the binary readers and writers.
// Every read past the end throws InputError("truncated ..."), so untrusted headers never overrun a buffer.
#pragma once

#include <cstdint>
#include <cstring>
#include <string>

#include "../core/errors.h"
#include "../core/point_cloud.h"

namespace sieve::io {

template <typename T>
T byteSwapped(T value) {
  unsigned char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));
  for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(bytes[i], bytes[sizeof(T) - 1 - i]);
  std::memcpy(&value, bytes, sizeof(T));
  return value;
}

class ByteReader {
 public:
  ByteReader(const std::string& data, std::string file, bool bigEndian = false)
      : data_(reinterpret_cast<const unsigned char*>(data.data())),
        size_(data.size()),
        file_(std::move(file)),
        bigEndian_(bigEndian) {}
  ByteReader(const unsigned char* data, std::size_t size, std::string file, bool bigEndian = false)
      : data_(data), size_(size), file_(std::move(file)), bigEndian_(bigEndian) {}

  std::size_t position() const { return pos_; }
  std::size_t size() const { return size_; }
  std::size_t remaining() const { return size_ - pos_; }
  void seek(std::size_t pos, const char* what) {
    if (pos > size_) fail(what);
    pos_ = pos;
  }
  void skip(std::size_t bytes, const char* what) {
    if (bytes > remaining()) fail(what);
    pos_ += bytes;
  }
  template <typename T>
  T read(const char* what) {
    if (sizeof(T) > remaining()) fail(what);
    T value;
    std::memcpy(&value, data_ + pos_, sizeof(T));
    pos_ += sizeof(T);
    return bigEndian_ ? byteSwapped(value) : value;
  }
  std::string readString(std::size_t bytes, const char* what) {
    if (bytes > remaining()) fail(what);
    std::string s(reinterpret_cast<const char*>(data_ + pos_), bytes);
    pos_ += bytes;
    auto nul = s.find('\0');
    return nul == std::string::npos ? s : s.substr(0, nul);
  }
  const unsigned char* pointer(std::size_t bytes, const char* what) {
    if (bytes > remaining()) fail(what);
    const unsigned char* p = data_ + pos_;
    pos_ += bytes;
    return p;
  }
  [[noreturn]] void fail(const char* what) const {
    throw InputError(file_, std::string("truncated ") + what);
  }

 private:
  const unsigned char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  std::string file_;
  bool bigEndian_;
};

// One typed scalar at p (host = little-endian unless swap), as double.
double decodeScalar(const unsigned char* p, ScalarType type, bool swap);
// Appends value encoded as type to out (little-endian unless swap). Integers are rounded and saturated.
void encodeScalar(std::string& out, double value, ScalarType type, bool swap);

template <typename T>
void appendLittle(std::string& out, T value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

}  // namespace sieve::io

// A minimal PNG writer (RFC 2083: 8-bit RGB, one IDAT of zlib-deflated rows, filter 0) for the report's
// pictures, so that the report needs no image library and the bytes are the same on every run.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sieve {

struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes per pixel
  RgbImage() = default;
  RgbImage(int w, int h, std::uint8_t r, std::uint8_t g, std::uint8_t b);
  void set(int x, int y, std::uint8_t r, std::uint8_t g, std::uint8_t b);
};

// The PNG file's bytes.
std::string encodePng(const RgbImage& image);
// The same as a data: URI for an <img> of a self-contained HTML page.
std::string pngDataUri(const RgbImage& image);

}  // namespace sieve

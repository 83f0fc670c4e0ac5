#include "map_picture.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <string>

#include "../core/classes.h"
#include "class_colours.h"

namespace sieve {

namespace {

// A 5 x 7 bitmap font (the classic character-LCD glyphs), capitals, digits, space, '.', '-': each row's five
// bits, the leftmost the highest.
const std::uint8_t* glyph(char ch) {
  static const std::uint8_t kLetters[26][7] = {
      {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}, {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E},
      {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E},
      {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}, {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}, {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11},
      {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}, {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C},
      {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}, {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F},
      {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}, {0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11},
      {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10},
      {0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D}, {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11},
      {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}, {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04},
      {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}, {0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04},
      {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A}, {0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11},
      {0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F}};
  static const std::uint8_t kDigits[10][7] = {
      {0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E}, {0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E},
      {0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F}, {0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E},
      {0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02}, {0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E},
      {0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E}, {0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08},
      {0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E}, {0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C}};
  static const std::uint8_t kDot[7] = {0, 0, 0, 0, 0, 0x0C, 0x0C}, kDash[7] = {0, 0, 0, 0x1F, 0, 0, 0},
                            kSpace[7] = {0, 0, 0, 0, 0, 0, 0};
  const char up = char(std::toupper(static_cast<unsigned char>(ch)));
  if (up >= 'A' && up <= 'Z') return kLetters[up - 'A'];
  if (up >= '0' && up <= '9') return kDigits[up - '0'];
  if (up == '.') return kDot;
  if (up == '-') return kDash;
  return kSpace;
}

// Text at (x, y) (its top-left), each font pixel drawn as scale x scale pixels.
void drawText(RgbImage& image, int x, int y, const std::string& text, int scale) {
  for (const char ch : text) {
    const std::uint8_t* rows = glyph(ch);
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 5; ++c)
        if (rows[r] & (0x10 >> c))
          for (int dy = 0; dy < scale; ++dy)
            for (int dx = 0; dx < scale; ++dx) {
              const int px = x + c * scale + dx, py = y + r * scale + dy;
              if (px >= 0 && py >= 0 && px < image.width && py < image.height) image.set(px, py, 0, 0, 0);
            }
    x += 6 * scale;
  }
}

void fillRect(RgbImage& image, int x0, int y0, int w, int h, const std::array<std::uint8_t, 3>& c) {
  for (int y = std::max(0, y0); y < std::min(image.height, y0 + h); ++y)
    for (int x = std::max(0, x0); x < std::min(image.width, x0 + w); ++x) image.set(x, y, c[0], c[1], c[2]);
}

// Blue (low) - green - yellow - red (high).
std::array<std::uint8_t, 3> heightColour(double t) {
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(2 * t - 0.5, 0.0, 1.0),
               g = t < 0.75 ? std::clamp(2 * t, 0.0, 1.0) : 4 * (1 - t), b = std::clamp(1 - 2 * t, 0.0, 1.0);
  return {std::uint8_t(40 + 215 * r), std::uint8_t(40 + 200 * g), std::uint8_t(60 + 195 * b)};
}

struct Frame {
  double minX = 0, minY = 0, scale = 0.1;
  int width = 1, height = 1;
  bool pixel(double x, double y, int& px, int& py) const {
    px = int(std::floor((x - minX) / scale));
    py = height - 1 - int(std::floor((y - minY) / scale));
    return px >= 0 && py >= 0 && px < width && py < height;
  }
};

Frame frameOf(const PointCloud& map, double metresPerPixel) {
  Frame f;
  double maxX = -1e300, maxY = -1e300;
  f.minX = f.minY = 1e300;
  for (const auto& p : map.points) {
    if (!isValidPoint(p)) continue;
    f.minX = std::min(f.minX, double(p.x)), maxX = std::max(maxX, double(p.x));
    f.minY = std::min(f.minY, double(p.y)), maxY = std::max(maxY, double(p.y));
  }
  if (f.minX > maxX) f.minX = f.minY = maxX = maxY = 0;
  f.scale =
      metresPerPixel > 0 ? metresPerPixel : std::max(0.1, std::max(maxX - f.minX, maxY - f.minY) / 2000.0);
  f.width = int(std::floor((maxX - f.minX) / f.scale)) + 1;
  f.height = int(std::floor((maxY - f.minY) / f.scale)) + 1;
  return f;
}

// A bar of a round length (1, 2 or 5 x 10^k m) about a fifth of the width, bottom left, labelled.
void drawScaleBar(RgbImage& image, double scale) {
  const double target = image.width * scale / 5;
  double length = std::pow(10.0, std::floor(std::log10(std::max(target, 1e-3))));
  for (const double m : {5.0, 2.0, 1.0})
    if (length * m <= target) {
      length *= m;
      break;
    }
  const int pixels = std::max(1, int(std::lround(length / scale)));
  const int x = 10, y = image.height - 16;
  fillRect(image, x - 4, y - 14, pixels + 8, 26, {255, 255, 255});
  fillRect(image, x, y, pixels, 4, {0, 0, 0});
  drawText(image, x, y - 11, (length >= 1 ? std::to_string(long(length)) : std::to_string(length)) + " M", 1);
}

}  // namespace

RgbImage drawSegmentThumbnail(const PointCloud& segment, std::uint8_t classCode, int size) {
  RgbImage image(size, size, 255, 255, 255);
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
  for (const auto& p : segment.points) {
    if (!isValidPoint(p)) continue;
    minX = std::min(minX, double(p.x)), maxX = std::max(maxX, double(p.x));
    minY = std::min(minY, double(p.y)), maxY = std::max(maxY, double(p.y));
  }
  if (minX > maxX) return image;
  const double scale = std::max({maxX - minX, maxY - minY, 0.05}) / (size - 4);
  const auto c = classColour(classCode);
  for (const auto& p : segment.points) {
    if (!isValidPoint(p)) continue;
    const int x = 2 + int((p.x - minX) / scale), y = size - 3 - int((p.y - minY) / scale);
    if (x >= 0 && y >= 0 && x < size && y < size) image.set(x, y, c[0], c[1], c[2]);
  }
  return image;
}

double mapPictureScale(const PointCloud& map, double metresPerPixel) {
  return frameOf(map, metresPerPixel).scale;
}

RgbImage drawMapPicture(const PointCloud& map, const std::vector<std::array<double, 2>>& trajectory,
                        MapColouring colouring, double metresPerPixel) {
  const Frame f = frameOf(map, metresPerPixel);
  RgbImage image(f.width, f.height, 255, 255, 255);
  // The highest return of each pixel decides its colour (what one sees from above).
  std::vector<float> top(std::size_t(f.width) * std::size_t(f.height),
                         -std::numeric_limits<float>::infinity());
  std::vector<std::uint32_t> which(top.size(), 0);
  std::vector<float> heights;
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Point3f& p = map.points[i];
    int px, py;
    if (!isValidPoint(p) || !f.pixel(p.x, p.y, px, py)) continue;
    const std::size_t k = std::size_t(py) * std::size_t(f.width) + std::size_t(px);
    if (p.z > top[k]) top[k] = p.z, which[k] = std::uint32_t(i);
    heights.push_back(p.z);
  }
  float low = 0, high = 1;
  if (!heights.empty()) {  // the 2nd and 98th percentiles: a few high returns do not wash the ramp out
    std::sort(heights.begin(), heights.end());
    low = heights[heights.size() / 50];
    high = std::max(low + 0.1f, heights[heights.size() - 1 - heights.size() / 50]);
  }
  std::vector<bool> present(256, false);
  for (std::size_t k = 0; k < top.size(); ++k) {
    if (!std::isfinite(top[k])) continue;
    const std::uint8_t cls = map.classification.empty() ? 1 : map.classification[which[k]];
    present[cls] = true;
    const auto c =
        colouring == MapColouring::ByClass ? classColour(cls) : heightColour((top[k] - low) / (high - low));
    image.set(int(k % std::size_t(f.width)), int(k / std::size_t(f.width)), c[0], c[1], c[2]);
  }
  // The trajectory, dark red, two pixels wide.
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const auto& a = trajectory[k];
    const auto& b = k + 1 < trajectory.size() ? trajectory[k + 1] : a;
    const int steps = std::max(1, int(std::hypot(b[0] - a[0], b[1] - a[1]) / (0.5 * f.scale)));
    for (int s = 0; s <= steps; ++s) {
      int px, py;
      if (f.pixel(a[0] + (b[0] - a[0]) * s / steps, a[1] + (b[1] - a[1]) * s / steps, px, py))
        fillRect(image, px - 1, py - 1, 2, 2, {150, 0, 0});
    }
  }
  // The legend, top left: the classes drawn, or the height ramp's ends.
  int y = 6;
  if (colouring == MapColouring::ByClass) {
    for (int cls = 0; cls < 256; ++cls) {
      if (!present[std::size_t(cls)]) continue;
      const std::string name = className(std::uint8_t(cls));
      fillRect(image, 4, y - 2, 14 + 6 * int(name.size()) + 8, 13, {255, 255, 255});
      fillRect(image, 6, y, 9, 9, classColour(std::uint8_t(cls)));
      drawText(image, 20, y + 1, name, 1);
      y += 13;
    }
  } else {
    const std::string lowText = std::to_string(long(std::lround(low + map.origin[2]))) + " M",
                      highText = std::to_string(long(std::lround(high + map.origin[2]))) + " M";
    fillRect(image, 4, y - 2, 120, 26, {255, 255, 255});
    for (int k = 0; k < 60; ++k) fillRect(image, 6 + k, y, 1, 9, heightColour(k / 59.0));
    drawText(image, 70, y + 1, highText, 1);
    drawText(image, 6, y + 12, lowText, 1);
  }
  drawScaleBar(image, f.scale);
  return image;
}

}  // namespace sieve

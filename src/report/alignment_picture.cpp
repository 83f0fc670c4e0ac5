#include "alignment_picture.h"

#include <algorithm>
#include <cmath>

namespace sieve {

namespace {

struct Colour {
  std::uint8_t r, g, b;
};
constexpr Colour kTemplate{60, 110, 220};  // blue, drawn first
constexpr Colour kTest{230, 70, 40};       // red over it
constexpr Colour kFrame{200, 200, 200};
constexpr Colour kGround{150, 150, 150};

struct View {
  int left = 0, panel = 0;
  double minU = 0, minV = 0, scale = 1;  // metres to pixels
  void plot(RgbImage& image, double u, double v, Colour c) const {
    const int x = left + int(std::lround((u - minU) * scale));
    const int y = panel - 1 - int(std::lround((v - minV) * scale));
    if (x < left || x >= left + panel) return;
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx)
        if (x + dx < left + panel) image.set(x + dx, y - dy, c.r, c.g, c.b);
  }
};

void drawFrame(RgbImage& image, int left, int panel) {
  for (int k = 0; k < panel; ++k) {
    image.set(left + k, 0, kFrame.r, kFrame.g, kFrame.b);
    image.set(left + k, panel - 1, kFrame.r, kFrame.g, kFrame.b);
    image.set(left, k, kFrame.r, kFrame.g, kFrame.b);
    image.set(left + panel - 1, k, kFrame.r, kFrame.g, kFrame.b);
  }
}

}  // namespace

RgbImage drawAlignment(const std::vector<Eigen::Vector3f>& testInTemplate,
                       const std::vector<Eigen::Vector3f>& tmpl, int panel) {
  RgbImage image(2 * panel, panel, 255, 255, 255);
  Eigen::Vector3f lo(1e9f, 1e9f, 0), hi(-1e9f, -1e9f, 0.5f);
  for (const auto* cloud : {&testInTemplate, &tmpl})
    for (const Eigen::Vector3f& p : *cloud) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  if (lo.x() > hi.x()) lo.x() = lo.y() = -1, hi.x() = hi.y() = 1;
  lo.z() = std::min(lo.z(), 0.0f);  // the ground (z = 0) always in the side view
  // One scale for both views, so that a metre looks the same in each; a 6 % margin.
  const double span =
      std::max({double(hi.x() - lo.x()), double(hi.y() - lo.y()), double(hi.z() - lo.z()), 0.5});
  const double scale = double(panel - 2) / (span * 1.12);
  const double cx = 0.5 * (lo.x() + hi.x()), cy = 0.5 * (lo.y() + hi.y());
  const double half = 0.5 * double(panel - 2) / scale;
  const View top{0, panel, cx - half, cy - half, scale};
  const View side{panel, panel, cx - half, double(lo.z()) - 0.06 * span, scale};
  for (double u = side.minU; u < side.minU + 2 * half; u += 0.5 / scale) side.plot(image, u, 0, kGround);
  for (const Eigen::Vector3f& p : tmpl)
    top.plot(image, p.x(), p.y(), kTemplate), side.plot(image, p.x(), p.z(), kTemplate);
  for (const Eigen::Vector3f& p : testInTemplate)
    top.plot(image, p.x(), p.y(), kTest), side.plot(image, p.x(), p.z(), kTest);
  drawFrame(image, 0, panel);
  drawFrame(image, panel, panel);
  return image;
}

}  // namespace sieve

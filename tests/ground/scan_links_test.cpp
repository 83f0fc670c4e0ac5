// Scan links (src/ground/scan_links.h) on small scenes cast analytically: a raster station looking at boxes
// on flat ground, so each case shows exactly one geometry.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "core/angles.h"
#include "core/classes.h"
#include "ground/column_ground.h"
#include "ground/scan_links.h"
#include "ground/scan_segmenter.h"

namespace sieve {
namespace {

constexpr double kGroundZ = -1.5;  // the station stands 1.5 m above flat ground

struct Box {
  std::array<double, 3> min, max;
};

// A raster station at the origin: columns of elevation sweeps, one return per ray at the nearest box or the
// ground (none beyond 80 m). label: 0 ground, k + 1 box k.
struct Station {
  PointCloud cloud;
  std::vector<int> label;
};

Station castStation(const std::vector<Box>& boxes, double azimuthFromDeg, double azimuthToDeg,
                    double azimuthStepDeg = 0.2, double elevationStepDeg = 0.1) {
  Station s;
  const int columns = int(std::lround((azimuthToDeg - azimuthFromDeg) / azimuthStepDeg));
  const int rows = int(std::lround(40 / elevationStepDeg));  // -30 .. 10 deg
  for (int c = 0; c <= columns; ++c) {
    const double azimuth = (azimuthFromDeg + c * azimuthStepDeg) * kPi / 180;
    for (int r = 0; r <= rows; ++r) {
      const double elevation = (-30 + r * elevationStepDeg) * kPi / 180;
      const double d[3] = {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth),
                           std::sin(elevation)};
      double best = d[2] < 0 ? kGroundZ / d[2] : 1e9;
      int hit = 0;
      for (std::size_t k = 0; k < boxes.size(); ++k) {  // slab test
        double enter = 0, leave = 1e9;
        for (int a = 0; a < 3; ++a) {
          if (std::abs(d[a]) < 1e-12) {
            if (0 < boxes[k].min[std::size_t(a)] || 0 > boxes[k].max[std::size_t(a)]) leave = -1;
            continue;
          }
          double t0 = boxes[k].min[std::size_t(a)] / d[a], t1 = boxes[k].max[std::size_t(a)] / d[a];
          if (t0 > t1) std::swap(t0, t1);
          enter = std::max(enter, t0);
          leave = std::min(leave, t1);
        }
        if (enter <= leave && enter > 0 && enter < best) {
          best = enter;
          hit = int(k) + 1;
        }
      }
      if (best > 80) continue;
      s.cloud.points.push_back({float(best * d[0]), float(best * d[1]), float(best * d[2])});
      s.label.push_back(hit);
    }
  }
  return s;
}

// The share of box `box`'s points in its most common segment, and how many points of other boxes that segment
// holds.
struct Coverage {
  double share = 0;
  std::size_t others = 0;
};

Coverage coverage(const Station& s, const ColumnGroundResult& r, int box) {
  std::map<std::uint32_t, std::size_t> bySegment;
  std::size_t points = 0;
  for (std::size_t i = 0; i < s.label.size(); ++i)
    if (s.label[i] == box) {
      ++points;
      if (r.segment[i]) ++bySegment[r.segment[i]];
    }
  Coverage c;
  if (bySegment.empty()) return c;
  const auto best = std::max_element(bySegment.begin(), bySegment.end(),
                                     [](const auto& a, const auto& b) { return a.second < b.second; });
  c.share = double(best->second) / double(points);
  for (std::size_t i = 0; i < s.label.size(); ++i)
    c.others += s.label[i] != box && s.label[i] != 0 && r.segment[i] == best->first;
  return c;
}

// The columns with the tls preset's scan links (configs/tls.toml's [segment] table).
ColumnGroundParams withScanLinks() {
  const SensorModel tls = loadSensorPreset("tls");
  ColumnGroundParams p;
  p.scanLinks = scanSegmentationParamsFor(&tls).columns.scanLinks;
  return p;
}

// A car-sized box beside the station's line of sight: its near side is seen at 80-84 deg incidence.
const Box kCar{{12.0, 1.8, kGroundZ + 0.3}, {16.5, 3.6, kGroundZ + 1.5}};

TEST(ScanLinks, MeasuresTheGridSteps) {
  const Station s = castStation({kCar}, -20, 20, 0.25, 0.12);
  double azimuth = 0, elevation = 0;
  ASSERT_TRUE(measureScanSteps(s.cloud, {0, 0, 0}, azimuth, elevation));
  EXPECT_NEAR(azimuth * 180 / kPi, 0.25, 0.0025);
  EXPECT_NEAR(elevation * 180 / kPi, 0.12, 0.0012);
  // No valid returns, or all at one angle: nothing to measure.
  PointCloud empty, pile;
  pile.points.assign(100, {5.0f, 1.0f, 0.0f});
  EXPECT_FALSE(measureScanSteps(empty, {0, 0, 0}, azimuth, elevation));
  EXPECT_FALSE(measureScanSteps(pile, {0, 0, 0}, azimuth, elevation));
}

TEST(ScanLinks, JoinTheStripsOfASurfaceSeenAtAGrazingAngle) {
  const Station s = castStation({kCar}, -5, 30);
  ColumnGroundResult plain, linked;
  segmentByColumns(s.cloud, {}, plain);
  segmentByColumns(s.cloud, withScanLinks(), linked);
  const Coverage before = coverage(s, plain, 1), after = coverage(s, linked, 1);
  std::printf(
      "car side at a grazing angle: largest segment holds %.3f of the car, %.3f with scan links "
      "(%zu angle links, %zu line links)\n",
      before.share, after.share, linked.stats.scanLinks.angleLinks, linked.stats.scanLinks.lineLinks);
  EXPECT_LT(before.share, 0.97);  // voxel adjacency alone cuts the side into strips
  EXPECT_GT(after.share, 0.99);
  EXPECT_GT(linked.stats.scanLinks.lineLinks, 0u);
}

TEST(ScanLinks, KeepAPersonInFrontOfAWallApart) {
  // A person-sized box 0.3 m in front of a wall 10 m away.
  const Box wall{{10.0, -5.0, kGroundZ}, {10.3, 5.0, kGroundZ + 3.0}};
  const Box person{{9.45, -0.25, kGroundZ}, {9.7, 0.25, kGroundZ + 1.8}};
  const Station s = castStation({wall, person}, -30, 30);
  ColumnGroundResult linked;
  segmentByColumns(s.cloud, withScanLinks(), linked);
  const Coverage p = coverage(s, linked, 2), w = coverage(s, linked, 1);
  EXPECT_GT(p.share, 0.95);
  EXPECT_EQ(p.others, 0u);
  EXPECT_GT(w.share, 0.95);
  EXPECT_EQ(w.others, 0u);
}

TEST(ScanLinks, KeepTwoCarsInARowApart) {
  // Parked 0.8 m apart (closer than scan-link-distance) along one kerb: their sides are one line, but the
  // ground seen between them blocks links across the gap, and the gap breaks the line's even spacing.
  const Box second{{17.3, 1.8, kGroundZ + 0.3}, {21.8, 3.6, kGroundZ + 1.5}};
  const Station s = castStation({kCar, second}, -5, 30);
  ColumnGroundResult linked;
  segmentByColumns(s.cloud, withScanLinks(), linked);
  const Coverage a = coverage(s, linked, 1), b = coverage(s, linked, 2);
  EXPECT_EQ(a.others, 0u);
  EXPECT_EQ(b.others, 0u);
  EXPECT_GT(a.share, 0.97);
}

// Every point its own group: any link the search finds shows in `links`.
std::vector<std::int32_t> ownGroups(std::size_t n) {
  std::vector<std::int32_t> group(n);
  for (std::size_t i = 0; i < n; ++i) group[i] = std::int32_t(i);
  return group;
}

TEST(ScanLinks, OffByDefaultAndHarmlessOnDegenerateInput) {
  const PointCloud car = castStation({kCar}, -5, 30).cloud;
  std::vector<std::pair<std::int32_t, std::int32_t>> links;
  ScanLinkStats stats;
  ScanLinkParams params;  // distance and line distance 0: off
  findScanLinks(car, ownGroups(car.size()), params, links, stats);
  EXPECT_TRUE(links.empty());
  params.distance = 1.0;
  params.lineDistance = 2.0;
  findScanLinks(car, ownGroups(car.size()), params, links, stats);
  EXPECT_GT(links.size(), 80000u);  // on, the same cloud links its neighbours (measured 89,119)
  // Coordinates whose squares overflow a float: their angles are not finite, they are left out, and the rest
  // still links.
  PointCloud huge = car;
  for (std::size_t k = 0; k < huge.size(); k += 7) huge.points[k] = {3e38f, -3e38f, 1e38f};
  links.clear();
  findScanLinks(huge, ownGroups(huge.size()), params, links, stats);
  EXPECT_GT(links.size(), 65000u);  // measured 76,280: a seventh of the points and their links gone
  for (const auto& [a, b] : links) EXPECT_TRUE(a % 7 != 0 && b % 7 != 0) << a << " " << b;
  // All points in one cell, and a cloud with no valid point: no links, no crash.
  PointCloud pile;
  pile.points.assign(1000, {5.0f, 0.0f, 0.0f});
  links.clear();
  findScanLinks(pile, ownGroups(pile.size()), params, links, stats);
  EXPECT_TRUE(links.empty());
  PointCloud invalid;
  invalid.points.assign(10, {std::nanf(""), 0.0f, 0.0f});
  findScanLinks(invalid, ownGroups(invalid.size()), params, links, stats);
  EXPECT_TRUE(links.empty());
}

}  // namespace
}  // namespace sieve

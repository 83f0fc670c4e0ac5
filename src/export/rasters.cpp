#include "rasters.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "../core/angles.h"
#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/format.h"

namespace sieve {

namespace {

constexpr float kUnknown = std::numeric_limits<float>::quiet_NaN();

struct Grid {
  int width = 0, height = 0;
  double x0 = 0, y0 = 0, cell = 1;  // lower-left corner
  // Row 0 at the top: the cell's row counts down from the largest y.
  bool index(double x, double y, std::size_t& at) const {
    const auto col = std::int64_t(std::floor((x - x0) / cell));
    const auto rowFromBottom = std::int64_t(std::floor((y - y0) / cell));
    if (col < 0 || col >= width || rowFromBottom < 0 || rowFromBottom >= height) return false;
    at = std::size_t(height - 1 - rowFromBottom) * std::size_t(width) + std::size_t(col);
    return true;
  }
};

Grid gridOver(const PointCloud& map, const RasterParams& params, const std::string& mapName) {
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300;
  for (const auto& p : map.points) {
    if (!isValidPoint(p)) continue;
    minX = std::min(minX, double(p.x)), maxX = std::max(maxX, double(p.x));
    minY = std::min(minY, double(p.y)), maxY = std::max(maxY, double(p.y));
  }
  if (minX > maxX) throw InputError(mapName, "the map has no valid points to rasterise");
  Grid g;
  g.cell = params.cellSize;
  g.x0 = std::floor(minX / g.cell) * g.cell;
  g.y0 = std::floor(minY / g.cell) * g.cell;
  const double w = std::floor((maxX - g.x0) / g.cell) + 1, h = std::floor((maxY - g.y0) / g.cell) + 1;
  if (w * h > double(params.maxCells))
    throw InputError(mapName, "rasters of " + formatFixed(w, 0) + " x " + formatFixed(h, 0) + " cells at " +
                                  formatFixed(g.cell, 2) + " m exceed max-raster-cells " +
                                  std::to_string(params.maxCells) + " (give a larger --cell-size)");
  g.width = int(w);
  g.height = int(h);
  return g;
}

// Horn's (1981) gradient over the 3 x 3 neighbourhood, in degrees; NaN unless all nine are known.
std::vector<float> slopeOf(const std::vector<float>& z, int width, int height, double cell) {
  std::vector<float> slope(z.size(), kUnknown);
  auto at = [&](int r, int c) { return double(z[std::size_t(r) * std::size_t(width) + std::size_t(c)]); };
  for (int r = 1; r + 1 < height; ++r)
    for (int c = 1; c + 1 < width; ++c) {
      double n[3][3];
      bool known = true;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
          known = known && std::isfinite(n[dr + 1][dc + 1] = at(r + dr, c + dc));
      if (!known) continue;
      const double dzdx =
          ((n[0][2] + 2 * n[1][2] + n[2][2]) - (n[0][0] + 2 * n[1][0] + n[2][0])) / (8 * cell);
      const double dzdy =
          ((n[0][0] + 2 * n[0][1] + n[0][2]) - (n[2][0] + 2 * n[2][1] + n[2][2])) / (8 * cell);
      slope[std::size_t(r) * std::size_t(width) + std::size_t(c)] =
          float(std::atan(std::hypot(dzdx, dzdy)) * 180.0 / kPi);
    }
  return slope;
}

}  // namespace

namespace {

// Ground elevation per cell: the mean z of its ground points (relative to the map's origin); NaN where none.
std::vector<float> meanGroundHeights(const PointCloud& map, const Grid& g, std::size_t cells) {
  std::vector<double> sum(cells, 0);
  std::vector<std::uint32_t> count(cells, 0);
  for (std::size_t i = 0; i < map.size(); ++i) {
    std::size_t at;
    if (!map.classification.empty() && map.classification[i] == code(PointClass::Ground) &&
        isValidPoint(map.points[i]) && g.index(map.points[i].x, map.points[i].y, at)) {
      sum[at] += map.points[i].z;
      ++count[at];
    }
  }
  std::vector<float> ground(cells, kUnknown);
  for (std::size_t k = 0; k < cells; ++k)
    if (count[k]) ground[k] = float(sum[k] / count[k]);
  return ground;
}

struct ObjectHeights {
  std::vector<float> lowest;                   // m above the ground: the lowest object return; NaN where none
  std::vector<float> lowestObstacle;           // m above the ground: the lowest object return above max-step
  std::vector<std::uint8_t> overUnseenGround;  // an object return where no ground was seen
};

// Object returns are neither ground nor noise; unclassified maps count every point as an object.
ObjectHeights objectHeights(const PointCloud& map, const Grid& g, const std::vector<float>& ground,
                            double maxStep) {
  ObjectHeights h;
  h.lowest.assign(ground.size(), kUnknown);
  h.lowestObstacle.assign(ground.size(), kUnknown);
  h.overUnseenGround.assign(ground.size(), 0);
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Point3f& p = map.points[i];
    std::size_t at;
    if (!isValidPoint(p) || !g.index(p.x, p.y, at)) continue;
    const std::uint8_t c =
        map.classification.empty() ? code(PointClass::Unclassified) : map.classification[i];
    if (c == code(PointClass::Ground) || c == code(PointClass::Noise)) continue;
    if (!std::isfinite(ground[at])) {
      h.overUnseenGround[at] = 1;
      continue;
    }
    const float above = std::max(0.0f, p.z - ground[at]);
    if (!(above >= h.lowest[at])) h.lowest[at] = above;  // NaN compares false: the first one sets it
    if (above > maxStep && !(above >= h.lowestObstacle[at])) h.lowestObstacle[at] = above;
  }
  return h;
}

// Traversable: known ground, not too steep, nothing between max-step (what the robot steps over: a curb, a
// stray low return) and the robot's height above it. A cell with an object and no ground seen under it (a
// car's roof hides it) is occupied.
std::vector<std::uint8_t> traversability(const std::vector<float>& ground, const std::vector<float>& slope,
                                         const ObjectHeights& objects, const RasterParams& params) {
  std::vector<std::uint8_t> t(ground.size(), 205);
  for (std::size_t k = 0; k < ground.size(); ++k) {
    if (std::isfinite(ground[k])) {
      const bool steep = std::isfinite(slope[k]) && slope[k] > params.maxSlopeDeg;
      const bool low = objects.lowestObstacle[k] < params.robotHeight;  // false for NaN
      t[k] = steep || low ? 0 : 254;
    } else if (objects.overUnseenGround[k]) {
      t[k] = 0;
    }
  }
  return t;
}

}  // namespace

MapRasters computeRasters(const PointCloud& map, const RasterParams& params, const std::string& mapName) {
  const Grid g = gridOver(map, params, mapName);
  const std::size_t cells = std::size_t(g.width) * std::size_t(g.height);
  MapRasters r;
  r.width = g.width;
  r.height = g.height;
  r.cell = g.cell;
  r.lowerLeft = {g.x0, g.y0};
  const std::vector<float> ground = meanGroundHeights(map, g, cells);
  const ObjectHeights objects = objectHeights(map, g, ground, params.maxStep);
  r.elevation.assign(cells, kUnknown);
  for (std::size_t k = 0; k < cells; ++k)
    if (std::isfinite(ground[k])) r.elevation[k] = float(map.origin[2] + ground[k]);
  r.clearance = objects.lowest;
  r.slope = slopeOf(ground, g.width, g.height, g.cell);
  r.traversable = traversability(ground, r.slope, objects, params);
  return r;
}

std::string traversabilityPgm(const MapRasters& r) {
  std::string pgm = "P5\n" + std::to_string(r.width) + " " + std::to_string(r.height) + "\n255\n";
  pgm.append(reinterpret_cast<const char*>(r.traversable.data()), r.traversable.size());
  return pgm;
}

std::string traversabilityYaml(const MapRasters& r, const std::string& pgmName) {
  return "# ROS map_server: origin is the lower-left pixel's corner (m, relative to the map's origin in "
         "export.json); the image's first row is the top one\nimage: " +
         pgmName + "\nresolution: " + formatFixed(r.cell, 4) + "\norigin: [" +
         formatFixed(r.lowerLeft[0], 4) + ", " + formatFixed(r.lowerLeft[1], 4) +
         ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
}

}  // namespace sieve

#include "wavefront_planner.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <queue>

#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/format.h"

namespace sieve {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// Cells free on the mean elevation map: the mean z of all (non-noise) returns of a cell against its ground; a
// cell whose mean stands more than max-step above the ground (a canopy, a car, a rope) is blocked.
void blockByMeanMap(const PointCloud& map, const MapRasters& rasters, const PlanParams& params,
                    PlanGrid& grid) {
  const std::size_t cells = grid.free.size();
  std::vector<double> sum(cells, 0);
  std::vector<std::uint32_t> count(cells, 0);
  for (std::size_t i = 0; i < map.size(); ++i) {
    const Point3f& p = map.points[i];
    if (!isValidPoint(p) || (!map.classification.empty() && map.classification[i] == code(PointClass::Noise)))
      continue;
    const auto col = std::int64_t(std::floor((p.x - grid.lowerLeft[0]) / grid.cell));
    const auto up = std::int64_t(std::floor((p.y - grid.lowerLeft[1]) / grid.cell));
    if (col < 0 || col >= grid.width || up < 0 || up >= grid.height) continue;
    const std::size_t k = std::size_t(grid.height - 1 - up) * std::size_t(grid.width) + std::size_t(col);
    sum[k] += p.z;
    ++count[k];
  }
  for (std::size_t k = 0; k < cells; ++k) {
    const double ground = double(rasters.elevation[k]) - map.origin[2];
    const bool known = count[k] && std::isfinite(ground);
    const bool steep = std::isfinite(rasters.slope[k]) && rasters.slope[k] > params.raster.maxSlopeDeg;
    grid.free[k] = known && !steep && sum[k] / count[k] - ground <= params.raster.maxStep;
  }
}

// The unseen cells within `radius` of the trajectory's segments become free (sampled every quarter cell).
void freeAlongTrajectory(const MapRasters& rasters, const std::vector<std::array<double, 2>>& trajectory,
                         double radius, PlanGrid& grid) {
  const int reach = int(std::ceil(radius / grid.cell));
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    const auto& a = trajectory[k];
    const auto& b = k + 1 < trajectory.size() ? trajectory[k + 1] : a;
    const double length = std::hypot(b[0] - a[0], b[1] - a[1]);
    const int steps = std::max(1, int(std::ceil(length / (0.25 * grid.cell))));
    for (int s = 0; s <= steps; ++s) {
      const double x = a[0] + (b[0] - a[0]) * s / steps, y = a[1] + (b[1] - a[1]) * s / steps;
      const int col = int(std::floor((x - grid.lowerLeft[0]) / grid.cell));
      const int row = grid.height - 1 - int(std::floor((y - grid.lowerLeft[1]) / grid.cell));
      for (int dr = -reach; dr <= reach; ++dr)
        for (int dc = -reach; dc <= reach; ++dc) {
          const int r = row + dr, c = col + dc;
          if (r < 0 || c < 0 || r >= grid.height || c >= grid.width) continue;
          const double cx = grid.lowerLeft[0] + (c + 0.5) * grid.cell;
          const double cy = grid.lowerLeft[1] + (grid.height - 1 - r + 0.5) * grid.cell;
          const std::size_t at = std::size_t(r) * std::size_t(grid.width) + std::size_t(c);
          if (std::hypot(cx - x, cy - y) <= radius && rasters.traversable[at] == 205) grid.free[at] = 1;
        }
    }
  }
}

struct Cell {
  int row = 0, col = 0;
};

bool cellOf(const PlanGrid& g, const std::array<double, 2>& p, Cell& c) {
  c.col = int(std::floor((p[0] - g.lowerLeft[0]) / g.cell));
  c.row = g.height - 1 - int(std::floor((p[1] - g.lowerLeft[1]) / g.cell));
  return c.col >= 0 && c.col < g.width && c.row >= 0 && c.row < g.height;
}

std::array<double, 2> centreOf(const PlanGrid& g, const Cell& c) {
  return {g.lowerLeft[0] + (c.col + 0.5) * g.cell, g.lowerLeft[1] + (g.height - 1 - c.row + 0.5) * g.cell};
}

constexpr int kSteps[8][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}, {-1, -1}, {-1, 1}, {1, -1}, {1, 1}};

// A move from (r, c) by step s: onto a free cell, and a diagonal only when both cells beside it are free (no
// cutting a blocked corner). The wave front and the descent along it use the same rule.
bool canStep(const PlanGrid& g, int r, int c, const int s[2]) {
  const auto freeAt = [&](int row, int col) {
    return row >= 0 && col >= 0 && row < g.height && col < g.width &&
           g.free[std::size_t(row) * std::size_t(g.width) + std::size_t(col)] != 0;
  };
  if (!freeAt(r + s[0], c + s[1])) return false;
  return !(s[0] && s[1]) || (freeAt(r + s[0], c) && freeAt(r, c + s[1]));
}

// The wave front: each free cell's path length (m) to the goal, 8-connected (a diagonal step costs sqrt 2
// cells and may not cut a blocked corner); Dijkstra's order, so the front advances by distance.
std::vector<double> waveFront(const PlanGrid& g, const Cell& goal) {
  std::vector<double> d(g.free.size(), kInfinity);
  using Item = std::pair<double, std::size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> front;
  const auto at = [&](int r, int c) { return std::size_t(r) * std::size_t(g.width) + std::size_t(c); };
  d[at(goal.row, goal.col)] = 0;
  front.push({0.0, at(goal.row, goal.col)});
  while (!front.empty()) {
    const auto [dist, k] = front.top();
    front.pop();
    if (dist > d[k]) continue;
    const int r = int(k / std::size_t(g.width)), c = int(k % std::size_t(g.width));
    for (const auto& s : kSteps) {
      if (!canStep(g, r, c, s)) continue;
      const int nr = r + s[0], nc = c + s[1];
      const double next = dist + g.cell * (s[0] && s[1] ? std::sqrt(2.0) : 1.0);
      if (next < d[at(nr, nc)]) {
        d[at(nr, nc)] = next;
        front.push({next, at(nr, nc)});
      }
    }
  }
  return d;
}

// The nearest free cell within two cells (a goal or start drawn on an obstacle's edge), or the cell itself.
Cell nearestFree(const PlanGrid& g, Cell c) {
  const auto at = [&](int r, int col) { return std::size_t(r) * std::size_t(g.width) + std::size_t(col); };
  if (g.free[at(c.row, c.col)]) return c;
  for (int radius = 1; radius <= 2; ++radius)
    for (int dr = -radius; dr <= radius; ++dr)
      for (int dc = -radius; dc <= radius; ++dc) {
        const int r = c.row + dr, col = c.col + dc;
        if (r >= 0 && col >= 0 && r < g.height && col < g.width && g.free[at(r, col)]) return {r, col};
      }
  return c;
}

}  // namespace

PlanTerrain planTerrainFromName(const std::string& name) {
  if (name == "overhang") return PlanTerrain::OverhangAware;
  if (name == "mean-map") return PlanTerrain::MeanMap;
  throw UsageError("unknown terrain '" + name + "' (expected overhang or mean-map)");
}

const char* planTerrainName(PlanTerrain terrain) {
  return terrain == PlanTerrain::MeanMap ? "mean-map" : "overhang";
}

PlanGrid planGrid(const PointCloud& map, const std::vector<std::array<double, 2>>& trajectory,
                  const PlanParams& params, const std::string& mapName) {
  const MapRasters rasters = computeRasters(map, params.raster, mapName);
  PlanGrid grid;
  grid.width = rasters.width;
  grid.height = rasters.height;
  grid.cell = rasters.cell;
  grid.lowerLeft = rasters.lowerLeft;
  grid.free.resize(rasters.traversable.size());
  for (std::size_t k = 0; k < grid.free.size(); ++k) grid.free[k] = rasters.traversable[k] == 254;
  if (params.terrain == PlanTerrain::MeanMap) blockByMeanMap(map, rasters, params, grid);
  freeAlongTrajectory(rasters, trajectory, params.drivenRadius, grid);
  return grid;
}

Plan planThroughGoals(const PlanGrid& grid, const std::array<double, 2>& start,
                      const std::vector<std::array<double, 2>>& goals, const std::string& goalsName) {
  Plan plan;
  Cell here;
  if (!cellOf(grid, start, here)) {
    char text[160];
    std::snprintf(text, sizeof text, "the start (%.2f, %.2f) lies outside the map; give --start X Y",
                  start[0], start[1]);
    throw InputError(goalsName, text);
  }
  here = nearestFree(grid, here);
  plan.path.push_back(centreOf(grid, here));
  plan.legOfPoint.push_back(0);
  for (std::size_t g = 0; g < goals.size(); ++g) {
    Cell goal;
    if (!cellOf(grid, goals[g], goal))
      throw InputError(goalsName, "goal " + std::to_string(g + 1) + " (" + formatFixed(goals[g][0], 2) +
                                      ", " + formatFixed(goals[g][1], 2) + ") lies outside the map");
    goal = nearestFree(grid, goal);
    PlanLeg leg;
    leg.goal = goals[g];
    const std::vector<double> d = waveFront(grid, goal);
    const auto at = [&](const Cell& c) {
      return std::size_t(c.row) * std::size_t(grid.width) + std::size_t(c.col);
    };
    if (!std::isfinite(d[at(here)])) {
      plan.legs.push_back(leg);
      continue;
    }
    leg.reached = true;
    leg.length = d[at(here)];
    // Down the wave front: each step to the neighbour nearest the goal.
    while (d[at(here)] > 0) {
      Cell best = here;
      for (const auto& s : kSteps) {
        if (!canStep(grid, here.row, here.col, s)) continue;
        const Cell n{here.row + s[0], here.col + s[1]};
        if (d[at(n)] < d[at(best)]) best = n;
      }
      if (best.row == here.row && best.col == here.col) break;
      here = best;
      plan.path.push_back(centreOf(grid, here));
      plan.legOfPoint.push_back(int(g) + 1);
    }
    plan.length += leg.length;
    plan.legs.push_back(leg);
  }
  return plan;
}

}  // namespace sieve

// Overhang-aware path planning ([B] §2.3.3, docs/planning.md): a wave-front planner (a breadth-first distance
// transform, 8-connected, from the goal) over a traversability grid, visiting goals in order. The grid comes
// from the map's rasters, where a cell under a canopy or a rope is free when its clearance is at least the
// robot's height, or from a mean elevation map, where anything above the ground raises the cell (the
// comparison [B] makes).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"
#include "../export/rasters.h"

namespace sieve {

// What blocks a cell: the clearance under overhangs ([B] §2.3.3), or a mean elevation map's step.
enum class PlanTerrain { OverhangAware, MeanMap };
PlanTerrain planTerrainFromName(const std::string& name);  // overhang | mean-map
const char* planTerrainName(PlanTerrain terrain);          // the name planTerrainFromName takes

// `sieve plan`'s parameters (planParameters lists them).
struct PlanParams {
  RasterParams raster;  // cell-size, robot-height, max-slope, max-step (a mean-map cell whose mean stands
                        // this much above its ground is blocked)
  PlanTerrain terrain = PlanTerrain::OverhangAware;
  // m, driven-radius: cells no return reached this near the trajectory are free: the sensor's platform drove
  // there (a spinning sensor never sees the strip under itself)
  double drivenRadius = 1.5;
};

// Row 0 at the top, as MapRasters.
struct PlanGrid {
  int width = 0, height = 0;
  double cell = 0;
  std::array<double, 2> lowerLeft{0, 0};  // m, relative to the map's origin
  std::vector<std::uint8_t> free;         // 1 free, 0 blocked or unknown
};

// trajectory: the sensor's positions (x y relative to the map's origin), in order.
PlanGrid planGrid(const PointCloud& map, const std::vector<std::array<double, 2>>& trajectory,
                  const PlanParams& params, const std::string& mapName);

// The path to one goal.
struct PlanLeg {
  std::array<double, 2> goal{0, 0};  // m, relative to the map's origin
  bool reached = false;              // a path to it was found (else the next leg starts where this one did)
  double length = 0;                 // m, along the cells' centres
};

// The wave-front path through the goals in order.
struct Plan {
  std::vector<std::array<double, 2>> path;  // cell centres, relative to the map's origin
  std::vector<int> legOfPoint;              // the leg each path point belongs to (0 = the start)
  std::vector<PlanLeg> legs;                // one per goal, in order
  double length = 0;                        // m, of the reached legs
};

// From `start`, each goal in order; an unreachable goal is marked and skipped (the next leg starts where the
// last reached one ended). Throws InputError naming `goalsName` for a start or goal outside the grid.
Plan planThroughGoals(const PlanGrid& grid, const std::array<double, 2>& start,
                      const std::vector<std::array<double, 2>>& goals, const std::string& goalsName);

}  // namespace sieve

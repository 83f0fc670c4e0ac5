#include "plan_files.h"

#include <cmath>
#include <filesystem>
#include <sstream>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../core/partial_folder.h"
#include "../core/timing.h"
#include "../mapping/map_folder.h"
#include "../report/map_picture.h"
#include "../report/png.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

void writeFile(const fs::path& path, const std::string& bytes) {
  writeWholeFile(path.string(), bytes);
}

// The grid (free light, blocked dark), the path in red and the goals in blue (reached) or orange (not).
RgbImage planPicture(const PlanRun& run) {
  const PlanGrid& g = run.grid;
  RgbImage image(g.width, g.height, 40, 40, 40);
  for (int r = 0; r < g.height; ++r)
    for (int c = 0; c < g.width; ++c)
      if (g.free[std::size_t(r) * std::size_t(g.width) + std::size_t(c)]) image.set(c, r, 235, 235, 235);
  auto pixel = [&](const std::array<double, 2>& p, int& c, int& r) {
    c = int(std::floor((p[0] - g.lowerLeft[0]) / g.cell));
    r = g.height - 1 - int(std::floor((p[1] - g.lowerLeft[1]) / g.cell));
    return c >= 0 && r >= 0 && c < g.width && r < g.height;
  };
  int c, r;
  for (const auto& p : run.plan.path)
    if (pixel(p, c, r)) image.set(c, r, 220, 30, 30);
  for (const auto& leg : run.plan.legs)
    if (pixel(leg.goal, c, r))
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc)
          if (c + dc >= 0 && r + dr >= 0 && c + dc < g.width && r + dr < g.height)
            leg.reached ? image.set(c + dc, r + dr, 30, 80, 230) : image.set(c + dc, r + dr, 250, 150, 0);
  return image;
}

}  // namespace

std::vector<std::array<double, 2>> readGoals(const std::string& path) {
  std::istringstream in(readWholeFile(path));
  std::vector<std::array<double, 2>> goals;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    for (char& ch : line)
      if (ch == ',' || ch == ';' || ch == '\t' || ch == '\r') ch = ' ';
    std::istringstream fields(line);
    std::array<double, 2> g{};
    if (line.find_first_not_of(' ') == std::string::npos) continue;
    if (!(fields >> g[0] >> g[1]) || !std::isfinite(g[0]) || !std::isfinite(g[1])) {
      if (number == 1 && goals.empty()) continue;  // a header
      throw InputError(path, "line " + std::to_string(number) + ": expected x,y");
    }
    goals.push_back(g);
  }
  if (goals.empty()) throw InputError(path, "no goal (one x,y per line)");
  return goals;
}

PlanRun planMapFolder(const std::string& mapDir, const std::string& goalsFile,
                      const std::vector<double>& start, const PlanParams& params, const std::string& outDir) {
  if (fs::exists(outDir) && !fs::exists(fs::path(outDir) / "plan.json") &&
      !(fs::is_directory(outDir) && fs::is_empty(outDir)))
    throw UsageError(outDir + ": not a plan folder (no plan.json); give a new or empty folder");
  std::vector<std::array<double, 2>> goals = readGoals(goalsFile);
  const MapFolder map = readMapFolder(mapDir);
  PlanRun run;
  run.origin = map.map.origin;
  std::array<double, 2> from{0, 0};
  if (start.size() == 2) {
    from = {start[0] - run.origin[0], start[1] - run.origin[1]};
  } else if (!map.poses.poses.empty()) {
    from = {map.poses.poses[0](0, 3) - run.origin[0], map.poses.poses[0](1, 3) - run.origin[1]};
  }
  for (auto& g : goals) g = {g[0] - run.origin[0], g[1] - run.origin[1]};
  std::vector<std::array<double, 2>> trajectory;
  for (const auto& pose : map.poses.poses)
    trajectory.push_back({pose(0, 3) - run.origin[0], pose(1, 3) - run.origin[1]});
  run.grid = planGrid(map.map, trajectory, params, mapDir + "/map.ply");
  run.plan = planThroughGoals(run.grid, from, goals, goalsFile);
  PartialFolder folder(outDir);
  const fs::path out(folder.path());
  std::string csv = "leg,x,y\n";
  for (std::size_t k = 0; k < run.plan.path.size(); ++k)
    csv += std::to_string(run.plan.legOfPoint[k]) + "," +
           formatFixed(run.plan.path[k][0] + run.origin[0], 3) + "," +
           formatFixed(run.plan.path[k][1] + run.origin[1], 3) + "\n";
  writeFile(out / "plan.csv", csv);
  std::string json = "{\n  \"map\": \"" + jsonEscape(mapDir) + "\",\n  \"terrain\": \"" +
                     (params.terrain == PlanTerrain::MeanMap ? "mean-map" : "overhang") +
                     "\",\n  \"cell_size\": " + formatFixed(params.raster.cellSize, 4) +
                     ",\n  \"robot_height\": " + formatFixed(params.raster.robotHeight, 3) +
                     ",\n  \"length_m\": " + formatFixed(run.plan.length, 3) + ",\n  \"legs\": [";
  for (std::size_t k = 0; k < run.plan.legs.size(); ++k) {
    const auto& leg = run.plan.legs[k];
    json += std::string(k ? "," : "") + "\n    {\"goal\": [" + formatFixed(leg.goal[0] + run.origin[0], 3) +
            ", " + formatFixed(leg.goal[1] + run.origin[1], 3) +
            "], \"reached\": " + (leg.reached ? "true" : "false") +
            ", \"length_m\": " + formatFixed(leg.length, 3) + "}";
  }
  writeFile(out / "plan.json", json + "\n  ]\n}\n");
  writeFile(out / "plan.png", encodePng(planPicture(run)));
  // The path on the map picture (docs/export.md), drawn where the picture draws a trajectory.
  writeFile(out / "plan_map.png",
            encodePng(drawMapPicture(map.map, run.plan.path, MapColouring::ByClass, 0)));
  folder.commit();
  return run;
}

std::string toText(const PlanRun& run, const std::string& outDir) {
  std::size_t reached = 0;
  std::string skipped;
  for (std::size_t k = 0; k < run.plan.legs.size(); ++k) {
    if (run.plan.legs[k].reached)
      ++reached;
    else
      skipped += (skipped.empty() ? "" : ", ") + std::to_string(k + 1);
  }
  return outDir + ": " + std::to_string(reached) + " of " + std::to_string(run.plan.legs.size()) +
         " goals reached, " + formatFixed(run.plan.length, 1) + " m" +
         (skipped.empty() ? "" : "; unreachable, skipped: goal " + skipped);
}

}  // namespace sieve

// `sieve plan` as a library call (docs/planning.md): a map folder, a goals file, the plan folder written.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "../core/parameters.h"
#include "wavefront_planner.h"

namespace sieve {

// `sieve plan`'s parameters (core/parameters.h), under the --help heading "Planning".
ParameterList planParameters(PlanParams& params);

// goals.csv: one goal per line, "x,y" (or whitespace-separated) in the map's absolute coordinates; a first
// line that is not numbers is a header. Throws InputError naming the file and line for anything else, or no
// goal.
std::vector<std::array<double, 2>> readGoals(const std::string& path);

// A plan over a map folder, with what it was planned on.
struct PlanRun {
  Plan plan;                              // the path
  PlanGrid grid;                          // the traversability grid it crosses
  std::array<double, 3> origin{0, 0, 0};  // m, the map's origin (the plan's coordinates are relative to it)
};

// start: absolute x y, or empty for the first scan's sensor position. Writes outDir (a partial folder renamed
// into place): plan.csv (leg,x,y absolute), plan.json (legs, lengths, terrain), plan.png (the grid and path),
// plan_map.png (the path in dark red on the map picture by class).
PlanRun planMapFolder(const std::string& mapDir, const std::string& goalsFile,
                      const std::vector<double>& start, const PlanParams& params, const std::string& outDir);

// The summary `sieve plan` prints: legs reached, lengths, the files written.
std::string toText(const PlanRun& run, const std::string& outDir);

}  // namespace sieve

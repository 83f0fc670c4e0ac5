// sieve plan MAPDIR --goals goals.csv -o DIR: a wave-front path through the goals over the map's
// traversability grid, overhang-aware or on a mean elevation map ([B] §2.3.3; src/planning). Parsing only.
#include <CLI/CLI.hpp>

#include "cli.h"
#include "core/log.h"
#include "core/timing.h"
#include "planning/plan_files.h"

namespace sieve::cli {

namespace {

struct PlanOptions {
  std::string map, goals, output, terrain = "overhang";
  std::vector<double> start;
  PlanParams params;
};

}  // namespace

CommandSpec planCommand() {
  return {
      "plan", "Plan a path through goals over a map folder's traversability grid ([B] §2.3.3)",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<PlanOptions>();
        app.option_defaults()->group("Input and output");
        app.add_option("map", o->map, "Map folder (sieve map)")->required();
        app.add_option("--goals", o->goals, "CSV of goals, x,y per line in the map's absolute coordinates")
            ->required();
        app.add_option("-o,--output", o->output, "Folder of plan.csv, plan.json and plan.png")->required();
        app.add_option("--start", o->start, "x y: where the robot starts (default: the first scan's sensor)")
            ->expected(2);
        app.option_defaults()->group("Planning");
        app.add_option("--terrain", o->terrain,
                       "overhang (clearance under canopies and ropes counts) or mean-map (anything above the "
                       "ground raises the cell)")
            ->check(CLI::IsMember({"overhang", "mean-map"}))
            ->capture_default_str();
        app.add_option("--cell-size", o->params.raster.cellSize, "m: the grid's cell edge")
            ->check(CLI::Range(0.01, 1000.0))
            ->capture_default_str();
        app.add_option("--robot-height", o->params.raster.robotHeight,
                       "m: the robot passes under anything at least this high above the ground")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--max-slope", o->params.raster.maxSlopeDeg, "deg: steeper ground is not traversable")
            ->check(CLI::Range(0.0, 90.0))
            ->capture_default_str();
        app.add_option("--max-step", o->params.raster.maxStep,
                       "m: object returns this near the ground are stepped over; mean-map cells whose mean "
                       "stands higher above their ground are blocked")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--driven-radius", o->params.drivenRadius,
                       "m: unseen cells this near the trajectory are free (the platform drove there)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--max-raster-cells", o->params.raster.maxCells,
                       "A map whose grid would have more cells is refused")
            ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 40))
            ->capture_default_str();
        return [o](Context& context) {
          o->params.terrain = planTerrainFromName(o->terrain);
          PlanRun run;
          {
            ScopedStage stage(context.timing, "plan");
            run = planMapFolder(o->map, o->goals, o->start, o->params, o->output);
          }
          logInfo(toText(run, o->output));
          return 0;
        };
      }};
}

}  // namespace sieve::cli

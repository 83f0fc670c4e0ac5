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
  std::string map, goals, output;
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
        addParameters(app, planParameters(o->params));
        return [o](Context& context) {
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

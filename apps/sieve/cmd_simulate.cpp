// sieve simulate: deterministic scans with exact per-point truth (issue 3).
#include <CLI/CLI.hpp>
#include <chrono>

#include "cli.h"
#include "core/errors.h"
#include "core/log.h"
#include "sim/simulate.h"

namespace sieve::cli {

namespace {

struct SimulateCommandOptions {
  sim::SimulationOptions sim;
  std::string output;
};

int runSimulate(SimulateCommandOptions& o, Context& context) {
  if (!context.sensor)
    throw UsageError("simulate needs --sensor (hdl32e, vlp16, hdl64e, ouster128, tls, als or a preset file)");
  sim::useSensor(o.sim, *context.sensor);
  o.sim.sceneDescription = sim::describeSimulation(sim::simulationParameters(o.sim), context.global.sensor);
  const auto start = std::chrono::steady_clock::now();
  sim::SimulationSummary summary;
  {
    ScopedStage stage(context.timing, "simulate");
    summary = sim::runSimulation(o.sim, o.output);
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  context.timing.points = summary.points;
  for (int k = 0; k < summary.frames; ++k)
    context.timing.frameMilliseconds.push_back(1000.0 * seconds / summary.frames);
  logInfo("simulated " + std::to_string(summary.frames) + " frames, " + std::to_string(summary.points) +
          " points, " + std::to_string(summary.primitives) + " primitives in " + std::to_string(seconds) +
          " s -> " + o.output + " (" + std::to_string(summary.bytes / 1024) + " KiB)");
  return 0;
}

}  // namespace

CommandSpec simulateCommand() {
  return {"simulate", "Simulate scans with exact ground truth (scans, labels, poses, scene.toml)",
          [](CLI::App& app) -> CommandRunner {
            auto o = std::make_shared<SimulateCommandOptions>();
            app.option_defaults()->group("Scene and output");
            app.add_option("-o,--output", o->output, "Output folder")->required();
            addParameters(app, sim::simulationParameters(o->sim));
            return [o](Context& context) { return runSimulate(*o, context); };
          }};
}

}  // namespace sieve::cli

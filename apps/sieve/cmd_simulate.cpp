// sieve simulate: deterministic scans with exact per-point truth (issue 3).
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <map>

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

// scene.toml: every option in force, as a config file for `sieve --config scene.toml simulate -o DIR`.
// Flags are given by their bound values: CLI11 keeps no reliable default string for them.
std::string describeOptions(CLI::App& app, const std::string& sensorName,
                            const std::map<std::string, bool>& flags) {
  std::string text = "# Written by sieve simulate: regenerate with\n#   sieve --sensor " + sensorName +
                     " --config scene.toml simulate -o OUT\n[simulate]\n";
  for (const CLI::Option* option : app.get_options()) {
    const auto& names = option->get_lnames();
    if (names.empty() || names[0] == "help" || names[0] == "output") continue;
    const auto& results = option->results();
    std::string value = results.empty() ? option->get_default_str() : results.back();
    if (option->get_items_expected() == 0) {
      auto flag = flags.find(names[0]);
      if (flag == flags.end())
        throw std::logic_error("simulate: flag --" + names[0] + " missing from its description");
      text += names[0] + " = " + std::string(flag->second ? "true" : "false") + "\n";
      continue;
    }
    bool numeric = !value.empty() && value.find_first_not_of("0123456789.-+e") == std::string::npos;
    text += names[0] + " = " + (numeric ? value : "\"" + value + "\"") + "\n";
  }
  return text;
}

// The scene, its trajectory and output, and the spinning sensor's timing and storage (in the order
// scene.toml and defaults.toml list them).
void addSceneAndSpinningOptions(CLI::App& app, SimulateCommandOptions& o) {
  auto& s = o.sim;
  app.option_defaults()->group("Scene and output");
  app.add_option("-o,--output", o.output, "Output folder")->required();
  app.add_option("--scene", s.scene.kind,
                 "Scene kind: urban, park, rural, forest-hills, forest (a conifer stand)")
      ->check(CLI::IsMember({"urban", "park", "rural", "forest-hills", "forest"}))
      ->capture_default_str();
  app.add_option("--seed", s.scene.seed, "Random seed of the scene layout and the noise")
      ->capture_default_str();
  app.add_option("--frames", s.frames, "Number of scans (spinning sensors)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--speed", s.scene.speed, "Speed along the trajectory, m/s")
      ->check(CLI::Range(0.0, 40.0))
      ->capture_default_str();
  app.add_option("--trajectory", s.scene.trajectory, "straight, turn (25 m radius) or s-curve")
      ->check(CLI::IsMember({"straight", "turn", "s-curve"}))
      ->capture_default_str();
  app.option_defaults()->group("Spinning sensor");
  app.add_option("--rate", s.rateHz, "Rotation rate, Hz")
      ->check(CLI::Range(1.0, 50.0))
      ->capture_default_str();
  app.add_option("--columns", s.columns, "Azimuth columns per revolution (0: from the preset and the rate)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.option_defaults()->group("Scene and output");
  app.add_option("--format", s.format,
                 "Scan file format: bin, pcd, ply, las, or pcap (a Velodyne log; hdl32e, vlp16)")
      ->check(CLI::IsMember({"bin", "pcd", "ply", "las", "pcap"}))
      ->capture_default_str();
  app.option_defaults()->group("Spinning sensor");
  app.add_option("--point-order", s.order,
                 "auto, firing, ring, kitti or organised (pcd/ply, with (0,0,0) padding)")
      ->check(CLI::IsMember({"auto", "firing", "ring", "kitti", "organised"}))
      ->capture_default_str();
  app.add_flag("--reverse-alternate-lines", s.reverseAlternateLines,
               "Store odd rings in reversed azimuth order (ring order)")
      ->capture_default_str();
  app.add_flag("--self-hits,!--no-self-hits", s.selfHits,
               "Returns from the robot's own body (the preset's self-hit box)")
      ->capture_default_str();
  app.add_option("--dropout", s.dropout, "Fraction of rays without a return, besides misses")
      ->check(CLI::Range(0.0, 0.9))
      ->capture_default_str();
}

// The scene's extent and traffic, terrestrial stations and surveys, the airborne density, the threads.
void addSurveyOptions(CLI::App& app, SimulateCommandOptions& o) {
  auto& s = o.sim;
  app.option_defaults()->group("Scene and output");
  app.add_option("--scene-extent", s.scene.extent, "Scene beyond the trajectory, m")
      ->check(CLI::Range(20.0, 1000.0))
      ->capture_default_str();
  app.add_option("--terrain-cell", s.scene.terrainCell, "Terrain grid spacing, m")
      ->check(CLI::Range(0.05, 5.0))
      ->capture_default_str();
  app.option_defaults()->group("Terrestrial stations");
  app.add_option("--tls-azimuth-step", s.terrestrial.azimuthStepDeg, "Terrestrial scanner azimuth step, deg")
      ->check(CLI::Range(0.01, 5.0))
      ->capture_default_str();
  app.add_option("--tls-elevation-step", s.terrestrial.elevationStepDeg,
                 "Terrestrial scanner elevation step, deg")
      ->check(CLI::Range(0.01, 5.0))
      ->capture_default_str();
  app.option_defaults()->group("Scene and output");
  app.add_option("--moving-cars", s.scene.movingCars,
                 "Cars driving along the road through the scene (truth: SemanticKITTI moving-car 252)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option("--moving-people", s.scene.movingPeople,
                 "People walking along the sidewalks or the path (truth: moving-person 254)")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.option_defaults()->group("Terrestrial stations");
  app.add_option("--stations", s.stations,
                 "Terrestrial survey: this many stations along the path (poses.txt the truth, "
                 "initial_poses.txt perturbed)")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  app.add_option("--station-spacing", s.stationSpacing, "m between a survey's stations")
      ->check(CLI::Range(1.0, 1000.0))
      ->capture_default_str();
  app.add_option("--station-perturb", s.stationPerturb,
                 "m: initial_poses.txt places each station but the first up to this far off")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--station-perturb-deg", s.stationPerturbDeg,
                 "deg: ... and turned up to this about a random axis")
      ->check(CLI::Range(0.0, 180.0))
      ->capture_default_str();
  app.option_defaults()->group("Airborne");
  app.add_option("--density", s.airborne.density, "Airborne point density, points/m^2")
      ->check(CLI::Range(0.1, 100.0))
      ->capture_default_str();
  app.option_defaults()->group("Scene and output");
  app.add_option("--threads", s.threads, "Worker threads")->check(CLI::Range(1, 64))->capture_default_str();
}

int runSimulate(SimulateCommandOptions& o, CLI::App& command, Context& context) {
  if (!context.sensor)
    throw UsageError("simulate needs --sensor (hdl32e, vlp16, hdl64e, ouster128, tls, als or a preset file)");
  o.sim.sensor = *context.sensor;
  o.sim.terrestrial.rangeNoiseSigma = context.sensor->rangeNoiseSigma;
  o.sim.terrestrial.maxRange = context.sensor->maxRange;
  o.sim.airborne.rangeNoiseSigma = context.sensor->rangeNoiseSigma;
  o.sim.airborne.altitude = context.sensor->mountingHeight;
  o.sim.sceneDescription = describeOptions(
      command, context.global.sensor,
      {{"self-hits", o.sim.selfHits}, {"reverse-alternate-lines", o.sim.reverseAlternateLines}});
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
            addSceneAndSpinningOptions(app, *o);
            addSurveyOptions(app, *o);
            CLI::App* self = &app;
            return [o, self](Context& context) { return runSimulate(*o, *self, context); };
          }};
}

}  // namespace sieve::cli

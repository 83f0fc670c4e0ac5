// `sieve simulate`'s parameters as a list (core/parameters.h), in the order scene.toml and defaults.toml list
// them: the CLI's options, a config file's [simulate] table and a scene.toml all set SimulationOptions
// through it.
#include "simulate.h"

#include <variant>

namespace sieve::sim {

namespace {

// The scene, its trajectory and output, and the spinning sensor's timing and storage.
void listSceneAndSpinning(ParameterList& list, SimulationOptions& s) {
  list.heading("Scene and output");
  list.addChoice("scene", s.scene.kind,
                 "Scene kind: urban, park, rural, forest-hills, forest (a conifer stand)",
                 {"urban", "park", "rural", "forest-hills", "forest"});
  list.add("seed", s.scene.seed, "Random seed of the scene layout and the noise");
  list.add("frames", s.frames, "Number of scans (spinning sensors)", 1, 100000);
  list.add("speed", s.scene.speed, "Speed along the trajectory, m/s", 0.0, 40.0);
  list.addChoice("trajectory", s.scene.trajectory, "straight, turn (25 m radius) or s-curve",
                 {"straight", "turn", "s-curve"});
  list.heading("Spinning sensor");
  list.add("rate", s.rateHz, "Rotation rate, Hz", 1.0, 50.0);
  list.add("columns", s.columns, "Azimuth columns per revolution (0: from the preset and the rate)", 0,
           100000);
  list.heading("Scene and output");
  list.addChoice("format", s.format,
                 "Scan file format: bin, pcd, ply, las, or pcap (a Velodyne log; hdl32e, vlp16)",
                 {"bin", "pcd", "ply", "las", "pcap"});
  list.heading("Spinning sensor");
  list.addChoice("point-order", s.order,
                 "auto, firing, ring, kitti or organised (pcd/ply, with (0,0,0) padding)",
                 {"auto", "firing", "ring", "kitti", "organised"});
  list.addFlag("reverse-alternate-lines", s.reverseAlternateLines,
               "Store odd rings in reversed azimuth order (ring order)");
  list.addNegatableFlag("self-hits", s.selfHits,
                        "Returns from the robot's own body (the preset's self-hit box)");
  list.add("dropout", s.dropout, "Fraction of rays without a return, besides misses", 0.0, 0.9);
}

// The scene's extent and traffic, terrestrial stations and surveys, the airborne density, the threads.
void listSurvey(ParameterList& list, SimulationOptions& s) {
  list.heading("Scene and output");
  list.add("scene-extent", s.scene.extent, "Scene beyond the trajectory, m", 20.0, 1000.0);
  list.add("terrain-cell", s.scene.terrainCell, "Terrain grid spacing, m", 0.05, 5.0);
  list.heading("Terrestrial stations");
  list.add("tls-azimuth-step", s.terrestrial.azimuthStepDeg, "Terrestrial scanner azimuth step, deg", 0.01,
           5.0);
  list.add("tls-elevation-step", s.terrestrial.elevationStepDeg, "Terrestrial scanner elevation step, deg",
           0.01, 5.0);
  list.heading("Scene and output");
  list.add("moving-cars", s.scene.movingCars,
           "Cars driving along the road through the scene (truth: SemanticKITTI moving-car 252)", 0, 1000);
  list.add("moving-people", s.scene.movingPeople,
           "People walking along the sidewalks or the path (truth: moving-person 254)", 0, 1000);
  list.heading("Terrestrial stations");
  list.add("stations", s.stations,
           "Terrestrial survey: this many stations along the path (poses.txt the truth, initial_poses.txt "
           "perturbed)",
           1, 1000);
  list.add("station-spacing", s.stationSpacing, "m between a survey's stations", 1.0, 1000.0);
  list.add("station-perturb", s.stationPerturb,
           "m: initial_poses.txt places each station but the first up to this far off", 0.0, 100.0);
  list.add("station-perturb-deg", s.stationPerturbDeg, "deg: ... and turned up to this about a random axis",
           0.0, 180.0);
  list.heading("Airborne");
  list.add("density", s.airborne.density, "Airborne point density, points/m^2", 0.1, 100.0);
  list.heading("Scene and output");
  list.add("threads", s.threads, "Worker threads", 1, 64);
}

}  // namespace

ParameterList simulationParameters(SimulationOptions& options) {
  ParameterList list;
  listSceneAndSpinning(list, options);
  listSurvey(list, options);
  return list;
}

std::string describeSimulation(const ParameterList& parameters, const std::string& sensorName) {
  std::string text = "# Written by sieve simulate: regenerate with\n#   sieve --sensor " + sensorName +
                     " --config scene.toml simulate -o OUT\n[simulate]\n";
  for (const Parameter& p : parameters.parameters())
    text += p.name + " = " + tomlValueText(currentValue(p), std::holds_alternative<bool*>(p.field)) + "\n";
  return text;
}

}  // namespace sieve::sim

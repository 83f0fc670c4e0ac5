// `sieve simulate`: a scene, a sensor, a drive; writes scans, SemanticKITTI labels, ground-truth poses and
// the scene description (issue 3).
#pragma once

#include <cstdint>
#include <string>

#include "lidar_sim.h"
#include "scene.h"

namespace sieve::sim {

struct SimulationOptions {
  SceneOptions scene;
  SensorModel sensor;
  int frames = 10;
  double rateHz = 10.0;
  std::string format = "bin";  // bin | pcd | ply | las
  std::string order = "auto";  // auto | firing | ring | kitti | organised
  bool reverseAlternateLines = false;
  bool selfHits = true;
  double dropout = 0.002;
  int columns = 0;  // 0: from the preset and the rate
  TerrestrialOptions terrestrial;
  // A terrestrial survey: stations along the drive's path, station-spacing m apart, each levelled with a
  // random heading; initial_poses.txt gives each (but the first) perturbed by up to station-perturb m and
  // station-perturb-deg degrees about a random axis, as a field survey's rough placement would.
  int stations = 1;
  double stationSpacing = 15.0;    // m
  double stationPerturb = 1.0;     // m
  double stationPerturbDeg = 5.0;  // deg
  AirborneOptions airborne;
  int threads = 2;
  std::string sceneDescription;  // written as DIR/scene.toml (the CLI writes its own options there)
};

struct SimulationSummary {
  int frames = 0;
  std::size_t points = 0;
  std::size_t primitives = 0;
  std::size_t bytes = 0;
};

// Throws UsageError for impossible options, InputError when the output folder cannot be written.
SimulationSummary runSimulation(const SimulationOptions& options, const std::string& outputDir);

}  // namespace sieve::sim

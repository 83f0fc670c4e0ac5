// `sieve simulate`: a scene, a sensor, a drive; writes scans, SemanticKITTI labels, ground-truth poses and
// the scene description (issue 3).
#pragma once

#include <cstdint>
#include <string>

#include "../core/parameters.h"
#include "lidar_sim.h"
#include "scene.h"

namespace sieve::sim {

// `sieve simulate`: the scene, the sensor and its path, and how the scans are written (docs/simulator.md).
struct SimulationOptions {
  SceneOptions scene;                  // what stands in the world (scene.h)
  SensorModel sensor;                  // the preset simulated
  int frames = 10;                     // scans along the path
  double rateHz = 10.0;                // Hz: scans per second (spinning sensors)
  std::string format = "bin";          // bin | pcd | ply | las
  std::string order = "auto";          // auto | firing | ring | kitti | organised
  bool reverseAlternateLines = false;  // order ring: every other ring stored backwards (a raster's lines)
  bool selfHits = true;                // returns off the vehicle itself (noise the ground must skip)
  double dropout = 0.002;              // fraction of returns lost at random
  int columns = 0;                     // 0: from the preset and the rate
  TerrestrialOptions terrestrial;      // the station's raster (tls preset)
  // A terrestrial survey: stations along the drive's path, station-spacing m apart, each levelled with a
  // random heading; initial_poses.txt gives each (but the first) perturbed by up to station-perturb m and
  // station-perturb-deg degrees about a random axis, as a field survey's rough placement would.
  int stations = 1;
  double stationSpacing = 15.0;    // m
  double stationPerturb = 1.0;     // m
  double stationPerturbDeg = 5.0;  // deg
  AirborneOptions airborne;        // the flight's strips (als preset)
  int threads = 2;                 // scans simulated at once (the files do not depend on it)
  std::string sceneDescription;    // written as DIR/scene.toml (the CLI writes its own options there)
};

// What a simulation wrote.
struct SimulationSummary {
  int frames = 0;              // scans
  std::size_t points = 0;      // returns over all scans
  std::size_t primitives = 0;  // shapes in the scene
  std::size_t bytes = 0;       // of the files written
};

// `sieve simulate`'s parameters (core/parameters.h), each under its --help heading: the scene, the spinning
// sensor's timing and storage, terrestrial stations, airborne density, threads. Not the sensor (a preset)
// nor the output folder.
ParameterList simulationParameters(SimulationOptions& options);
// scene.toml: every parameter's value in force, as a config file for
// `sieve --sensor SENSOR --config scene.toml simulate -o DIR`.
std::string describeSimulation(const ParameterList& parameters, const std::string& sensorName);

// Simulates `sensor`: sets options.sensor, and the terrestrial and airborne scans' range noise, maximum range
// and altitude from the preset (what `sieve simulate --sensor NAME` runs).
void useSensor(SimulationOptions& options, const SensorModel& sensor);

// Throws UsageError for impossible options, InputError when the output folder cannot be written.
SimulationSummary runSimulation(const SimulationOptions& options, const std::string& outputDir);

}  // namespace sieve::sim

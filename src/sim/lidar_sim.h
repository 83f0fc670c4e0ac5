// Simulated sensors (issue 3): spinning LiDARs (firing, ring-by-ring or KITTI point order, motion during the
// sweep), a terrestrial station and an airborne line scanner. Every point carries its exact truth.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/config.h"
#include "../core/point_cloud.h"
#include "ray_caster.h"
#include "scene.h"

namespace sieve::sim {

// A spinning sensor's scan.
struct SpinningOptions {
  SensorModel sensor;            // its beams, range noise and self-hit box
  double rateHz = 10.0;          // Hz: revolutions per second
  int columns = 0;               // azimuth steps per revolution
  std::string order = "firing";  // firing | ring | kitti | organised
  bool reverseAlternateLines =
      false;               // ring order only: odd lines stored in reversed azimuth order ([A]'s quirk)
  bool selfHits = true;    // rays that hit the robot's body (the preset's self-hit box) return
  double dropout = 0.002;  // fraction of rays with no return, besides misses
};

// A terrestrial station's raster scan.
struct TerrestrialOptions {
  double azimuthStepDeg = 0.2;                         // deg between the raster's columns
  double elevationStepDeg = 0.1;                       // deg between its lines
  double minElevationDeg = -50, maxElevationDeg = 80;  // deg: the lines' extent
  double maxRange = 300;                               // m: farther hits return nothing
  double rangeNoiseSigma = 0.005;                      // m, Gaussian range noise
  int threads = 2;  // columns cast at once (the scan does not depend on it)
};

// An airborne strip survey over the scene.
struct AirborneOptions {
  double altitude = 400;          // m above the highest terrain
  double density = 4.0;           // points per m^2
  double scanAngleDeg = 20;       // half angle across track
  double rangeNoiseSigma = 0.03;  // m, Gaussian range noise
};

// One simulated scan and its exact truth.
struct SimulatedScan {
  PointCloud cloud;                      // sensor frame at each point's own firing time (raw, not deskewed)
  std::vector<std::uint32_t> labels;     // SemanticKITTI layout: class | instance << 16
  std::vector<std::uint8_t> truthClass;  // the same truth in Sieve (ASPRS) classes, bushes as 3
  double referenceTime = 0;              // s, time of the scan's first point
  Eigen::Matrix4d referencePose = Eigen::Matrix4d::Identity();  // sensor to world at referenceTime
};

// Columns for a rotation rate: the preset's simulation table, else scaled from its first entry.
int columnsForRate(const SensorModel& sensor, double rateHz);

// Scan `frame` of the drive (at frame / rate s); `seed` drives the noise, dropout and porous hits.
SimulatedScan simulateSpinningScan(const Scene& scene, const RayCaster& caster,
                                   const SpinningOptions& options, int frame, std::uint64_t seed);
// A station at the sensor's pose at the start of the scene's path.
SimulatedScan simulateTerrestrialScan(const Scene& scene, const RayCaster& caster,
                                      const TerrestrialOptions& options, std::uint64_t seed);
// A station at `pose` (scanner to world): a survey's stations, each with its own place and heading.
SimulatedScan simulateTerrestrialScan(const RayCaster& caster, const TerrestrialOptions& options,
                                      std::uint64_t seed, const Eigen::Matrix4d& pose);
SimulatedScan simulateAirborneScan(const Scene& scene, const RayCaster& caster,
                                   const AirborneOptions& options, std::uint64_t seed);

}  // namespace sieve::sim

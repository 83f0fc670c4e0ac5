// A peer for the airborne ground comparison: the cloth simulation filter (CSF) of Zhang et al., "An
// Easy-to-Use Airborne LiDAR Data Filtering Method Based on Cloth Simulation", Remote Sensing 8(6) 501,
// 2016, written here from the paper (Debian packages no CSF). Not part of Sieve: tests and benchmarks
// compare Sieve's voxel-column ground with it on the same points.
#pragma once

#include <cstdint>
#include <vector>

#include "core/point_cloud.h"

namespace sieve::peers {

struct ClothParams {
  double clothResolution = 0.5;  // m, the particle spacing (paper: "grid resolution", GR)
  int rigidness = 3;             // 1 steep terrain, 2 relief, 3 flat (paper §2.2: RI)
  double timeStep = 0.65;        // the Verlet step (paper: dT)
  double classThreshold = 0.5;   // m, points within this of the cloth are ground (paper: hcc)
  int maxIterations = 500;
  bool slopeSmoothing = false;  // paper §2.4 post-processing of movable particles beside fixed ones
};

struct ClothResult {
  std::vector<std::uint8_t> ground;  // per point, 1 = ground
  int iterations = 0;
};

// Ground of an airborne (or any top-down) cloud: the cloud is turned upside down, a cloth of particles falls
// onto it under gravity, held in shape by its internal springs, and the points within classThreshold of the
// settled cloth are ground.
ClothResult clothSimulationFilter(const PointCloud& cloud, const ClothParams& params);

}  // namespace sieve::peers

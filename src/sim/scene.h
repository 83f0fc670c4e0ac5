// Procedural scenes for the simulator (issue 3): a height-field terrain plus solid primitives, each with its
// SemanticKITTI class and a stable instance id. Generated deterministically from a seed.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace sieve::sim {

// Ground surface: heights on a regular grid, bilinear between nodes (the surface the ray caster hits
// exactly).
struct HeightField {
  double originX = 0, originY = 0;  // m, world position of node (0, 0)
  double cell = 0.2;                // m
  int nx = 0, ny = 0;               // nodes
  std::vector<float> heights;       // nx * ny, row-major in y
  std::vector<std::uint16_t>
      groundClass;            // per node: SemanticKITTI ground id (40 road, 48 sidewalk, 72 terrain)
  double maxSlope = 0;        // bound of |grad z| over the surface (for safe ray marching)
  double minZ = 0, maxZ = 0;  // m, the lowest and highest node

  bool contains(double x, double y) const;           // (x, y) in m lies within the nodes' extent
  double height(double x, double y) const;           // bilinear; only inside contains()
  Eigen::Vector3d normal(double x, double y) const;  // unit, upward; only inside contains()
  std::uint16_t classAt(double x, double y) const;   // nearest node
};

// The solids scenes are built of.
enum class Shape : std::uint8_t { Box, Cylinder, Ellipsoid };

// One solid of the scene with its truth (a car is a few boxes, a tree a cylinder and an ellipsoid).
struct Primitive {
  Shape shape = Shape::Box;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // box/ellipsoid centre; cylinder: centre of its base
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // local to world; cylinder axis = column 2
  Eigen::Vector3d halfSize =
      Eigen::Vector3d::Ones();   // box half extents; ellipsoid radii; cylinder (r, r, length)
  std::uint16_t semanticId = 0;  // SemanticKITTI id of the truth
  std::uint32_t instanceId = 0;  // stable across frames
  std::uint8_t asprsClass =
      1;                      // the truth in Sieve classes (bushes are 3, which SemanticKITTI folds into 70)
  float reflectivity = 0.3f;  // 0..1
  float porosity = 0.0f;      // fraction of rays that pass through (canopies, bushes)
  Eigen::Vector3d boundsMin = Eigen::Vector3d::Zero(), boundsMax = Eigen::Vector3d::Zero();  // m, world box

  void updateBounds();  // the world box from shape, centre, rotation and size (after changing them)
};

// An object moving through the scene at constant velocity: its parts at time 0 and their motion (cars
// driving along the road, people walking; truth ids SemanticKITTI's moving-car 252 and moving-person 254).
struct Mover {
  std::vector<Primitive> parts;                        // at time 0
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // m/s
  Eigen::Vector3d center = Eigen::Vector3d::Zero();    // of a sphere holding the parts at time 0
  double radius = 0;                                   // m
};

// A sample of the sensor's path.
struct ScenePose {
  double time = 0;                                              // s from the start of the drive
  Eigen::Matrix4d sensorToWorld = Eigen::Matrix4d::Identity();  // the sensor's pose then
};

// What scene generateScene builds.
struct SceneOptions {
  std::string kind = "urban";           // urban | park | rural | forest-hills | forest
  std::uint64_t seed = 1;               // the same seed and options give the same scene on every platform
  std::string trajectory = "straight";  // straight | turn | s-curve
  double speed = 5.0;                   // m/s
  double duration = 5.0;                // s of driving the scene must hold
  double mountingHeight = 1.8;          // m, sensor above the ground
  double extent = 130.0;                // m of scene beyond the trajectory in every direction
  double terrainCell = 0.2;             // m
  int movingCars = 0;                   // cars driving along the road (urban, rural) or the path
  int movingPeople = 0;                 // people walking along the sidewalks or the path
};

// A generated world: its terrain, its static and moving objects and the sensor's path through it.
struct Scene {
  SceneOptions options;               // what it was generated from
  HeightField terrain;                // the ground surface
  std::vector<Primitive> primitives;  // the static objects
  std::vector<Mover> movers;          // the moving ones
  std::vector<ScenePose> trajectory;  // sensor poses sampled every 1 ms along the drive
  std::uint32_t instanceCount = 0;    // instance ids handed out (1 .. instanceCount)

  // Sensor pose at time t (linear in position, spherical in rotation, between samples).
  Eigen::Matrix4d sensorPose(double t) const;
};

// The scene of that kind and seed (docs/simulator.md). Throws std::invalid_argument for an unknown kind or
// trajectory, or a scene too large for its terrain grid.
Scene generateScene(const SceneOptions& options);

// Deterministic counter-based random numbers (splitmix64), identical on every platform and thread split.
std::uint64_t mixBits(std::uint64_t x);
double uniform01(std::uint64_t key);  // [0, 1)
double gaussian(std::uint64_t key);   // standard normal

}  // namespace sieve::sim

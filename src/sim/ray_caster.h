// Exact ray casting against a Scene (issue 3): analytic intersections with boxes, cylinders and ellipsoids,
// and the bilinear terrain surface by conservative marching (Lipschitz steps) to 10 um.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "scene.h"

namespace sieve::sim {

// What a ray hit first, with the truth of what it hit.
struct RayHit {
  bool hit = false;  // false: nothing within the range (the other fields unset)
  double range = 0;  // m along the unit direction
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // the surface's, unit
  std::uint16_t semanticId = 0;                       // SemanticKITTI class
  std::uint32_t instanceId = 0;                       // the object (0: terrain)
  std::uint8_t asprsClass = 0;                        // Sieve class (core/classes.h)
  float reflectivity = 0;                             // 0..1
};

// Exact ray casting against a scene's terrain and solids, through a grid of the solids' boxes.
class RayCaster {
 public:
  // gridCell: m, the edge of the grid's cells (the scene is kept by reference and must outlive the caster)
  explicit RayCaster(const Scene& scene, double gridCell = 4.0);
  // `rayKey` decides, deterministically, whether the ray passes through porous primitives; `time` (s) is
  // where the scene's moving objects are.
  RayHit cast(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction, double maxRange,
              std::uint64_t rayKey, double time = 0) const;

 private:
  void castMovers(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double time, double& best,
                  RayHit& result) const;
  bool terrainHit(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t0, double t1, double& t) const;

  const Scene& scene_;
  double cell_;
  double gridX0_ = 0, gridY0_ = 0;
  int gridNx_ = 0, gridNy_ = 0;
  std::vector<std::uint32_t>
      cellStart_;  // CSR: primitives of cell k are cellItems_[cellStart_[k] .. cellStart_[k+1])
  std::vector<std::uint32_t> cellItems_;
  double zLow_ = 0, zHigh_ = 0;
};

// Intersection of a ray with one primitive: the first t > 1e-9, and the outward normal there.
bool intersectPrimitive(const Primitive& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& t,
                        Eigen::Vector3d& normal);

}  // namespace sieve::sim

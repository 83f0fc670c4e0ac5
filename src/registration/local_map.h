// The map a scan is registered against: the registration points of the recent scans (or of every station
// before) in a voxel hash, a bounded number per voxel, dropped once they lie beyond a radius of the sensor.
// The nearest stored point of a query is among the voxels its search ball touches (the 8 of the nearest
// corner when the search distance is at most half a voxel, 27 within a voxel).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "../core/rigid_transform.h"
#include "../voxel/voxel_hash.h"
#include "surface_points.h"

namespace sieve {

// The local map registration matches against.
struct LocalMapParams {
  double voxel = 1.0;       // m, local-map-voxel: cell of the neighbour search (the farthest correspondence)
  int pointsPerVoxel = 20;  // local-map-points-per-voxel: a full voxel takes no more points
  double minSpacing = 0.1;  // m: a new point this close to one already in its voxel is not added
  double radius = 100.0;  // m, local-map-radius: voxels farther than this from the latest sensor position go
};

// A voxel hash of map points with their surfaces (covariance, normal), around the latest sensor position.
class LocalMap {
 public:
  explicit LocalMap(LocalMapParams params = {});
  void clear();                                             // no points, the buffers kept
  bool empty() const { return stored_ == 0; }               // holds no point
  std::size_t size() const { return stored_; }              // points held
  const LocalMapParams& params() const { return params_; }  // as constructed

  // Adds `points` (in the sensor frame) moved by `pose` into the map frame, their covariances and normals
  // turned with it. With `refit`, the surfaces of the points added are fitted anew among their neighbours in
  // the map (within refit->radius, at most a voxel): several scans sample a surface in rings at different
  // places, where one scan alone sees a far ground as lines and tilts its normals.
  void add(const std::vector<SurfacePoint>& points, const RigidTransform& pose,
           const SurfaceParams* refit = nullptr);
  // Drops the voxels whose centre lies farther than params.radius from `position`.
  void removeFarFrom(const Eigen::Vector3d& position);

  // The stored point nearest to q within sqrt(maxDistance2), or nullptr.
  const SurfacePoint* nearest(const Eigen::Vector3f& q, float maxDistance2) const;

 private:
  std::uint32_t voxelSlot(std::uint64_t key);
  void refitSurface(SurfacePoint& point, const SurfaceParams& params);

  LocalMapParams params_;
  double inverse_ = 1.0;
  VoxelHash index_;                   // voxel key -> slot
  std::vector<SurfacePoint> points_;  // pointsPerVoxel per slot
  std::vector<std::uint8_t> counts_;  // per slot
  std::vector<std::uint64_t> keys_;   // per slot, for removal
  std::vector<std::uint32_t> freeSlots_;
  std::size_t stored_ = 0;
  std::vector<std::pair<std::uint32_t, std::uint8_t>> added_;  // (slot, index) of the last add's points
  std::vector<std::pair<float, const SurfacePoint*>> candidates_;
  std::vector<Point3f> offsets_;
};

}  // namespace sieve

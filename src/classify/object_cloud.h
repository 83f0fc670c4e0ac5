// A segment prepared for classification ([B] §3): its points relative to the ground under it (z = 0) and to
// its centroid in x y, thinned for the error of eq. 1, with what template ICP, the overlap test and the
// feature baselines read of it. Built once per segment; matching reads it only.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"
#include "../voxel/voxel_hash.h"

namespace sieve {

// Points bucketed in a dense 3D grid over their bounds (a copy of them), for nearest-neighbour queries within
// a radius of at most one cell: a query reads the 27 cells around it by index, no hashing.
class PointGrid {
 public:
  void build(const std::vector<Eigen::Vector3f>& points, double cell);
  // The index of the point nearest to q within sqrt(maxDistance2) (<= the cell), or -1; its squared distance
  // (or maxDistance2 when none) in *distance2.
  int nearest(const Eigen::Vector3f& q, float maxDistance2, float* distance2 = nullptr) const;
  // Calls f(index) for every point in the 27 cells around q.
  template <class F>
  void forEachAround(const Eigen::Vector3f& q, F&& f) const {
    std::int64_t c[3];
    if (!cellOf(q, c)) return;
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          const std::int64_t x = c[0] + dx, y = c[1] + dy, z = c[2] + dz;
          if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] || z >= dims_[2]) continue;
          const std::size_t cell = std::size_t((x * dims_[1] + y) * dims_[2] + z);
          for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) f(items_[k]);
        }
  }
  const std::vector<Eigen::Vector3f>& points() const { return points_; }
  double cell() const { return cell_; }

 private:
  // q's cell, or false when q is more than one cell outside the bounds (nothing within a cell of it).
  bool cellOf(const Eigen::Vector3f& q, std::int64_t c[3]) const;
  std::vector<Eigen::Vector3f> points_;
  double cell_ = 1, inverse_ = 1;
  Eigen::Vector3d lower_ = Eigen::Vector3d::Zero();  // the grid's corner: one cell below the lowest point
  std::int64_t dims_[3] = {0, 0, 0};
  std::vector<std::uint32_t> start_, items_;
  std::vector<Eigen::Vector3f> sorted_;  // the points in cell order (items_ gives their index), read in a row
};

struct ObjectCloudParams {
  double errorVoxel = 0.2;    // m, error-voxel: eq. 1 sums over one random point per voxel of each side
  double searchRadius = 0.5;  // m, icp-cutoff: correspondences farther apart are left out (the grid's cell)
  double overlapVoxel = 0.4;  // m, overlap-voxel: the overlap test's plane per voxel and its neighbourhood
  double matchVoxel = 0.1;    // m, match-voxel: nearest neighbours are searched among one point per voxel
  std::uint64_t seed = 1;     // seed: the random choices (error points, ICP samples) follow it
};

struct ObjectCloud {
  std::vector<Eigen::Vector3f> points;     // relative to (centroid x, centroid y, ground z)
  std::vector<std::uint32_t> errorSample;  // indices: one random point per error-voxel
  PointGrid grid;  // over one point per match-voxel: nearest neighbours of ICP, eq. 1 and the overlap test
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();       // what was subtracted (absolute)
  double principalYaw = 0;                                // rad, of the x y spread's major axis
  Eigen::Vector3d eigenvalues = Eigen::Vector3d::Zero();  // of the 3D covariance, descending (m^2)
  double height = 0;                                      // m, top above the ground
  Eigen::Vector2d extent =
      Eigen::Vector2d::Zero();  // m, x y spread along and across the major axis (2 sigma)
  std::uint64_t key = 0;        // a hash of the points, for the seeded choices
  // The overlap test's planes: per overlap-voxel, the normal of its points' plane.
  VoxelHash overlapIndex;
  std::vector<Eigen::Vector3f> overlapNormals;
  double overlapInverse = 1;
};

// Indices of the first point of each voxel (m), in the points' order (all of them for voxel <= 0).
std::vector<std::uint32_t> firstPerVoxel(const std::vector<Eigen::Vector3f>& points, double voxel);

// groundZ: the ground under the segment in the cloud's absolute coordinates (NaN: its lowest points', the
// 2nd percentile of z). Invalid points are left out; an empty result for a segment without valid points.
ObjectCloud prepareObject(const PointCloud& cloud, double groundZ, const ObjectCloudParams& params);

}  // namespace sieve

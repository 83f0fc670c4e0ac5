// One accumulated map of every registered scan ([B] §2.3.2: "all registered points merged into one voxel
// map"): the points in the map frame, thinned to one per cell of point-spacing (the first to arrive), each
// with the scan it came from and its index there, so labels and truth can be traced back to the scans. Its
// memory grows with the surface mapped, not with the number of scans.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"
#include "../voxel/voxel_hash.h"

namespace sieve {

// How the scans' points are merged into the map.
struct AccumulatedMapParams {
  // m, map-point-spacing: one point kept per cell of this edge (0: every point). A divisor of 0.1 m keeps
  // [B]'s sharpness (occupied 10 cm cells) exactly that of all the points.
  double pointSpacing = 0.05;
};

// The merged map: the registered scans' points in the map frame, thinned to one per cell of
// map-point-spacing, each with the scan and the point it came from (docs/mapping.md, merge).
class AccumulatedMap {
 public:
  // origin: the map frame's origin (the map's coordinates are float32 relative to it).
  AccumulatedMap(AccumulatedMapParams params, std::array<double, 3> origin);

  // Adds points already in the map frame (relative to the origin) where keep[i] != 0; intensity may be empty;
  // scanClass: the class the scan's own segmentation gave each point (kept beside the map's points).
  void add(const std::vector<Point3f>& points, const std::vector<float>& intensity,
           const std::vector<std::uint8_t>& keep, const std::vector<std::uint8_t>& scanClass,
           std::uint32_t frame);

  std::size_t size() const { return points_.size(); }              // points kept
  std::size_t offered() const { return offered_; }                 // points given to add() and kept by `keep`
  const std::array<double, 3>& origin() const { return origin_; }  // m, as constructed
  const std::vector<Point3f>& points() const { return points_; }   // m, relative to origin
  const std::vector<std::uint32_t>& frames() const { return frames_; }              // per point, its scan
  const std::vector<std::uint32_t>& pointIndices() const { return pointIndices_; }  // per point, in its scan

  // The class each kept point had in its own scan.
  const std::vector<std::uint8_t>& scanClasses() const { return scanClasses_; }

  // The map as a cloud: x y z intensity, and the extras frame and point (uint32: the scan and its point).
  // Moves the points out (the scan classes stay until the next add).
  PointCloud release();

 private:
  AccumulatedMapParams params_;
  std::array<double, 3> origin_;
  double inverse_ = 0;
  VoxelHash cells_;
  std::vector<Point3f> points_;
  std::vector<float> intensity_;
  std::vector<std::uint32_t> frames_, pointIndices_;
  std::vector<std::uint8_t> scanClasses_;
  std::size_t offered_ = 0;
};

// Occupied cells of a `cell`-metre grid anchored at whole multiples of the cell in absolute coordinates
// (origin + p), over the valid points: [B]'s sharpness (fewer = sharper, for maps of the same scans).
std::size_t occupiedCells(const PointCloud& cloud, double cell = 0.1);

}  // namespace sieve

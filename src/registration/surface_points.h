// The points ICP works on: a scan's chosen points thinned to one per voxel, each with the shape of the
// surface around it (its neighbours' covariance), which the point-to-plane and GICP variants weigh residuals
// by (Segal et al., Generalized-ICP, 2009: a plane-like covariance per point).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve {

struct SurfacePoint {
  Point3f position;  // m
  Point3f normal;    // unit, direction of least spread of the neighbours (0 0 0 when they span no plane)
  // What point-to-plane ICP weighs a residual by (upper triangle xx xy xz yy yz zz): n n^T on a plane; on a
  // line, the directions across it that a scan's line can be trusted in (line_information); zero when the
  // neighbours are scattered (vegetation) or too few.
  std::array<float, 6> information{0, 0, 0, 0, 0, 0};
  // Plane-regularised covariance (GICP): the neighbours' principal axes with spreads (1, 1, epsilon), epsilon
  // along the normal; upper triangle xx xy xz yy yz zz. The identity where too few neighbours were found.
  std::array<float, 6> covariance{1, 0, 0, 1, 0, 1};
  // A ground point: its surface was fitted among the ground's points over a wider radius (a scan sees far
  // ground in rings metres apart), and the local map keeps it instead of refitting it among all its points.
  bool ground = false;
};

struct SurfaceParams {
  double radius = 1.0;         // m, normal-radius: neighbours within this shape a point's surface
  int neighbours = 12;         // normal-neighbours: the nearest this many of them
  double planeEpsilon = 1e-3;  // GICP's spread along the normal, relative to the in-plane spreads
  // A neighbourhood whose second spread (eigenvalue) is below this fraction of its first is a line (a single
  // ring on the ground, a wire), whose normal means nothing: such a point gets no normal.
  double minPlanarity = 0.05;
  // m, ground-plane-tolerance: a ground window is a plane only when its points lie within this (RMS) of the
  // plane fitted to them; a window over curved ground is not grown further (its normal would be wrong).
  double groundPlaneTolerance = 0.05;
};

// The surface of a point from its neighbours (the point itself among them, coordinates relative to it):
// normal, point-to-plane information and plane-like covariance when they span a plane; on a line, the
// information of line_information; none (identity covariance, no information) otherwise. `out.ground` says
// which line rule applies.
void fitSurface(const std::vector<Point3f>& offsets, const SurfaceParams& params, SurfacePoint& out);

// The surfaces of ground points, the ground being a height field: planes z = a + b x + c y fitted to the
// points of `sample` in the 3 x 3 cells (of 2/3 the radius) around each point, from per-cell sums, so the
// cost does not grow with the radius; where those points lie along a line (one ring), the 7 x 7 cells around.
// Points whose neighbourhood stays a line or holds fewer than 5 points get no surface.
void fitGroundSurfaces(const std::vector<Point3f>& points, const std::vector<Point3f>& sample,
                       const SurfaceParams& params, std::vector<SurfacePoint>& out);

// A line-like neighbourhood along d is either a real line (a pole, a trunk, a post: vertical, |d_z| >= 0.7,
// trusted across both its perpendiculars) or the trace of one scan line on a surface, which a spinning sensor
// draws where its rings are farther apart than the neighbourhood (far ground, a far wall). A trace slides
// with the sensor along the surface, so only the surface's own normal is trusted: off the ground the
// horizontal across d (a wall's); on the ground nothing (a slope's normal is not the vertical). Returns the
// information matrix (symmetric).
Eigen::Matrix3d lineInformation(const Eigen::Vector3d& direction, bool ground);

// The first point (in the order of `indices`) of each voxel of edge `voxel` m: a deterministic thinning that
// keeps real returns (not voxel centres). Indices of invalid points are skipped.
void thinToVoxels(const std::vector<Point3f>& points, const std::vector<std::uint32_t>& indices, double voxel,
                  std::vector<std::uint32_t>& kept);

// The surface of each point from its nearest neighbours among `points` themselves (a scan's own points; the
// local map refits its points' surfaces among the points of several scans, local_map.h).
void estimateSurfaces(const std::vector<Point3f>& points, const SurfaceParams& params,
                      std::vector<SurfacePoint>& out);
// The same with the neighbours searched among `neighbourhood` (a denser sample of the same scan); `ground`
// marks the points ground (the line rule of lineInformation).
void estimateSurfaces(const std::vector<Point3f>& points, const std::vector<Point3f>& neighbourhood,
                      const SurfaceParams& params, std::vector<SurfacePoint>& out, bool ground);

}  // namespace sieve

// A rigid motion in double precision, and moving a cloud with it while keeping its double origin: coordinates
// are float32 relative to a double origin (docs/architecture.md), so a UTM-sized map keeps millimetres.
#pragma once

#include <Eigen/Core>
#include <array>

#include "point_cloud.h"

namespace sieve {

// x' = rotation * x + translation. Poses are sensor-to-map transforms of this kind (docs/map_folder.md).
struct RigidTransform {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();

  static RigidTransform fromMatrix(const Eigen::Matrix4d& m);  // from a homogeneous 4 x 4 (its top rows)
  Eigen::Matrix4d matrix() const;                              // as a homogeneous 4 x 4

  Eigen::Vector3d operator*(const Eigen::Vector3d& p) const { return rotation * p + translation; }
  RigidTransform operator*(const RigidTransform& o) const;  // this after o
  RigidTransform inverse() const;

  // The twist (v, w): translation part v (m), rotation vector w (rad), of the screw motion that this
  // transform completes in unit time; exp is its inverse. exp(s * log()) is the motion after the fraction s,
  // the constant-velocity model of deskewing.
  Eigen::Matrix<double, 6, 1> log() const;
  static RigidTransform exp(const Eigen::Matrix<double, 6, 1>& twist);
  RigidTransform scaled(double fraction) const { return exp(fraction * log()); }

  // The nearest rotation restored (through a unit quaternion): a pose composed frame after frame, and its
  // inverse taken as a transpose, would otherwise let rounding grow without bound.
  RigidTransform orthonormalized() const;

  double angleRad() const;                                // rotation angle, 0..pi
  double distance() const { return translation.norm(); }  // m, the translation's length
};

// A cloud's points in absolute coordinates of their frame are origin + p. Moved by `transform` and written
// relative to `targetOrigin`, each point becomes R p + (R origin + t - targetOrigin), computed in double and
// rounded once to float. Invalid points (NaN, padding) stay as they are. `out` may be `in`.
void transformPoints(const PointCloud& in, const RigidTransform& transform,
                     const std::array<double, 3>& targetOrigin, std::vector<Point3f>& out);
// The whole cloud moved: every attribute kept, origin = targetOrigin.
PointCloud transformedCloud(const PointCloud& in, const RigidTransform& transform,
                            const std::array<double, 3>& targetOrigin);

}  // namespace sieve

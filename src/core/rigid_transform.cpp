#include "rigid_transform.h"

#include <Eigen/Geometry>
#include <cmath>

namespace sieve {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d m;
  m << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return m;
}

// The left Jacobian of SO(3) and its inverse, which relate the twist's v to the translation (t = J v).
Eigen::Matrix3d leftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d k = skew(w);
  if (theta < 1e-9) return Eigen::Matrix3d::Identity() + 0.5 * k;
  return Eigen::Matrix3d::Identity() + (1 - std::cos(theta)) / (theta * theta) * k +
         (theta - std::sin(theta)) / (theta * theta * theta) * k * k;
}

Eigen::Matrix3d inverseLeftJacobian(const Eigen::Vector3d& w) {
  const double theta = w.norm();
  const Eigen::Matrix3d k = skew(w);
  if (theta < 1e-9) return Eigen::Matrix3d::Identity() - 0.5 * k;
  const double half = 0.5 * theta;
  return Eigen::Matrix3d::Identity() - 0.5 * k +
         (1 - half * std::cos(half) / std::sin(half)) / (theta * theta) * k * k;
}

}  // namespace

RigidTransform RigidTransform::fromMatrix(const Eigen::Matrix4d& m) {
  RigidTransform t;
  t.rotation = m.topLeftCorner<3, 3>();
  t.translation = m.topRightCorner<3, 1>();
  return t;
}

Eigen::Matrix4d RigidTransform::matrix() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = rotation;
  m.topRightCorner<3, 1>() = translation;
  return m;
}

RigidTransform RigidTransform::operator*(const RigidTransform& o) const {
  RigidTransform t;
  t.rotation = rotation * o.rotation;
  t.translation = rotation * o.translation + translation;
  return t;
}

RigidTransform RigidTransform::inverse() const {
  RigidTransform t;
  t.rotation = rotation.transpose();
  t.translation = -(t.rotation * translation);
  return t;
}

Eigen::Matrix<double, 6, 1> RigidTransform::log() const {
  const Eigen::AngleAxisd axisAngle(rotation);
  const Eigen::Vector3d w = axisAngle.angle() * axisAngle.axis();
  Eigen::Matrix<double, 6, 1> twist;
  twist.head<3>() = inverseLeftJacobian(w) * translation;
  twist.tail<3>() = w;
  return twist;
}

RigidTransform RigidTransform::exp(const Eigen::Matrix<double, 6, 1>& twist) {
  const Eigen::Vector3d w = twist.tail<3>();
  const double theta = w.norm();
  RigidTransform t;
  t.rotation = theta < 1e-12 ? Eigen::Matrix3d(Eigen::Matrix3d::Identity() + skew(w))
                             : Eigen::AngleAxisd(theta, w / theta).toRotationMatrix();
  t.translation = leftJacobian(w) * twist.head<3>();
  return t;
}

RigidTransform RigidTransform::orthonormalized() const {
  RigidTransform t = *this;
  t.rotation = Eigen::Quaterniond(rotation).normalized().toRotationMatrix();
  return t;
}

double RigidTransform::angleRad() const {
  const double c = std::clamp(0.5 * (rotation.trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}

void transformPoints(const PointCloud& in, const RigidTransform& transform,
                     const std::array<double, 3>& targetOrigin, std::vector<Point3f>& out) {
  const Eigen::Vector3d origin(in.origin[0], in.origin[1], in.origin[2]);
  const Eigen::Vector3d shift = transform.rotation * origin + transform.translation -
                                Eigen::Vector3d(targetOrigin[0], targetOrigin[1], targetOrigin[2]);
  const Eigen::Matrix3d& r = transform.rotation;
  out.resize(in.points.size());
  for (std::size_t i = 0; i < in.points.size(); ++i) {
    const Point3f p = in.points[i];
    if (!isValidPoint(p)) {
      out[i] = p;
      continue;
    }
    const Eigen::Vector3d q = r * Eigen::Vector3d(p.x, p.y, p.z) + shift;
    out[i] = {float(q.x()), float(q.y()), float(q.z())};
  }
}

PointCloud transformedCloud(const PointCloud& in, const RigidTransform& transform,
                            const std::array<double, 3>& targetOrigin) {
  PointCloud out = in;
  transformPoints(in, transform, targetOrigin, out.points);
  out.origin = targetOrigin;
  return out;
}

}  // namespace sieve

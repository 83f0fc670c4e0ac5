#include "icp.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <thread>

#include "../core/errors.h"

namespace sieve {

IcpMetric icpMetricFromName(const std::string& name) {
  if (name == "point-to-point") return IcpMetric::PointToPoint;
  if (name == "point-to-plane") return IcpMetric::PointToPlane;
  if (name == "gicp") return IcpMetric::Gicp;
  throw UsageError("icp-metric must be point-to-point, point-to-plane or gicp, not '" + name + "'");
}

const char* icpMetricName(IcpMetric metric) {
  switch (metric) {
    case IcpMetric::PointToPoint:
      return "point-to-point";
    case IcpMetric::PointToPlane:
      return "point-to-plane";
    case IcpMetric::Gicp:
      return "gicp";
  }
  return "?";
}

RobustKernel robustKernelFromName(const std::string& name) {
  if (name == "none") return RobustKernel::None;
  if (name == "huber") return RobustKernel::Huber;
  if (name == "cauchy") return RobustKernel::Cauchy;
  if (name == "geman-mcclure") return RobustKernel::GemanMcClure;
  throw UsageError("icp-kernel must be none, huber, cauchy or geman-mcclure, not '" + name + "'");
}

const char* robustKernelName(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::None:
      return "none";
    case RobustKernel::Huber:
      return "huber";
    case RobustKernel::Cauchy:
      return "cauchy";
    case RobustKernel::GemanMcClure:
      return "geman-mcclure";
  }
  return "?";
}

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

// Iteratively reweighted least squares weight of a residual of squared size e2 (m^2).
double kernelWeight(RobustKernel kernel, double e2, double scale) {
  const double s2 = scale * scale;
  switch (kernel) {
    case RobustKernel::None:
      return 1.0;
    case RobustKernel::Huber: {
      const double e = std::sqrt(e2);
      return e <= scale ? 1.0 : scale / e;
    }
    case RobustKernel::Cauchy:
      return 1.0 / (1.0 + e2 / s2);
    case RobustKernel::GemanMcClure: {
      const double d = s2 + e2;
      return s2 * s2 / (d * d);
    }
  }
  return 1.0;
}

Eigen::Matrix3d covarianceMatrix(const std::array<float, 6>& c) {
  Eigen::Matrix3d m;
  m << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  return m;
}

// The information matrix of a correspondence: how much each direction of its residual counts, scaled so
// that a residual along a surface's normal counts in metres for every metric.
Eigen::Matrix3d information(IcpMetric metric, const SurfacePoint& source, const SurfacePoint& target,
                            const Eigen::Matrix3d& rotation, double planeEpsilon) {
  switch (metric) {
    case IcpMetric::PointToPoint:
      return Eigen::Matrix3d::Identity();
    case IcpMetric::PointToPlane:
      // The map point's plane (or trusted directions of its line); nothing where it has no shape: as a
      // point-to-point pair it would pull the scan's rings onto the map's, which move with the sensor, a
      // bias towards no motion.
      return covarianceMatrix(target.information);
    case IcpMetric::Gicp: {
      // GICP's (C_target + R C_source R^T)^-1; both are plane-like with spread epsilon along the normal, so
      // their sum is about 2 epsilon there: times 2 epsilon, a residual along the normal counts in metres.
      const Eigen::Matrix3d sum = covarianceMatrix(target.covariance) +
                                  rotation * covarianceMatrix(source.covariance) * rotation.transpose();
      return (2 * planeEpsilon) * sum.inverse();
    }
  }
  return Eigen::Matrix3d::Identity();
}

struct LinearSystem {
  Matrix6d h = Matrix6d::Zero();
  Vector6d b = Vector6d::Zero();
  double squaredError = 0;     // in the metric's distance
  double squaredDistance = 0;  // between the corresponding points
  std::size_t count = 0;
  std::size_t informative = 0;  // pairs whose information is not zero (a map point with a shape)
};

// Data association and linearisation at `pose` of source points [begin, end): each one's nearest map point,
// its residual r = pose * p - q, the Jacobian [I, -[x]x] of the left perturbation exp(delta) * pose at x.
void accumulate(const std::vector<SurfacePoint>& source, std::size_t begin, std::size_t end, const LocalMap& map,
                const RigidTransform& pose, const IcpParams& params, LinearSystem& system) {
  const float maxDistance2 = float(params.maxDistance * params.maxDistance);
  for (std::size_t k = begin; k < end; ++k) {
    const SurfacePoint& s = source[k];
    const Eigen::Vector3d x = pose * Eigen::Vector3d(s.position.x, s.position.y, s.position.z);
    const SurfacePoint* target = map.nearest(x.cast<float>(), maxDistance2);
    if (!target) continue;
    const Eigen::Vector3d r = x - Eigen::Vector3d(target->position.x, target->position.y, target->position.z);
    const Eigen::Matrix3d omega = information(params.metric, s, *target, pose.rotation, params.planeEpsilon);
    const double e2 = r.dot(omega * r);
    const double w = kernelWeight(params.kernel, e2, params.kernelScale);
    Eigen::Matrix<double, 3, 6> j;
    j.leftCols<3>().setIdentity();
    j.rightCols<3>() << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;
    const Eigen::Matrix<double, 6, 3> jtw = j.transpose() * (w * omega);
    system.h.noalias() += jtw * j;
    system.b.noalias() += jtw * r;
    system.squaredError += e2;
    system.squaredDistance += r.squaredNorm();
    ++system.count;
    system.informative += omega.trace() > 0 ? 1 : 0;
  }
}

// The whole linear system, in fixed chunks of the source summed in chunk order: the same sums, bit for bit,
// whether one thread or several take the chunks.
LinearSystem buildLinearSystem(const std::vector<SurfacePoint>& source, const LocalMap& map,
                               const RigidTransform& pose, const IcpParams& params) {
  constexpr std::size_t kChunk = 512;
  const std::size_t chunks = (source.size() + kChunk - 1) / kChunk;
  std::vector<LinearSystem> partial(chunks);
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t c = next++; c < chunks; c = next++)
      accumulate(source, c * kChunk, std::min(source.size(), (c + 1) * kChunk), map, pose, params, partial[c]);
  };
  const std::size_t threads = std::min<std::size_t>(std::size_t(std::max(1, params.threads)), chunks);
  std::vector<std::thread> helpers;
  for (std::size_t t = 1; t < threads; ++t) helpers.emplace_back(work);
  work();
  for (auto& h : helpers) h.join();
  LinearSystem system;
  for (const LinearSystem& p : partial) {
    system.h += p.h;
    system.b += p.b;
    system.squaredError += p.squaredError;
    system.squaredDistance += p.squaredDistance;
    system.count += p.count;
    system.informative += p.informative;
  }
  return system;
}

}  // namespace

IcpResult alignToMap(const std::vector<SurfacePoint>& source, const LocalMap& map,
                     const RigidTransform& initial, const IcpParams& params) {
  IcpResult result;
  result.transform = initial;
  if (map.empty() || source.empty()) return result;
  // The pose two iterations back: when a correspondence flips between two maps points, the iterations
  // alternate between two poses a fraction of a millimetre apart and never take a small step.
  RigidTransform twoBack = initial, oneBack = initial;
  IcpParams current = params;
  for (int iteration = 0; iteration < params.maxIterations; ++iteration) {
    const LinearSystem system = buildLinearSystem(source, map, result.transform, current);
    result.iterations = iteration + 1;
    // Pairs that say something: a scan matched only to shapeless map points (vegetation) is not registered.
    result.correspondences = system.informative;
    result.rmse = system.count ? std::sqrt(system.squaredError / double(system.count)) : 0.0;
    if (system.informative < params.minCorrespondences) return result;
    // A little damping keeps directions the scene does not constrain (a corridor's axis) where they are.
    Matrix6d h = system.h;
    h.diagonal().array() += 1e-9 * h.trace() + 1e-12;
    const Vector6d delta = h.ldlt().solve(-system.b);
    if (!delta.allFinite()) return result;
    result.transform = (RigidTransform::exp(delta) * result.transform).orthonormalized();
    const RigidTransform cycle = twoBack.inverse() * result.transform;
    if ((delta.head<3>().norm() < params.convergence && delta.tail<3>().norm() < params.convergence) ||
        (iteration >= 2 && cycle.distance() < params.convergence && cycle.angleRad() < params.convergence)) {
      result.converged = true;
      break;
    }
    twoBack = oneBack;
    oneBack = result.transform;
    if (params.minDistance > 0) {
      const double spread = 3 * std::sqrt(system.squaredDistance / double(system.count));
      current.maxDistance = std::clamp(spread, params.minDistance, current.maxDistance);
      current.kernelScale = params.kernelScale * current.maxDistance / params.maxDistance;
    }
  }
  return result;
}

}  // namespace sieve

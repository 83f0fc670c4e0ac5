// Iterative closest point against a LocalMap: correspondences to the nearest map point within a distance,
// then one Gauss-Newton step on SE(3) of the robustly weighted residuals, until the step is negligible.
// Three residuals, one solver: point-to-point (Besl & McKay 1992), point-to-plane (Chen & Medioni 1992: the
// map point's normal), GICP (Segal et al. 2009: both points' plane-like covariances). [B] §2.3.2 registers
// with ICP on the large segments; which variant and kernel Sieve uses was measured (docs/mapping.md).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "../core/rigid_transform.h"
#include "local_map.h"
#include "surface_points.h"

namespace sieve {

// The distance ICP minimises: to the corresponding point, to its surface's plane, or GICP's (both surfaces'
// covariances).
enum class IcpMetric { PointToPoint, PointToPlane, Gicp };
// How residuals are down-weighted (iteratively reweighted least squares; docs/mapping.md).
enum class RobustKernel { None, Huber, Cauchy, GemanMcClure };
IcpMetric icpMetricFromName(const std::string& name);        // point-to-point | point-to-plane | gicp
const char* icpMetricName(IcpMetric metric);                 // the name icpMetricFromName takes
RobustKernel robustKernelFromName(const std::string& name);  // none | huber | cauchy | geman-mcclure
const char* robustKernelName(RobustKernel kernel);           // the name robustKernelFromName takes

// One ICP run's parameters.
struct IcpParams {
  IcpMetric metric = IcpMetric::PointToPlane;        // icp-metric
  RobustKernel kernel = RobustKernel::GemanMcClure;  // icp-kernel
  double maxDistance = 1.0;                          // m: correspondences farther apart are left out
  double kernelScale = 0.2;                          // m: the robust kernel's scale
  // m: with minDistance > 0 the distance shrinks as the fit tightens, to three times the RMS distance between
  // corresponding points but not below this (and the kernel with it, a third of the distance): the wide
  // first search a poor guess needs, without its outliers and its cost once the scan has locked on.
  double minDistance = 0;
  int maxIterations = 50;               // icp-max-iterations
  double convergence = 1e-4;            // icp-convergence: steps below this (m, and rad) end the iterations
  std::size_t minCorrespondences = 30;  // fewer and the step is not taken (the result is not converged)
  double planeEpsilon = 1e-3;  // GICP: the surfaces' spread along their normals (SurfaceParams::planeEpsilon)
  int threads = 1;  // threads sharing each iteration's correspondences (the result does not depend on it)
};

// Where ICP ended.
struct IcpResult {
  RigidTransform transform;         // source (sensor) frame to map frame
  int iterations = 0;               // taken
  bool converged = false;           // the last step was below convergence (else the iterations ran out)
  std::size_t correspondences = 0;  // of the last iteration, those with a non-zero information
  double rmse = 0;                  // m, of the last iteration's residuals (in the metric's distance)
};

// Registers `source` (sensor frame) to `map`, starting from `initial`.
IcpResult alignToMap(const std::vector<SurfacePoint>& source, const LocalMap& map,
                     const RigidTransform& initial, const IcpParams& params);

}  // namespace sieve

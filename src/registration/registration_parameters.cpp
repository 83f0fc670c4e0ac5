// The registration's parameters as a list (core/parameters.h): what `sieve map` offers under "Registration"
// and what presets and config files set.
#include "icp.h"
#include "scan_registration.h"

namespace sieve {

ParameterList registrationParameters(RegistrationParams& r) {
  ParameterList list;
  list.add("large-segment-extent", r.largeSegmentExtent,
           "m: a segment is large when the square root of its largest covariance eigenvalue exceeds this",
           0.0, 1000.0);
  list.add("register-ground-spacing", r.groundSpacing,
           "m: ground points join the registration points one per cell of this edge (0: no ground)", 0.0,
           100.0);
  list.add("register-voxel", r.voxel, "m: registration points are thinned to one per voxel of this edge",
           0.01, 10.0);
  list.add("min-registration-points", r.minPoints,
           "Fewer large-segment points than this and the scan is registered on all its points", 1, 100000000);
  list.addChoice("icp-metric",
                 {[&r] { return std::string(icpMetricName(r.icp.metric)); },
                  [&r](const std::string& name) { r.icp.metric = icpMetricFromName(name); }},
                 "ICP residual: point-to-point, point-to-plane or gicp",
                 {"point-to-point", "point-to-plane", "gicp"});
  list.addChoice("icp-kernel",
                 {[&r] { return std::string(robustKernelName(r.icp.kernel)); },
                  [&r](const std::string& name) { r.icp.kernel = robustKernelFromName(name); }},
                 "Robust kernel: none, huber, cauchy or geman-mcclure",
                 {"none", "huber", "cauchy", "geman-mcclure"});
  list.add("icp-max-iterations", r.icp.maxIterations, "ICP iterations at most", 1, 1000);
  list.add("icp-convergence", r.icp.convergence, "m and rad: ICP stops when a step is smaller", 1e-9, 1.0);
  list.add("initial-threshold", r.initialThreshold,
           "m: how far off the first guesses are assumed to be (the correspondence distance is three "
           "times the guesses' RMS error)",
           0.01, 100.0);
  list.add("icp-min-distance", r.minDistance, "m: the correspondence distance is at least this", 0.01, 100.0);
  list.add("icp-max-distance", r.maxDistance, "m: ... and at most this", 0.01, 100.0);
  list.add("max-correction", r.maxCorrection,
           "m: a registration farther than this from its guess is a jump: the scan falls back", 0.0, 10000.0);
  list.add("max-correction-deg", r.maxCorrectionDeg, "deg: ... or one turned more than this", 0.0, 180.0);
  list.add("local-map-voxel", r.localMap.voxel, "m: cell of the local map's neighbour search", 0.05, 100.0);
  list.add("local-map-points-per-voxel", r.localMap.pointsPerVoxel, "Points a local-map cell holds", 1, 255);
  list.add("local-map-radius", r.localMap.radius,
           "m: local-map cells farther than this from the sensor are dropped", 1.0, 1e6);
  list.add("normal-radius", r.surface.radius, "m: neighbours within this give a point its surface", 0.01,
           100.0);
  list.add("normal-neighbours", r.surface.neighbours, "... the nearest this many of them", 3, 100);
  list.add("normal-voxel", r.normalVoxel,
           "m: surfaces are fitted among the scan's registration points thinned to this", 0.01, 10.0);
  list.add("ground-normal-radius", r.groundNormalRadius,
           "m: a ground point's surface from the ground points within this (three times it where the "
           "rings are farther apart)",
           0.1, 100.0);
  list.add("ground-normal-voxel", r.groundNormalVoxel, "m: ... thinned to this", 0.01, 10.0);
  list.add("min-planarity", r.surface.minPlanarity,
           "Neighbours whose second spread is below this fraction of the first are a line, not a plane", 0.0,
           1.0);
  return list;
}

}  // namespace sieve

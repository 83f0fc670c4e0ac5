#include "scan_registration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "../core/angles.h"

namespace sieve {

const char* frameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::Ok:
      return "ok";
    case FrameStatus::AllPoints:
      return "all-points";
    case FrameStatus::Prior:
      return "prior";
    case FrameStatus::Skipped:
      return "skipped";
  }
  return "?";
}

void selectRegistrationPoints(const std::vector<Point3f>& points,
                              const std::vector<std::uint8_t>& classification,
                              const std::vector<std::uint32_t>& segment,
                              const std::vector<SegmentSummary>& segments, const RegistrationParams& params,
                              bool allPoints, std::vector<std::uint32_t>& selected) {
  RegistrationIndices indices;
  selectRegistrationPoints(points, classification, segment, segments, params, allPoints, params.voxel,
                           allPoints ? params.voxel : params.groundSpacing, indices);
  selected = std::move(indices.objects);
  selected.insert(selected.end(), indices.ground.begin(), indices.ground.end());
}

void selectRegistrationPoints(const std::vector<Point3f>& points,
                              const std::vector<std::uint8_t>& classification,
                              const std::vector<std::uint32_t>& segment,
                              const std::vector<SegmentSummary>& segments, const RegistrationParams& params,
                              bool allPoints, double objectVoxel, double groundVoxel,
                              RegistrationIndices& out) {
  constexpr std::uint8_t kGround = 2, kNoise = 7;
  std::vector<std::uint8_t> large(segments.size() + 1, 0);
  const double extent2 = params.largeSegmentExtent * params.largeSegmentExtent;
  for (const SegmentSummary& s : segments)
    if (s.id <= segments.size()) large[s.id] = s.eigenvalues[0] > extent2 ? 1 : 0;
  std::vector<std::uint32_t> objects, ground;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::uint8_t c = classification[i];
    if (c == kNoise || c == 0 || !isValidPoint(points[i])) continue;
    if (c == kGround) {
      ground.push_back(std::uint32_t(i));
      continue;
    }
    const std::uint32_t id = segment[i];
    if (allPoints || (id < large.size() && large[id])) objects.push_back(std::uint32_t(i));
  }
  thinToVoxels(points, objects, objectVoxel, out.objects);
  out.ground.clear();
  if (groundVoxel > 0) thinToVoxels(points, ground, groundVoxel, out.ground);
}

ScanRegistration::ScanRegistration(RegistrationParams params)
    : params_(std::move(params)), map_(params_.localMap) {}

RigidTransform ScanRegistration::predict(const RigidTransform* priorMotion) const {
  return lastPose_ * (priorMotion ? *priorMotion : lastMotion_);
}

void ScanRegistration::select(const RegistrationInput& input, bool allPoints, Selection& out) {
  const auto& points = *input.points;
  const bool timed = input.time && input.time->size() == points.size();
  out.timed = timed;
  auto take = [&](const std::vector<std::uint32_t>& indices, TimedPoints& to) {
    to.points.resize(indices.size());
    to.time.resize(timed ? indices.size() : 0);
    for (std::size_t k = 0; k < indices.size(); ++k) {
      to.points[k] = points[indices[k]];
      if (timed) to.time[k] = (*input.time)[indices[k]];
    }
  };
  const double groundVoxel = allPoints ? params_.voxel : params_.groundSpacing;
  selectRegistrationPoints(points, *input.classification, *input.segment, *input.segments, params_, allPoints,
                           params_.voxel, groundVoxel, indices_);
  take(indices_.objects, out.objects);
  take(indices_.ground, out.ground);
  // The surfaces are fitted among denser samples of the same points.
  selectRegistrationPoints(points, *input.classification, *input.segment, *input.segments, params_, allPoints,
                           std::min(params_.normalVoxel, params_.voxel),
                           groundVoxel > 0 ? std::min(params_.groundNormalVoxel, groundVoxel) : 0, indices_);
  take(indices_.objects, out.objectNeighbourhood);
  take(indices_.ground, out.groundNeighbourhood);
  out.groundShared = groundVoxel > 0 && std::min(params_.groundNormalVoxel, groundVoxel) == groundVoxel;
}

void ScanRegistration::fitSurfaces(Selection& s, const RigidTransform& motion, double interval) {
  auto deskewed = [&](const TimedPoints& t, std::vector<Point3f>& out) -> const std::vector<Point3f>& {
    if (!s.timed) return t.points;
    deskewPoints(t.points, t.time, motion, interval, out);
    return out;
  };
  const auto& objects = deskewed(s.objects, deskewedObjects_);
  const auto& ground = deskewed(s.ground, deskewedGround_);
  const auto& objectSample = deskewed(s.objectNeighbourhood, deskewedObjectSample_);
  const auto& groundSample = deskewed(s.groundNeighbourhood, deskewedGroundSample_);
  fitPoints(objects, objectSample, ground, groundSample, params_.icp.metric == IcpMetric::Gicp, s.surfaces);
  // The map takes the denser samples: a scan matched against them finds its correspondences closer, where a
  // plane through a sparse neighbour stands for the surface less well. Where the ground is sampled alike for
  // both (register-ground-spacing = ground-normal-voxel), its surfaces are the same.
  if (s.groundShared) {
    s.mapSurfaces.assign(objectSample.size(), SurfacePoint{});
    for (std::size_t k = 0; k < objectSample.size(); ++k) s.mapSurfaces[k].position = objectSample[k];
    s.mapSurfaces.insert(s.mapSurfaces.end(), s.surfaces.end() - std::ptrdiff_t(ground.size()),
                         s.surfaces.end());
  } else {
    fitPoints(objectSample, objectSample, groundSample, groundSample, false, s.mapSurfaces);
  }
}

void ScanRegistration::fitPoints(const std::vector<Point3f>& objects,
                                 const std::vector<Point3f>& objectSample, const std::vector<Point3f>& ground,
                                 const std::vector<Point3f>& groundSample, bool objectSurfaces,
                                 std::vector<SurfacePoint>& out) {
  // Objects' surfaces only where the metric reads them on the scan's side (GICP); the local map fits its
  // own points' among all its points (LocalMap::add).
  if (objectSurfaces) {
    estimateSurfaces(objects, objectSample, params_.surface, out, false);
  } else {
    out.assign(objects.size(), SurfacePoint{});
    for (std::size_t k = 0; k < objects.size(); ++k) out[k].position = objects[k];
  }
  SurfaceParams groundParams = params_.surface;
  groundParams.radius = params_.groundNormalRadius;
  fitGroundSurfaces(ground, groundSample, groundParams, groundSurfaces_);
  out.insert(out.end(), groundSurfaces_.begin(), groundSurfaces_.end());
}

IcpParams ScanRegistration::icpParams() const {
  // The correspondence distance follows how far the guesses have been off so far (three of their RMS
  // deviations), within icp-min-distance and icp-max-distance; the kernel is a third of it.
  const double sigma = std::sqrt(
      (params_.initialThreshold * params_.initialThreshold + deviationSquaredSum_) / double(1 + deviations_));
  IcpParams icp = params_.icp;
  icp.maxDistance =
      std::clamp(3 * sigma, params_.minDistance, std::max(params_.minDistance, params_.maxDistance));
  icp.kernelScale = icp.maxDistance / 3;
  icp.minDistance = params_.minDistance;
  icp.planeEpsilon = params_.surface.planeEpsilon;
  return icp;
}

std::string ScanRegistration::check(const IcpResult& icp, const RigidTransform& guess) const {
  const RigidTransform correction = guess.inverse() * icp.transform;
  char text[160];
  if (icp.correspondences < params_.icp.minCorrespondences) {
    std::snprintf(text, sizeof text, "%zu correspondences", icp.correspondences);
  } else if (!icp.converged) {
    std::snprintf(text, sizeof text, "no convergence in %d iterations", icp.iterations);
  } else if (correction.distance() > params_.maxCorrection ||
             correction.angleRad() * kRadToDeg > params_.maxCorrectionDeg) {
    std::snprintf(text, sizeof text, "a jump of %.2f m, %.2f deg from the guess", correction.distance(),
                  correction.angleRad() * kRadToDeg);
  } else {
    return "";
  }
  return text;
}

ScanRegistration::Attempt ScanRegistration::attempt(Selection& selection, const RigidTransform& guess) {
  Attempt a;
  a.points = selection.surfaces.size();
  a.icp = alignToMap(selection.surfaces, map_, guess, icpParams());
  a.failure = check(a.icp, guess);
  return a;
}

void ScanRegistration::accept(const RigidTransform& pose, const RigidTransform& guess, bool registeredNow) {
  if (frames_ > 0) {
    lastMotion_ = (lastPose_.inverse() * pose).orthonormalized();
    if (registeredNow) {
      // How far the guess was off, counted where the points are (rotation times a typical range).
      const RigidTransform deviation = guess.inverse() * pose;
      const double d = deviation.distance() + deviation.angleRad() * 0.5 * params_.localMap.radius;
      deviationSquaredSum_ += d * d;
      ++deviations_;
    }
  }
  lastPose_ = pose.orthonormalized();
  ++frames_;
}

// The first scan entered the map as measured; once the second gives the motion, it enters again deskewed.
void ScanRegistration::rebuildWithFirstScan(const RigidTransform& motion, double interval) {
  firstPending_ = false;
  map_.clear();
  fitSurfaces(first_, motion, interval);
  map_.add(first_.mapSurfaces, firstPose_, &params_.surface);
}

FrameRegistration ScanRegistration::registerScan(const RegistrationInput& input, const RigidTransform& guess,
                                                 const RigidTransform* priorMotion) {
  if (map_.empty()) return addScan(input, guess, FrameStatus::Ok, priorMotion);
  FrameRegistration out;
  const bool timed = input.time && input.time->size() == input.points->size();
  // While the first scan waits undeskewed in the map, this one is registered undeskewed too (their skews
  // cancel); otherwise deskewed with the guessed motion.
  const RigidTransform guessedMotion =
      timed && !firstPending_ ? (priorMotion ? *priorMotion : lastMotion_) : RigidTransform{};
  const bool segmentsFirst = params_.pointSet != "all";
  Selection* used = segmentsFirst ? &segments_ : &all_;
  select(input, !segmentsFirst, *used);
  Attempt a;
  if (segmentsFirst && used->objects.points.size() < params_.minPoints) {
    a.failure = std::to_string(used->objects.points.size()) +
                " large-segment points (fewer than min-registration-points " +
                std::to_string(params_.minPoints) + ")";
  } else {
    fitSurfaces(*used, guessedMotion, input.interval);
    a = attempt(*used, guess);
  }
  if (!a.failure.empty() && segmentsFirst) {
    out.note = "large segments: " + a.failure;
    out.status = FrameStatus::AllPoints;
    used = &all_;
    select(input, true, *used);
    fitSurfaces(*used, guessedMotion, input.interval);
    a = attempt(*used, guess);
  }
  out.deskewMotion = guessedMotion;
  if (!a.failure.empty()) {
    out.note += std::string(out.note.empty() ? "" : "; ") + "all points: " + a.failure;
    out.status = FrameStatus::Prior;
    out.pose = guess;
  } else {
    out.pose = a.icp.transform;
    if (timed) {
      // Deskewed again with the motion found, and the registration refined from where it ended.
      const RigidTransform motion = (lastPose_.inverse() * out.pose).orthonormalized();
      if (firstPending_) rebuildWithFirstScan(motion, input.interval);
      fitSurfaces(*used, motion, input.interval);
      const IcpResult refined = alignToMap(used->surfaces, map_, out.pose, icpParams());
      a.icp.iterations += refined.iterations;
      if (check(refined, guess).empty()) {
        out.pose = refined.transform;
        a.icp.rmse = refined.rmse;
      }
      out.deskewMotion = motion;
    }
  }
  out.deskewed = timed;
  out.points = a.points;
  out.iterations = a.icp.iterations;
  out.residual = a.icp.rmse;
  if (firstPending_) rebuildWithFirstScan(out.deskewMotion, input.interval);
  enterLocalMap(*used, out, guess);
  return out;
}

void ScanRegistration::enterLocalMap(const Selection& used, const FrameRegistration& result,
                                     const RigidTransform& guess) {
  map_.add(used.mapSurfaces, result.pose, &params_.surface);
  map_.removeFarFrom(result.pose.translation);
  accept(result.pose, guess, result.status != FrameStatus::Prior);
}

FrameRegistration ScanRegistration::replayScan(const RegistrationInput& input, const RigidTransform& guess,
                                               const RigidTransform* priorMotion,
                                               const FrameRegistration& recorded) {
  if (map_.empty()) return addScan(input, guess, FrameStatus::Ok, priorMotion);
  // registerScan's last selection: the large segments when they were accepted, else all points; fitted with
  // the motion its points were last deskewed with.
  const bool segmentsKept = params_.pointSet != "all" && recorded.status == FrameStatus::Ok;
  Selection& used = segmentsKept ? segments_ : all_;
  select(input, !segmentsKept, used);
  if (firstPending_) rebuildWithFirstScan(recorded.deskewMotion, input.interval);
  fitSurfaces(used, recorded.deskewMotion, input.interval);
  enterLocalMap(used, recorded, guess);
  return recorded;
}

FrameRegistration ScanRegistration::addScan(const RegistrationInput& input, const RigidTransform& pose,
                                            FrameStatus status, const RigidTransform* motion) {
  FrameRegistration out;
  out.pose = pose;
  out.status = status;
  const bool timed = input.time && input.time->size() == input.points->size();
  Selection& s = map_.empty() ? first_ : segments_;
  const bool firstScan = map_.empty();
  // As registerScan would: all points when the large segments are too few.
  select(input, params_.pointSet == "all", s);
  if (params_.pointSet != "all" && s.objects.points.size() < params_.minPoints) select(input, true, s);
  // The first scan of a timed sequence waits for the second to tell its motion (unless it is given).
  const RigidTransform deskew = motion ? *motion : lastMotion_;
  const bool deskewNow = timed && (motion || !firstScan);
  fitSurfaces(s, deskewNow ? deskew : RigidTransform{}, input.interval);
  if (firstScan) {
    firstPose_ = pose;
    firstPending_ = timed && !motion;
  }
  out.deskewed = deskewNow;
  out.deskewMotion = deskewNow ? deskew : RigidTransform{};
  out.points = s.surfaces.size();
  map_.add(s.mapSurfaces, pose, &params_.surface);
  map_.removeFarFrom(pose.translation);
  accept(pose, pose, false);
  return out;
}

FrameRegistration ScanRegistration::skipScan(const RigidTransform& guess, const std::string& note) {
  FrameRegistration out;
  out.pose = guess;
  out.status = FrameStatus::Skipped;
  out.note = note;
  // The motion model carries on through the gap: the next guess is one more step of the same motion.
  if (frames_ > 0) lastPose_ = guess;
  return out;
}

void deskewPoints(const std::vector<Point3f>& points, const std::vector<double>& time,
                  const RigidTransform& motion, double interval, std::vector<Point3f>& out) {
  out.resize(points.size());
  if (time.size() != points.size() || !(interval > 0)) {
    std::copy(points.begin(), points.end(), out.begin());
    return;
  }
  // The motion at 4096 fractions of the interval: a point moves at most 1/8192 of a scan's motion too little
  // (0.1 mm of a 1 m step), at a fraction of the cost of an exponential per point.
  constexpr int kSteps = 4096;
  const Eigen::Matrix<double, 6, 1> twist = motion.log();
  std::vector<RigidTransform> table(kSteps + 1);
  for (int k = 0; k <= kSteps; ++k) table[std::size_t(k)] = RigidTransform::exp((double(k) / kSteps) * twist);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Point3f& p = points[i];
    if (!isValidPoint(p) || !std::isfinite(time[i])) {
      out[i] = p;
      continue;
    }
    const double fraction = std::clamp(time[i] / interval, -1.0, 2.0);
    const long k = std::lround(fraction * kSteps);
    const RigidTransform& t =
        k >= 0 && k <= kSteps ? table[std::size_t(k)] : RigidTransform::exp(fraction * twist);
    const Eigen::Vector3d q = t * Eigen::Vector3d(p.x, p.y, p.z);
    out[i] = {float(q.x()), float(q.y()), float(q.z())};
  }
}

}  // namespace sieve

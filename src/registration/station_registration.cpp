#include "station_registration.h"

#include <algorithm>
#include <numeric>

#include "../core/angles.h"

namespace sieve {

// One voxel size of the schedule: the stations' points thinned to it, with their surfaces, in a map whose
// cells hold the 2 x 2 x 2 search of twice the voxel.
struct StationRegistration::Stage {
  double voxel;
  SurfaceParams surface;
  LocalMap map;
  std::vector<SurfacePoint> source;
  Stage(double v, const SurfaceParams& base)
      : voxel(v), surface(base), map(LocalMapParams{4 * v, 64, 0.5 * v, 1e9}) {
    surface.radius = 2.5 * v;
  }
};

StationRegistration::StationRegistration(RegistrationParams params, std::vector<double> voxels)
    : params_(std::move(params)) {
  std::sort(voxels.begin(), voxels.end(), std::greater<double>());
  for (double v : voxels)
    if (v > 0) stages_.push_back(std::make_unique<Stage>(v, params_.surface));
}

StationRegistration::~StationRegistration() = default;
StationRegistration::StationRegistration(StationRegistration&&) noexcept = default;
StationRegistration& StationRegistration::operator=(StationRegistration&&) noexcept = default;

FrameRegistration StationRegistration::registerStation(const RegistrationInput& input,
                                                       const RigidTransform& given,
                                                       const FrameRegistration* recorded) {
  // The station's registration points, as a scan's: large segments and thinned ground (or all points).
  RegistrationParams selection = params_;
  selection.voxel = stages_.empty() ? params_.voxel : stages_.back()->voxel;
  selection.groundSpacing = params_.groundSpacing > 0 ? std::min(params_.groundSpacing, selection.voxel) : 0;
  const bool all = params_.pointSet == "all";
  selectRegistrationPoints(*input.points, *input.classification, *input.segment, *input.segments, selection,
                           all, selected_);
  FrameRegistration out;
  out.pose = given;
  out.status = FrameStatus::Ok;
  if (!all && selected_.size() < params_.minPoints) {
    out.note = "large segments: " + std::to_string(selected_.size()) + " points; all points used";
    out.status = FrameStatus::AllPoints;
    selectRegistrationPoints(*input.points, *input.classification, *input.segment, *input.segments, selection,
                             true, selected_);
  }
  // Each stage's source: the selection thinned to the stage's voxel, with surfaces at its scale.
  for (auto& stage : stages_) {
    thinToVoxels(*input.points, selected_, stage->voxel, thinned_);
    chosen_.resize(thinned_.size());
    for (std::size_t k = 0; k < thinned_.size(); ++k) chosen_[k] = (*input.points)[thinned_[k]];
    estimateSurfaces(chosen_, stage->surface, stage->source);
  }
  if (recorded) {
    out = *recorded;  // a resumed build: the stages' maps take the station where it was registered
  } else if (stations_ > 0) {
    RigidTransform pose = given;
    IcpResult last;
    std::string failure;
    for (auto& stage : stages_) {
      IcpParams icp = params_.icp;
      icp.maxDistance = 2 * stage->voxel;
      icp.kernelScale = stage->voxel;
      icp.planeEpsilon = params_.surface.planeEpsilon;
      last = alignToMap(stage->source, stage->map, pose, icp);
      out.iterations += last.iterations;
      if (last.correspondences < icp.minCorrespondences) {
        failure = std::to_string(last.correspondences) + " correspondences at the " +
                  std::to_string(stage->voxel) + " m stage (does it overlap the stations before?)";
        break;
      }
      pose = last.transform;
    }
    const RigidTransform correction = given.inverse() * pose;
    if (failure.empty() && (correction.distance() > params_.maxCorrection ||
                            correction.angleRad() * kRadToDeg > params_.maxCorrectionDeg)) {
      char text[120];
      std::snprintf(text, sizeof text, "a jump of %.2f m, %.2f deg from the given pose",
                    correction.distance(), correction.angleRad() * kRadToDeg);
      failure = text;
    }
    if (failure.empty()) {
      out.pose = pose;
    } else {
      out.status = FrameStatus::Prior;
      out.note += std::string(out.note.empty() ? "" : "; ") + failure;
    }
    out.residual = last.rmse;
  }
  out.points = stages_.empty() ? 0 : stages_.back()->source.size();
  for (auto& stage : stages_) stage->map.add(stage->source, out.pose, &stage->surface);
  ++stations_;
  return out;
}

}  // namespace sieve

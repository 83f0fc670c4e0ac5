// A sequence of scans registered one after another ([B] §2.3.2): each scan's large segments (and some of its
// ground) against a local map of the scans before it, from a constant-velocity guess, with the fallbacks that
// keep a failure visible: too few large-segment points or a failed alignment -> all points -> the guess.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "../core/parameters.h"
#include "../core/point_cloud.h"
#include "../core/rigid_transform.h"
#include "../core/segments.h"
#include "icp.h"
#include "local_map.h"
#include "surface_points.h"

namespace sieve {

struct RegistrationParams {
  // register: segments ([B]: the large segments and ground) | all. (sieve map's auto: segments for a
  // sequence, all for stations.)
  std::string pointSet = "segments";
  double largeSegmentExtent = 2.0;  // m, large-segment-extent: sqrt of a large segment's largest eigenvalue
  double groundSpacing = 0.5;       // m, register-ground-spacing: ground kept one point per cell (0: none)
  double voxel = 0.5;               // m, register-voxel: the registration points, one per voxel
  // m, normal-voxel: the surfaces of the registration points are fitted among the scan's chosen points
  // thinned to this (denser than register-voxel: more neighbours within normal-radius)
  double normalVoxel = 0.2;
  // m, ground-normal-radius: a ground point's surface is fitted among the ground points within this (one
  // scan samples far ground in rings metres apart: within a metre it sees a line)
  double groundNormalRadius = 3.0;
  double groundNormalVoxel = 0.5;  // m, ground-normal-voxel: ... thinned to this
  std::size_t minPoints = 200;     // min-registration-points: fewer large-segment points -> all points
  double initialThreshold = 2.0;   // m, initial-threshold: the guess's error assumed before any frame
  double minDistance = 0.3;        // m, icp-min-distance: correspondence distance at least
  double maxDistance = 3.0;        // m, icp-max-distance: ... and at most
  double maxCorrection = 2.0;      // m, max-correction: a result farther than this from the guess is a jump
  double maxCorrectionDeg = 10.0;  // deg, max-correction-deg: ... or turned more than this
  SurfaceParams surface;
  IcpParams icp;
  LocalMapParams localMap;
};

// The registration's parameters (core/parameters.h): the points chosen, ICP's residual, kernel and
// distances, the fallbacks, the local map and the surfaces; `sieve map` lists them under "Registration".
ParameterList registrationParameters(RegistrationParams& params);

// The points a scan is registered on. segments: every point of the large segments, thinned to one per
// register-voxel, and the ground thinned to one per register-ground-spacing; all: every object and ground
// point, one per register-voxel. Noise (class 7) and invalid points never.
void selectRegistrationPoints(const std::vector<Point3f>& points,
                              const std::vector<std::uint8_t>& classification,
                              const std::vector<std::uint32_t>& segment,
                              const std::vector<SegmentSummary>& segments, const RegistrationParams& params,
                              bool allPoints, std::vector<std::uint32_t>& selected);
// The same kept apart: object points thinned to objectVoxel, ground points to groundVoxel (0: none).
struct RegistrationIndices {
  std::vector<std::uint32_t> objects, ground;
};
void selectRegistrationPoints(const std::vector<Point3f>& points,
                              const std::vector<std::uint8_t>& classification,
                              const std::vector<std::uint32_t>& segment,
                              const std::vector<SegmentSummary>& segments, const RegistrationParams& params,
                              bool allPoints, double objectVoxel, double groundVoxel,
                              RegistrationIndices& out);

// How a scan's pose was found: registered (on its large segments, or on all its points where that is the
// point set), on all its points after the segments failed, the guess after both failed, or the scan was
// skipped (unusable: the motion carries on through the gap).
enum class FrameStatus { Ok, AllPoints, Prior, Skipped };
const char* frameStatusName(FrameStatus status);  // ok | all-points | prior | skipped

// One scan's registration (frames.csv's columns).
struct FrameRegistration {
  RigidTransform pose;  // sensor to map at the scan's reference time
  FrameStatus status = FrameStatus::Ok;
  std::size_t points = 0;  // registration points of the attempt that was kept
  int iterations = 0;      // ICP's, of that attempt
  double residual = 0;     // m, RMS of the last iteration's residuals
  std::string note;        // why a fallback was taken
  // The scan-to-scan motion its points were deskewed with (identity when not deskewed): the map merges the
  // scan's points deskewed the same way.
  RigidTransform deskewMotion;
  bool deskewed = false;
};

// The per-scan data registration reads: points in the sensor frame as measured, with their labels and, for
// deskewing, their times.
struct RegistrationInput {
  const std::vector<Point3f>* points = nullptr;
  const std::vector<std::uint8_t>* classification = nullptr;
  const std::vector<std::uint32_t>* segment = nullptr;
  const std::vector<SegmentSummary>* segments = nullptr;
  const std::vector<double>* time = nullptr;  // s since the scan's reference time; null: no deskewing
  double interval = 0.1;                      // s from this scan to the next (the motion's duration)
};

// The registration of a sequence, scan after scan (the file comment above; docs/mapping.md).
class ScanRegistration {
 public:
  explicit ScanRegistration(RegistrationParams params);

  // The guess for the next scan: the last pose moved by the last motion (constant velocity), or by
  // `priorMotion` when a trajectory gives it.
  RigidTransform predict(const RigidTransform* priorMotion) const;
  // The last accepted motion from one scan to the next (the deskew model).
  const RigidTransform& lastMotion() const { return lastMotion_; }
  std::size_t registered() const { return frames_; }

  // Registers a scan from `guess` and adds it to the local map. With times, its points are deskewed with the
  // guessed motion (`priorMotion`, else the last), registered, deskewed again with the motion just found and
  // the registration refined; the first scan, kept aside until then, is deskewed with the motion the second
  // one gives.
  FrameRegistration registerScan(const RegistrationInput& input, const RigidTransform& guess,
                                 const RigidTransform* priorMotion = nullptr);
  // A scan taken at `pose` without registering it (given poses; the first scan). `motion`: the motion to
  // deskew it with, when known.
  FrameRegistration addScan(const RegistrationInput& input, const RigidTransform& pose, FrameStatus status,
                            const RigidTransform* motion = nullptr);
  // The state registerScan left for a scan, rebuilt from its result (a resumed map build): the same points,
  // fitted with the same motion, enter the local map at the same pose; nothing is registered. Exact when the
  // scans before it were replayed or registered the same way.
  FrameRegistration replayScan(const RegistrationInput& input, const RigidTransform& guess,
                               const RigidTransform* priorMotion, const FrameRegistration& recorded);
  // A scan left out: its pose is the guess, nothing enters the map; the motion model carries on.
  FrameRegistration skipScan(const RigidTransform& guess, const std::string& note);

 private:
  // Points as measured, with their times.
  struct TimedPoints {
    std::vector<Point3f> points;
    std::vector<double> time;
  };
  // A scan's registration points (objects, ground), the denser samples their surfaces are fitted among, and
  // the deskewed surfaces (objects first).
  struct Selection {
    TimedPoints objects, ground, objectNeighbourhood, groundNeighbourhood;
    std::vector<SurfacePoint> surfaces;     // what is registered
    std::vector<SurfacePoint> mapSurfaces;  // what enters the local map: the denser samples
    bool timed = false;
    bool groundShared = false;  // the ground sample is the ground registered on (the same thinning)
  };
  struct Attempt {
    IcpResult icp;
    std::size_t points = 0;
    std::string failure;  // empty when accepted
  };
  void select(const RegistrationInput& input, bool allPoints, Selection& out);
  void fitSurfaces(Selection& selection, const RigidTransform& motion, double interval);
  void fitPoints(const std::vector<Point3f>& objects, const std::vector<Point3f>& objectSample,
                 const std::vector<Point3f>& ground, const std::vector<Point3f>& groundSample,
                 bool objectSurfaces, std::vector<SurfacePoint>& out);
  Attempt attempt(Selection& selection, const RigidTransform& guess);
  std::string check(const IcpResult& icp, const RigidTransform& guess) const;
  IcpParams icpParams() const;
  void accept(const RigidTransform& pose, const RigidTransform& guess, bool registeredNow);
  void enterLocalMap(const Selection& used, const FrameRegistration& result, const RigidTransform& guess);
  void rebuildWithFirstScan(const RigidTransform& motion, double interval);

  RegistrationParams params_;
  LocalMap map_;
  RigidTransform lastPose_, lastMotion_, firstPose_;
  std::size_t frames_ = 0;
  double deviationSquaredSum_ = 0;
  std::size_t deviations_ = 0;
  bool firstPending_ = false;  // the first scan waits in first_ for the motion that deskews it
  Selection first_, segments_, all_;
  RegistrationIndices indices_;
  std::vector<Point3f> deskewedObjects_, deskewedGround_, deskewedObjectSample_, deskewedGroundSample_;
  std::vector<SurfacePoint> groundSurfaces_;
};

// Moves each point from the sensor pose at its own time to the pose at the scan's reference time, under a
// constant motion `motion` over `interval` seconds (the scan-to-scan motion): point i at time t_i becomes
// exp(t_i / interval * log(motion)) * p_i. Points without a time stay.
void deskewPoints(const std::vector<Point3f>& points, const std::vector<double>& time,
                  const RigidTransform& motion, double interval, std::vector<Point3f>& out);

}  // namespace sieve

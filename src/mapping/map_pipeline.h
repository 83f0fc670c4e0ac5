// `sieve map` as a library call ([B] §2.3.2): scans from an io::ScanSource are segmented one by one (in
// parallel), registered in order on their large segments against a local map of the scans before, merged
// into one accumulated map, and the map's ground and objects re-extracted by [B] Algorithms 1-2.
// A sequence (a spinning sensor's drive) is registered scan to local map from a constant-velocity guess;
// terrestrial stations each to all stations before, from their given poses (coarse to fine).
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "../core/config.h"
#include "../core/parameters.h"
#include "../core/point_cloud.h"
#include "../core/rigid_transform.h"
#include "../eval/metrics.h"
#include "../ground/column_ground.h"
#include "../ground/scan_segmenter.h"
#include "../io/poses.h"
#include "../io/scan_source.h"
#include "../registration/scan_registration.h"
#include "accumulated_map.h"
#include "map_checkpoint.h"

namespace sieve {

// The merged map's column parameters: [B]'s, with partitions also joining along the terrain's slope across
// gaps (join-slope-radius 3 m; docs/mapping.md, re-extract) and segments of at least 30 points (a map holds
// many scans' returns of an object).
inline ColumnGroundParams defaultMapColumns() {
  ColumnGroundParams p;
  p.joinSlopeRadius = 3.0;
  p.minSegmentPoints = 30;
  return p;
}

struct MapParams {
  ScanSegmentationParams segmentation;  // per scan, as `sieve segment`
  RegistrationParams registration;
  // survey: sequence (scan after scan, constant velocity) | stations (each to all before, from its given
  // pose) | auto (stations for a terrestrial preset or PTX inputs)
  std::string survey = "auto";
  // deskew: auto (when the points carry times) | on (times from the azimuth where the points have none) | off
  std::string deskew = "auto";
  double scanRateHz = 10.0;  // Hz, scan-rate: scans per second where neither log times nor point times say
  AccumulatedMapParams accumulation;
  ColumnGroundParams mapColumns = defaultMapColumns();  // the map's ground and segments (map-res, ...)
  // scan-ground-vote (ours; 0 = off): a map segment whose points their scans called ground, at least this
  // fraction of them, is ground, and so is an unsegmented map point its scan called ground
  double scanGroundVote = 0.8;
  int threads = 2;  // threads: scans segmented at once
  // Station surveys: the stages of the coarse-to-fine registration, voxel (m) of each (the correspondence
  // distance is twice the voxel, the map's cell four times it).
  std::vector<double> stationVoxels{2.0, 0.8, 0.3, 0.1};
  // register: auto (segments for a sequence; all for stations, whose large segments in a park are mostly
  // canopies: measured in docs/mapping.md) | segments | all; overrides registration.pointSet unless auto.
  std::string pointSet = "auto";
};

// `sieve map`'s parameters (core/parameters.h): the survey, the per-scan segmentation (as `sieve segment`),
// the registration and the merged map's ground and segments, each under its --help heading. Not threads,
// which the command offers itself.
ParameterList mapParameters(MapParams& params);
// The parameters `sieve map` runs with under this preset and config file (either may be null): the defaults,
// then the preset's [map], [segment] and range-ground [ground] values, then the file's.
MapParams mapParamsFor(const SensorModel* preset, const ConfigFile* config = nullptr);

// Poses given with the scans (pose files: KITTI, TUM, 4 x 4): a motion prior, or the poses themselves.
struct PosePrior {
  io::PoseSequence poses;
  bool fixed = false;  // fixed-poses: merge with these poses, no registration
};

struct FrameRecord {
  std::string source, name;
  double time = NAN;  // s since the epoch of the scan's first point (logs), NaN when unknown
  std::size_t points = 0, mapPoints = 0;  // valid points read; of them offered to the map
  FrameRegistration registration;
  bool usedRangeGround = false;
};

// Optional truth for scoring the map where the scans come from the simulator: SemanticKITTI labels per scan
// (paired by scan name) and the true poses.
struct MapTruth {
  std::string labelsDir;   // NAME.label per scan
  io::PoseSequence poses;  // empty: no pose scores
};

struct MapTruthScores {
  bool ground = false, poses = false;
  std::size_t framesScored = 0;
  double meanFrameGroundF1 = 0;  // the per-scan segmentation's ground F1, mean over scans (exact protocol)
  eval::BinaryConfusion frameGround;  // summed over scans
  eval::BinaryConfusion mapGround;    // the map's re-extracted ground over its kept points' truth
  std::size_t movingPointsRead = 0,
              movingPointsKept = 0;  // returns of moving objects (SemanticKITTI 252-259)
  eval::PoseErrors poseErrors;
};

struct MapResult {
  std::vector<FrameRecord> frames;
  std::array<double, 3> origin{0, 0, 0};
  PointCloud map;  // x y z intensity classification segment, extras frame, point
  ColumnGroundResult mapSegments;
  std::string survey;    // sequence | stations
  std::string pointSet;  // what was registered on: segments | all
  std::string sensor;    // preset name, empty when none
  bool deskewed = false;
  std::size_t pointsRead = 0, pointsOffered = 0;
  std::size_t sharpnessCells = 0;  // occupied 10 cm cells of the map
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> stageSeconds;
  std::optional<MapTruthScores> truth;
  // With truth labels: each map segment's majority true class (segment set names, empty for none), the
  // labelled segment set segments/truth.csv lists for leave-one-out and template building.
  std::vector<std::string> segmentTruthClasses;
  std::vector<VariableLengthRecord> crs;  // the first input's coordinate reference records (LAS)
  std::size_t framesReplayed = 0;         // scans taken from a checkpoint (resumed builds; in no file)
};

using MapProgress = std::function<void(std::size_t framesDone)>;

// Throws UsageError for contradictory parameters and InputError when no scan can be used. Per-scan problems
// (an empty or duplicated scan, one out of time order, one that cannot be read) skip that scan, warned and
// counted.
// checkpoint: where each scan's record goes as it is registered, and whether to replay the records of a run
// that was killed (map_checkpoint.h); the result is byte-identical either way.
// The preset a sequence or a survey fits, as `sieve map` finds it without --sensor: the one the first scan
// that can be read and holds points fits (range/scan_structure.h detectSensorPreset); an unreadable scan is
// passed over, as the map build skips it. None when that scan fits no preset. Apply it with mapParamsFor.
std::optional<SensorModel> detectSensorOfScans(const std::vector<std::string>& files,
                                               const io::ReadOptions& read);

MapResult buildMap(io::ScanSource& source, const MapParams& params, const std::optional<SensorModel>& sensor,
                   const std::optional<PosePrior>& prior, const std::optional<MapTruth>& truth,
                   const MapProgress& progress = {}, const MapCheckpointOptions& checkpoint = {});

}  // namespace sieve

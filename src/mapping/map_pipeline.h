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

// Everything `sieve map` runs with (mapParamsFor configures it from a preset and a config file).
struct MapParams {
  ScanSegmentationParams segmentation;  // per scan, as `sieve segment`
  RegistrationParams registration;      // scan to map ICP on the scans' segments (registration/icp.h)
  // survey: sequence (scan after scan, constant velocity) | stations (each to all before, from its given
  // pose) | auto (stations for a terrestrial preset or PTX inputs)
  std::string survey = "auto";
  // deskew: auto (when the points carry times) | on (times from the azimuth where the points have none) | off
  std::string deskew = "auto";
  double scanRateHz = 10.0;  // Hz, scan-rate: scans per second where neither log times nor point times say
  AccumulatedMapParams accumulation;                    // the merged voxel map (accumulated_map.h)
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

// One scan of the map as it was read and registered (a line of frames.csv).
struct FrameRecord {
  std::string source,
      name;           // the file it came from; its name in the map's files (the file's stem, or NNNNNN)
  double time = NAN;  // s since the epoch of the scan's first point (logs), NaN when unknown
  std::size_t points = 0, mapPoints = 0;  // valid points read; of them offered to the map
  FrameRegistration registration;         // its pose and how the registration went
  bool usedRangeGround = false;           // its ground came from the range image (else the voxel columns)
};

// Optional truth for scoring the map where the scans come from the simulator: SemanticKITTI labels per scan
// (paired by scan name) and the true poses.
struct MapTruth {
  std::string labelsDir;   // NAME.label per scan
  io::PoseSequence poses;  // empty: no pose scores
};

// The map scored against MapTruth (summary.json's "truth").
struct MapTruthScores {
  bool ground = false, poses = false;  // which truths were given: labels, poses
  std::size_t framesScored = 0;        // scans with a label file
  double meanFrameGroundF1 = 0;  // the per-scan segmentation's ground F1, mean over scans (exact protocol)
  eval::BinaryConfusion frameGround;  // summed over scans
  eval::BinaryConfusion mapGround;    // the map's re-extracted ground over its kept points' truth
  std::size_t movingPointsRead = 0,
              movingPointsKept = 0;  // returns of moving objects (SemanticKITTI 252-259)
  eval::PoseErrors poseErrors;       // the registered poses against the true ones (ATE, RPE)
};

// A built map: what map_folder.h writes as the map folder.
struct MapResult {
  std::vector<FrameRecord> frames;  // the scans used, in map order
  std::array<double, 3> origin{0, 0,
                               0};  // m: the first scan's origin, which the map's points are relative to
  PointCloud map;                   // x y z intensity classification segment, extras frame, point
  ColumnGroundResult mapSegments;   // the map's re-extracted ground and segments (per point and per segment)
  std::string survey;               // sequence | stations
  std::string pointSet;             // what was registered on: segments | all
  std::string sensor;               // preset name, empty when none
  bool deskewed = false;            // the scans' motion was undone within each scan
  std::size_t pointsRead = 0, pointsOffered = 0;  // valid points of all scans; of them offered to the map
  std::size_t sharpnessCells = 0;                 // occupied 10 cm cells of the map
  std::vector<std::string> warnings;              // scans skipped and why, one line each
  std::vector<std::pair<std::string, double>> stageSeconds;  // s per stage (timings.json)
  std::optional<MapTruthScores> truth;                       // with MapTruth given
  // With truth labels: each map segment's majority true class (segment set names, empty for none), the
  // labelled segment set segments/truth.csv lists for leave-one-out and template building.
  std::vector<std::string> segmentTruthClasses;
  std::vector<VariableLengthRecord> crs;  // the first input's coordinate reference records (LAS)
  std::size_t framesReplayed = 0;         // scans taken from a checkpoint (resumed builds; in no file)
};

// Called after each scan is registered, with the scans done so far.
using MapProgress = std::function<void(std::size_t framesDone)>;

// The preset a sequence or a survey fits, as `sieve map` finds it without --sensor: the one the first scan
// that can be read and holds points fits (range/scan_structure.h detectSensorPreset); an unreadable scan is
// passed over, as the map build skips it. None when that scan fits no preset. Apply it with mapParamsFor.
std::optional<SensorModel> detectSensorOfScans(const std::vector<std::string>& files,
                                               const io::ReadOptions& read);

// Reads, segments and registers the source's scans, merges them into one voxel map and re-extracts its ground
// and segments (docs/mapping.md). Throws UsageError for contradictory parameters and InputError when no scan
// can be used. Per-scan problems (an empty or duplicated scan, one out of time order, one that cannot be
// read) skip that scan, warned and counted. checkpoint: where each scan's record goes as it is registered,
// and whether to replay the records of a run that was killed (map_checkpoint.h); the result is byte-identical
// either way.
MapResult buildMap(io::ScanSource& source, const MapParams& params, const std::optional<SensorModel>& sensor,
                   const std::optional<PosePrior>& prior, const std::optional<MapTruth>& truth,
                   const MapProgress& progress = {}, const MapCheckpointOptions& checkpoint = {});

}  // namespace sieve

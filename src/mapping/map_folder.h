// The map folder (docs/map_folder.md): what `sieve map` writes and classification, export and report read.
// Written as MAPDIR.partial/ and renamed into place when complete, so a folder named MAPDIR is always whole.
//   poses.txt     KITTI, one line per scan (sensor to map; a skipped scan keeps its guess)
//   frames.csv    one row per scan: source, time, points, registration points, iterations, residual, status
//   map.ply       every kept map point: x y z intensity classification segment frame point (origin comment)
//   segments.csv  one row per map segment (class empty until classified), segments/ the segment set
//   crs.wkt       the input's coordinate reference (OGC WKT), when it carried one
//   summary.json  inputs, origin, parameters, counts, warnings, sharpness (deterministic)
//   timings.json  seconds per stage: the only file that differs between identical runs
// While it is built, MAPDIR.partial/checkpoint holds one record per scan registered (map_checkpoint.h).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "../io/poses.h"
#include "map_pipeline.h"

namespace sieve {

// What the summary records besides the result.
struct MapRunInfo {
  std::vector<std::string> inputs;
  std::size_t skippedFiles = 0;  // files of input folders that are not scans
  std::string initialPoses, fixedPoses, truth;
};

// The parameters that decide the map, as JSON (their config keys), for summary.json.
std::string mapParamsJson(const MapParams& params);

// Where `sieve map` keeps its checkpoint while it builds `dir`: MAPDIR.partial/checkpoint (removed when the
// folder is complete).
constexpr const char* kCheckpointFolder = "checkpoint";
std::string mapCheckpointFolder(const std::string& dir);
// The checkpoint options for building `dir`. Without resume, a stale MAPDIR.partial/ goes (warned about when
// it held a checkpoint), so that a failed run leaves nothing behind.
MapCheckpointOptions mapCheckpointFor(const std::string& dir, bool resume, const std::string& runKey);

// Throws UsageError when `dir` exists and is not a map folder (nothing of the user's is replaced), InputError
// when it cannot be written. Call before the work starts so that a bad output path fails fast.
void checkMapFolderTarget(const std::string& dir);
// beforeCommit: called with the complete folder's temporary path before it is renamed into place (sieve map
// classifies the segments there, so that the folder appears only once they carry their classes).
void writeMapFolder(const std::string& dir, const MapResult& result, const MapParams& params,
                    const MapRunInfo& info, const std::function<void(const std::string&)>& beforeCommit = {});

// A map folder as read back (readMapFolder): what export, plan and classify take.
struct MapFolder {
  std::string path;                     // the folder
  io::PoseSequence poses;               // poses.txt, one per frame
  std::vector<std::string> frameNames;  // frames.csv's name column, by frame
  PointCloud map;                       // map.ply
  std::string summaryJson;              // summary.json's text
};
// Reads poses.txt, frames.csv, map.ply and summary.json; throws InputError naming the folder and what is
// missing or malformed.
MapFolder readMapFolder(const std::string& dir);
bool isMapFolder(const std::string& dir);

}  // namespace sieve

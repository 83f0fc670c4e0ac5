#include "map_folder.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "../core/angles.h"
#include "../core/atomic_file.h"
#include "../core/csv.h"
#include "../core/errors.h"
#include "../core/log.h"
#include "../core/partial_folder.h"
#include "../core/timing.h"
#include "../io/cloud_io.h"
#include "../io/segment_set.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

std::string jsonString(const std::string& s) {
  return "\"" + jsonEscape(s) + "\"";
}

std::string framesCsv(const MapResult& r) {
  std::string csv =
      "frame,source,name,time,points,map_points,registration_points,iterations,residual,status,note\n";
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    const FrameRecord& f = r.frames[k];
    const FrameRegistration& g = f.registration;
    csv += std::to_string(k) + "," + csvField(f.source) + "," + csvField(f.name) + "," +
           (std::isfinite(f.time) ? fixed(f.time, 6) : std::string()) + "," + std::to_string(f.points) + "," +
           std::to_string(f.mapPoints) + "," + std::to_string(g.points) + "," + std::to_string(g.iterations) +
           "," + fixed(g.residual, 4) + "," + frameStatusName(g.status) + "," + csvField(g.note) + "\n";
  }
  return csv;
}

std::size_t countStatus(const MapResult& r, FrameStatus status) {
  std::size_t n = 0;
  for (const auto& f : r.frames) n += f.registration.status == status ? 1 : 0;
  return n;
}

std::string confusionJson(const eval::BinaryConfusion& c) {
  return "{\"precision\": " + fixed(c.precision(), 6) + ", \"recall\": " + fixed(c.recall(), 6) +
         ", \"f1\": " + fixed(c.f1(), 6) + ", \"scored_points\": " + std::to_string(c.scored()) + "}";
}

std::string truthJson(const MapTruthScores& t) {
  std::string json = "{";
  if (t.ground) {
    json += "\"ground_protocol\": \"exact\", \"frames_scored\": " + std::to_string(t.framesScored) +
            ", \"mean_frame_ground_f1\": " + fixed(t.meanFrameGroundF1, 6) +
            ", \"frame_ground\": " + confusionJson(t.frameGround) +
            ", \"map_ground\": " + confusionJson(t.mapGround) +
            ", \"moving_points_read\": " + std::to_string(t.movingPointsRead) +
            ", \"moving_points_kept\": " + std::to_string(t.movingPointsKept);
  }
  if (t.poses) {
    const auto& e = t.poseErrors;
    json += std::string(t.ground ? ", " : "") + "\"poses\": {\"frames\": " + std::to_string(e.frames) +
            ", \"path_length_m\": " + fixed(e.pathLength, 4) + ", \"ate_rmse_m\": " + fixed(e.ateRmse, 6) +
            ", \"ate_max_m\": " + fixed(e.ateMax, 6) + ", \"relative\": [";
    for (std::size_t k = 0; k < e.relative.size(); ++k) {
      const auto& r = e.relative[k];
      json += std::string(k ? ", " : "") + "{\"length_m\": " + fixed(r.segmentLength, 1) +
              ", \"pairs\": " + std::to_string(r.pairs) +
              ", \"translation_percent\": " + fixed(r.translationPercent, 6) +
              ", \"rotation_deg_per_m\": " + fixed(r.rotationDegPerMeter, 8) + "}";
    }
    json += "]}";
  }
  return json + "}";
}

std::string summaryJson(const MapResult& r, const MapParams& params, const MapRunInfo& info) {
  std::string json = "{\n  \"inputs\": [";
  for (std::size_t k = 0; k < info.inputs.size(); ++k) json += (k ? ", " : "") + jsonString(info.inputs[k]);
  json += "],\n  \"initial_poses\": " + jsonString(info.initialPoses) +
          ",\n  \"fixed_poses\": " + jsonString(info.fixedPoses) +
          ",\n  \"survey\": " + jsonString(r.survey) + ",\n  \"registered_on\": " + jsonString(r.pointSet) +
          ",\n  \"sensor\": " + jsonString(r.sensor) +
          ",\n  \"deskewed\": " + (r.deskewed ? "true" : "false") + ",\n  \"origin\": [" +
          fixed(r.origin[0], 3) + ", " + fixed(r.origin[1], 3) + ", " + fixed(r.origin[2], 3) + "]" +
          ",\n  \"parameters\": " + mapParamsJson(params);
  const auto& s = r.mapSegments.stats;
  std::size_t noise = 0, ground = 0;
  for (std::uint8_t c : r.map.classification) noise += c == 7, ground += c == 2;
  json += ",\n  \"counts\": {\"frames\": " + std::to_string(r.frames.size()) +
          ", \"frames_ok\": " + std::to_string(countStatus(r, FrameStatus::Ok)) +
          ", \"frames_all_points\": " + std::to_string(countStatus(r, FrameStatus::AllPoints)) +
          ", \"frames_prior\": " + std::to_string(countStatus(r, FrameStatus::Prior)) +
          ", \"frames_skipped\": " + std::to_string(countStatus(r, FrameStatus::Skipped)) +
          ", \"files_not_scans\": " + std::to_string(info.skippedFiles) +
          ", \"points_read\": " + std::to_string(r.pointsRead) +
          ", \"points_merged\": " + std::to_string(r.pointsOffered) +
          ", \"map_points\": " + std::to_string(r.map.size()) +
          ", \"map_ground_points\": " + std::to_string(ground) +
          ", \"map_noise_points\": " + std::to_string(noise) +
          ", \"map_segments\": " + std::to_string(s.segments) +
          ", \"map_voxels\": " + std::to_string(s.voxels) +
          ", \"map_columns\": " + std::to_string(s.columns) + "}";
  json +=
      ",\n  \"sharpness\": {\"cell_m\": 0.1, \"occupied_cells\": " + std::to_string(r.sharpnessCells) + "}";
  std::vector<std::string> warnings = r.warnings;
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    const auto& f = r.frames[k];
    if (f.registration.status != FrameStatus::Ok)
      warnings.push_back("frame " + std::to_string(k) + " (" + f.name +
                         "): " + frameStatusName(f.registration.status) + ": " + f.registration.note);
  }
  json += ",\n  \"warnings\": [";
  for (std::size_t k = 0; k < warnings.size(); ++k)
    json += (k ? ",\n    " : "\n    ") + jsonString(warnings[k]);
  json += warnings.empty() ? "]" : "\n  ]";
  if (r.truth) json += ",\n  \"truth\": " + truthJson(*r.truth);
  return json + "\n}\n";
}

std::string timingsJson(const MapResult& r, const MapParams& params) {
  std::string json = "{\"threads\": " + std::to_string(params.threads) + ", \"stages_s\": {";
  for (std::size_t k = 0; k < r.stageSeconds.size(); ++k)
    json += (k ? ", " : "") + jsonString(r.stageSeconds[k].first) + ": " + fixed(r.stageSeconds[k].second, 6);
  return json + "}}\n";
}

// LAS keeps an OGC WKT coordinate reference in the LASF_Projection record 2112.
std::string wktOf(const std::vector<VariableLengthRecord>& vlrs) {
  for (const auto& v : vlrs)
    if (v.userId == "LASF_Projection" && v.recordId == 2112) {
      std::string text(v.data.begin(), v.data.end());
      while (!text.empty() && text.back() == '\0') text.pop_back();
      return text;
    }
  return "";
}

// The name column of frames.csv (the third: frame,source,name,...), fields quoted as csvField writes them.
std::vector<std::string> frameNamesOf(const std::string& path) {
  const std::string text = readWholeFile(path);
  std::vector<std::string> names;
  std::size_t pos = text.find('\n');
  if (pos == std::string::npos || text.compare(0, 18, "frame,source,name,") != 0)
    throw InputError(path, "not a map folder's frames.csv (header frame,source,name,...)");
  ++pos;
  while (pos < text.size()) {
    const std::vector<std::string> fields = readCsvRecord(text, pos);
    if (fields.size() < 3)
      throw InputError(path, "row " + std::to_string(names.size() + 1) + " has too few fields");
    if (fields[0] != std::to_string(names.size()))
      throw InputError(path, "row " + std::to_string(names.size() + 1) + " is frame '" + fields[0] + "'");
    names.push_back(fields[2]);
  }
  return names;
}

}  // namespace

std::string mapParamsJson(const MapParams& p) {
  const auto& g = p.registration;
  const auto& c = p.mapColumns;
  std::string json = "{\"survey\": " + jsonString(p.survey) + ", \"deskew\": " + jsonString(p.deskew) +
                     ", \"scan-rate\": " + fixed(p.scanRateHz, 3) +
                     ", \"ground-method\": " + jsonString(p.segmentation.groundMethod) +
                     ", \"register\": " + jsonString(p.pointSet) +
                     ", \"large-segment-extent\": " + fixed(g.largeSegmentExtent, 3) +
                     ", \"register-ground-spacing\": " + fixed(g.groundSpacing, 3) +
                     ", \"register-voxel\": " + fixed(g.voxel, 3) +
                     ", \"min-registration-points\": " + std::to_string(g.minPoints) +
                     ", \"icp-metric\": " + jsonString(icpMetricName(g.icp.metric)) +
                     ", \"icp-kernel\": " + jsonString(robustKernelName(g.icp.kernel)) +
                     ", \"icp-max-iterations\": " + std::to_string(g.icp.maxIterations) +
                     ", \"icp-convergence\": " + fixed(g.icp.convergence, 8) +
                     ", \"initial-threshold\": " + fixed(g.initialThreshold, 3) +
                     ", \"icp-min-distance\": " + fixed(g.minDistance, 3) +
                     ", \"icp-max-distance\": " + fixed(g.maxDistance, 3) +
                     ", \"max-correction\": " + fixed(g.maxCorrection, 3) +
                     ", \"max-correction-deg\": " + fixed(g.maxCorrectionDeg, 3) +
                     ", \"local-map-voxel\": " + fixed(g.localMap.voxel, 3) +
                     ", \"local-map-points-per-voxel\": " + std::to_string(g.localMap.pointsPerVoxel) +
                     ", \"local-map-radius\": " + fixed(g.localMap.radius, 3) +
                     ", \"surface-neighbours\": " + std::to_string(g.surface.neighbours) +
                     ", \"map-point-spacing\": " + fixed(p.accumulation.pointSpacing, 4) +
                     ", \"map-res\": " + fixed(c.resolution, 4) +
                     ", \"map-sd-threshold\": " + fixed(c.sdThreshold, 4) +
                     ", \"map-height-threshold\": " + fixed(c.heightThreshold, 4) +
                     ", \"map-ground-band\": " + fixed(c.groundBand, 4) +
                     ", \"map-link-radius\": " + std::to_string(c.linkRadius) +
                     ", \"map-min-segment-points\": " + std::to_string(c.minSegmentPoints) +
                     ", \"map-join-slope-radius\": " + fixed(c.joinSlopeRadius, 3) +
                     ", \"scan-ground-vote\": " + fixed(p.scanGroundVote, 3) + ", \"station-voxels\": [";
  for (std::size_t k = 0; k < p.stationVoxels.size(); ++k)
    json += (k ? ", " : "") + fixed(p.stationVoxels[k], 3);
  return json + "]}";
}

bool isMapFolder(const std::string& dir) {
  std::error_code ec;
  return fs::is_directory(dir, ec) && fs::exists(fs::path(dir) / "summary.json", ec) &&
         fs::exists(fs::path(dir) / "poses.txt", ec);
}

std::string mapCheckpointFolder(const std::string& dir) {
  return (fs::path(partialFolderPath(dir)) / kCheckpointFolder).string();
}

MapCheckpointOptions mapCheckpointFor(const std::string& dir, bool resume, const std::string& runKey) {
  MapCheckpointOptions options;
  options.folder = mapCheckpointFolder(dir);
  options.resume = resume;
  options.runKey = runKey;
  std::error_code ec;
  if (resume) {
    if (!fs::exists(options.folder, ec))
      logInfo(dir + ": no checkpoint to resume from: starting at the first scan");
    return options;
  }
  if (fs::exists(options.folder, ec))
    logWarning(partialFolderPath(dir) +
               ": the checkpoint of an interrupted run is discarded (--resume goes on "
               "from it)");
  fs::remove_all(partialFolderPath(dir), ec);
  return options;
}

void checkMapFolderTarget(const std::string& dir) {
  std::error_code ec;
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw UsageError(dir + ": exists and is not a folder; give a new map folder");
  if (!isMapFolder(dir) && !fs::is_empty(dir, ec))
    throw UsageError(dir +
                     ": exists and is not a map folder (no summary.json); give a new or an empty folder");
}

void writeMapFolder(const std::string& dir, const MapResult& r, const MapParams& params,
                    const MapRunInfo& info, const std::function<void(const std::string&)>& beforeCommit) {
  checkMapFolderTarget(dir);
  PartialFolder folder(dir, kCheckpointFolder);  // the checkpoint stays until the folder is complete
  const fs::path partial(folder.path());
  io::PoseSequence poses;
  for (const auto& f : r.frames) poses.poses.push_back(f.registration.pose.matrix());
  io::writePoses((partial / "poses.txt").string(), poses, io::PoseFormat::Kitti);
  writeWholeFile((partial / "frames.csv").string(), framesCsv(r));
  io::writeCloud(r.map, (partial / "map.ply").string());
  const std::vector<std::string> classes(r.mapSegments.segments.size());
  writeWholeFile((partial / "segments.csv").string(), io::segmentTableCsv(r.mapSegments.segments, &classes));
  io::writeSegmentSet((partial / "segments").string(), r.map, r.mapSegments.segment, r.mapSegments.segments,
                      {});
  if (!r.segmentTruthClasses.empty())
    writeWholeFile((partial / "segments" / "truth.csv").string(),
                   io::segmentLabelsCsv(r.mapSegments.segments, r.segmentTruthClasses, r.map.origin[2]));
  const std::string wkt = wktOf(r.crs);
  if (!wkt.empty()) writeWholeFile((partial / "crs.wkt").string(), wkt + "\n");
  writeWholeFile((partial / "summary.json").string(), summaryJson(r, params, info));
  writeWholeFile((partial / "timings.json").string(), timingsJson(r, params));
  if (beforeCommit) beforeCommit(folder.path());
  std::error_code ec;
  fs::remove_all(partial / kCheckpointFolder, ec);
  folder.commit();  // the finished folder takes the place of an older map folder
}

MapFolder readMapFolder(const std::string& dir) {
  if (!isMapFolder(dir)) throw InputError(dir, "not a map folder (expected poses.txt and summary.json)");
  MapFolder folder;
  folder.path = dir;
  folder.poses = io::readPoses((fs::path(dir) / "poses.txt").string());
  folder.frameNames = frameNamesOf((fs::path(dir) / "frames.csv").string());
  folder.map = io::readCloud((fs::path(dir) / "map.ply").string());
  folder.summaryJson = readWholeFile((fs::path(dir) / "summary.json").string());
  return folder;
}

}  // namespace sieve

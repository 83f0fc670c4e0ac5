// sieve map INPUT... -o MAPDIR: segment every scan, register the sequence (or the stations) on the large
// segments, merge into one map and re-extract its ground and objects ([B] §2.3.2; src/mapping). Parsing only.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <optional>
#include <sstream>
#include <thread>

#include "classify/batch_classification.h"
#include "cli.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/partial_folder.h"
#include "io/poses.h"
#include "io/scan_source.h"
#include "mapping/map_folder.h"
#include "mapping/map_pipeline.h"

namespace sieve::cli {

namespace {

namespace fs = std::filesystem;

struct MapOptions {
  std::vector<std::string> inputs;
  std::string output, initialPoses, fixedPoses, truth;
  io::ReadOptions read;
  MapParams params;
  int threads = 0;  // 0: every core
  bool noClassify = false, resume = false;
  std::string templates, classifyMethod = "icp";
  ClassifyParams classify;
};

// --truth: a simulator folder (labels/ and poses.txt) or a folder of .label files.
std::optional<MapTruth> loadTruth(const std::string& dir) {
  if (dir.empty()) return std::nullopt;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, "--truth needs a folder (a simulator output or labels)");
  MapTruth truth;
  truth.labelsDir =
      fs::is_directory(fs::path(dir) / "labels", ec) ? (fs::path(dir) / "labels").string() : dir;
  const fs::path poses = fs::path(dir) / "poses.txt";
  if (fs::exists(poses, ec)) truth.poses = io::readPoses(poses.string());
  return truth;
}

// What decides the map besides MapParams: every option's value (as a config file would hold it) but those
// that do not change it, and the files, in order.
std::string runKey(const CLI::App& command, const std::vector<std::string>& files) {
  std::string key;
  std::istringstream options(command.config_to_str(true, false));
  for (std::string line; std::getline(options, line);)
    if (line.rfind("resume=", 0) != 0 && line.rfind("threads=", 0) != 0 && line.rfind("output=", 0) != 0)
      key += line + "\n";
  for (const auto& file : files) key += "file " + file + "\n";
  return key;
}

void addMapOptions(CLI::App& app, MapOptions& o) {
  app.option_defaults()->group("Input and output");
  app.add_option("input", o.inputs, "A .pcap log, a folder of scans, a .lst list of scans, or station files")
      ->required();
  app.add_option("-o,--output", o.output, "The map folder to write (docs/map_folder.md)")->required();
  app.add_option("--initial-poses", o.initialPoses,
                 "Pose file (KITTI, TUM or 4x4): the motion prior of a sequence, the given pose of each "
                 "station");
  app.add_option("--fixed-poses", o.fixedPoses, "Pose file: merge with these poses, no registration");
  app.add_option("--truth", o.truth,
                 "Simulator folder (labels/, poses.txt) or labels: scores the map in summary.json");
  app.add_flag("--resume", o.resume,
               "Go on from the checkpoint a killed run left in MAPDIR.partial/ (same inputs and "
               "options; the map "
               "comes out byte-identical)");
  app.add_option("--threads", o.threads, "Scans segmented at once (0: every core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  addParameters(app, mapParameters(o.params));
  app.option_defaults()->group("Classification of the map's segments (as sieve classify)");
  app.add_flag("--no-classify", o.noClassify, "Leave the segments unclassified");
  app.add_option("--classify-method", o.classifyMethod, "icp (template ICP), spin or pca")
      ->check(CLI::IsMember({"icp", "spin", "pca"}))
      ->capture_default_str();
  app.add_option("--templates", o.templates, "Template library (default: the shipped templates/default)");
  addClassifyOptions(app, o.classify);
  app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
  addReadOptions(app, o.read);
}

std::optional<PosePrior> loadPosePrior(const MapOptions& o) {
  if (o.initialPoses.empty() && o.fixedPoses.empty()) return std::nullopt;
  PosePrior prior;
  prior.fixed = !o.fixedPoses.empty();
  prior.poses = io::readPoses(prior.fixed ? o.fixedPoses : o.initialPoses);
  return prior;
}

void logMapSummary(const std::string& output, const MapResult& result, const std::string& classes) {
  std::size_t bad = 0;
  for (const auto& f : result.frames) bad += f.registration.status != FrameStatus::Ok;
  logInfo(output + ": " + std::to_string(result.frames.size()) + " scans (" + std::to_string(bad) +
          " not registered as asked), " + std::to_string(result.map.size()) + " map points, " +
          std::to_string(result.mapSegments.stats.segments) + " segments" +
          (classes.empty() ? std::string() : " (" + classes + ")"));
}

int runMap(MapOptions& o, CLI::App& command, Context& context) {
  checkMapFolderTarget(o.output);
  if (!o.initialPoses.empty() && !o.fixedPoses.empty())
    throw UsageError("give --initial-poses or --fixed-poses, not both");
  applySensorToRead(context, o.read);
  MapRunInfo info;
  info.inputs = o.inputs;
  info.initialPoses = o.initialPoses;
  info.fixedPoses = o.fixedPoses;
  info.truth = o.truth;
  const auto files = expandInputs(o.inputs, &info.skippedFiles);
  const std::optional<PosePrior> prior = loadPosePrior(o);
  const std::optional<MapTruth> truth = loadTruth(o.truth);
  // Without --sensor, the preset the first scan fits brings its [map] and [segment] values, as --sensor would
  // (the command line and a config file still win).
  std::optional<SensorModel> sensor = context.sensor;
  if (!sensor) {
    sensor = detectSensorOfScans(files, o.read);
    if (sensor) applyPresetTable(command, "map", *sensor);
  }
  o.params.threads = o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  io::ScanSource source(files, o.read);
  const MapCheckpointOptions checkpoint = mapCheckpointFor(o.output, o.resume, runKey(command, files));
  exitOnInterrupt(o.output + ": interrupted; the scans registered so far are kept in " +
                  partialFolderPath(o.output) + "/: run the same command with --resume to go on");
  Progress progress("map", knownScanCount(files));
  MapResult result = buildMap(
      source, o.params, sensor, prior, truth, [&](std::size_t done) { progress.update(done); }, checkpoint);
  progress.finish();
  std::string classes;
  {
    ScopedStage stage(context.timing, "write");
    writeMapFolder(o.output, result, o.params, info, [&](const std::string& folder) {
      if (o.noClassify) return;
      ScopedStage classifyStage(context.timing, "classify");
      o.classify.threads = o.params.threads;
      classes = classifyMapFolder(folder, o.templates, classifyMethodFromName(o.classifyMethod), o.classify);
    });
  }
  for (const auto& [name, seconds] : result.stageSeconds)
    if (name != "total") context.timing.addStage(name, seconds);
  context.timing.points = result.pointsRead;
  logMapSummary(o.output, result, classes);
  return 0;
}

}  // namespace

CommandSpec mapCommand() {
  return {
      "map",
      "Register a sequence of scans (a log, a folder, a .lst list) or terrestrial stations into one map of "
      "ground and numbered objects ([B] §2.3.2)",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<MapOptions>();
        addMapOptions(app, *o);
        CLI::App* command = &app;
        return [o, command](Context& context) { return runMap(*o, *command, context); };
      }};
}

}  // namespace sieve::cli

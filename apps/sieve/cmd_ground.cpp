// sieve ground IN -o OUT.ply: ground, noise and range-image segments per point (docs/ground.md; README
// "Formats").
#include <CLI/CLI.hpp>
#include <chrono>
#include <optional>

#include "cli.h"
#include "core/classes.h"
#include "core/errors.h"
#include "core/log.h"
#include "ground/elevation_maps.h"
#include "ground/range_ground.h"
#include "ground/scan_segmenter.h"
#include "io/scan_source.h"

namespace sieve::cli {

namespace {

struct GroundOptions {
  std::string input, output, method = "range";
  io::ReadOptions read;
  RangeGroundParams params;
  ColumnGroundParams column;
  double minMaxThreshold = 0.3;
};

// The options, grouped in the order a newcomer needs them: what goes in and out and which method, then each
// method's tuning knobs under its heading (docs/ground.md gives the tuning order).
void addGroundOptions(CLI::App& app, GroundOptions& o) {
  app.option_defaults()->group("Input and output");
  app.add_option("input", o.input, "Scan file or folder of scans")->required();
  app.add_option("-o,--output", o.output,
                 "Output .ply (a folder of one .ply per scan for a folder or a .pcap log)")
      ->required();
  app.add_option("--method", o.method,
                 "range (the range image: gradients, region growing, break points, mean height; "
                 "spinning sensors), naive (the range image's plain baseline), column (voxel columns: "
                 "any cloud; the tls and als presets take it), mean-map or minmax-map (2.5D "
                 "elevation maps, for comparison)")
      ->check(CLI::IsMember({"range", "naive", "column", "mean-map", "minmax-map"}))
      ->capture_default_str();
  app.option_defaults()->group("Range-image ground ([A]; --method range, naive)");
  addParameters(app, rangeGroundParameters(o.params));
  app.option_defaults()->group("Range-image segments (depth_clustering)");
  addParameters(app, rangeSegmentParameters(o.params));
  app.option_defaults()->group("Voxel columns ([B] Algorithm 1; --method column) and elevation maps");
  addParameters(app, columnGroundParameters(o.column, false));
  app.add_option("--minmax-threshold", o.minMaxThreshold,
                 "m: minmax-map cells with a larger height range are occupied")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
  addReadOptions(app, o.read);
}

// What a run keeps from scan to scan: the range ground's buffers, the preset detected at the first scan.
struct GroundRun {
  explicit GroundRun(const RangeGroundParams& params) : segmenter(params) {}
  RangeGroundSegmenter segmenter;
  std::optional<SensorModel> detected;
  ColumnGroundResult columnResult;
  ScanOrganisation organisation;  // reused frame after frame
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
};

// The 2.5D elevation maps' ground, with no 3D segments ([B] Table 1).
void groundByMap(const GroundOptions& o, const PointCloud& cloud, GroundRun& run) {
  ElevationMapParams map;
  map.resolution = o.column.resolution;
  map.sdThreshold = o.column.sdThreshold;
  map.groundBand = o.column.groundBand;
  map.minMaxThreshold = o.minMaxThreshold;
  groundByElevationMap(cloud, o.method == "mean-map" ? ElevationMapKind::Mean : ElevationMapKind::MinMax, map,
                       run.classification);
  run.segment.assign(cloud.size(), 0);
}

// The range image's ground and segments, which need a spinning sensor's rings.
void groundByRangeImage(const SensorModel* sensor, const PointCloud& cloud, const std::string& file,
                        GroundRun& run) {
  if (!sensor || sensor->rings <= 0)
    throw UsageError(file + ": " +
                     (sensor ? "the " + sensor->name + " preset has no beams"
                             : std::string("no sensor preset fits this scan")) +
                     ": the range image needs a spinning sensor's rings; give --sensor NAME|FILE, "
                     "or use --method column");
  organiseScan(cloud, *sensor, file, run.organisation);
  run.segmenter.segment(cloud, run.organisation, *sensor, run.classification, run.segment);
}

// One scan's labels by the chosen method into run.classification and run.segment.
void groundOfScan(const GroundOptions& o, const SensorModel* sensor, const PointCloud& cloud,
                  const std::string& file, RunTiming& timing, GroundRun& run) {
  reserveForSegmentation(cloud, file);
  if (cloud.empty()) {  // a valid scan with nothing in it: a zero-point output (docs/ground.md)
    run.classification.clear();
    run.segment.clear();
    return;
  }
  ScopedStage stage(timing, "ground");
  if (o.method == "mean-map" || o.method == "minmax-map") {
    groundByMap(o, cloud, run);
  } else if (o.method == "column") {
    segmentByColumns(cloud, o.column, run.columnResult);
    run.classification = run.columnResult.classification;
    run.segment = run.columnResult.segment;
  } else {
    groundByRangeImage(sensor, cloud, file, run);
  }
}

void logRangeStats(const std::string& file, const RangeGroundStats& st) {
  logDebug(file + ": " + std::to_string(st.rings) + "x" + std::to_string(st.columns) + " image, seeds " +
           std::to_string(st.seeds) + ", grown " + std::to_string(st.grown) + ", break points +" +
           std::to_string(st.joinedByBreakPoints) + " -" + std::to_string(st.removedByBreakPoints) +
           ", mean height +" + std::to_string(st.joinedByMeanHeight) + ", banks +" +
           std::to_string(st.joinedByBanks) + ", ground " + std::to_string(st.ground) + ", noise " +
           std::to_string(st.noise) + ", segments " + std::to_string(st.segments));
}

int runGround(GroundOptions& o, CLI::App& command, Context& context) {
  o.column.minSegmentPoints = o.params.minSegmentPoints;
  applySensorToColumns(context, o.column);
  if (o.method == "naive") o.params = naiveBaseline(o.params);
  // A folder or a Velodyne log gives many scans: the output is then a folder of one PLY per scan, written
  // once the first scan has been read (a bad input leaves nothing) and renamed into place at the end.
  const bool folder = holdsManyScans(o.input);
  const auto files = expandInputs({o.input});
  applySensorToRead(context, o.read);
  ScanRun scans(files, o.read, context.timing);
  if (folder) scans.openOutputFolder(o.input, o.output, {".ply"});
  GroundRun run(o.params);
  Progress progress("ground", knownScanCount(files));
  std::size_t done = 0;
  for (; scans.have(); scans.next()) {
    const io::ScanItem& item = scans.item();
    const PointCloud& cloud = item.cloud;
    const auto start = std::chrono::steady_clock::now();
    // Without --sensor, the first scan picks the preset: a spinning sensor's that its beams fit, or else the
    // airborne or terrestrial one, whose [ground] table takes the voxel columns (unless --method says
    // otherwise).
    if (!context.sensor && !run.detected && !cloud.empty() && (o.method == "range" || o.method == "naive")) {
      run.detected = detectAndApplyPreset(cloud, item.source, command, "ground");
      if (run.detected) {
        o.column.minSegmentPoints = o.params.minSegmentPoints;
        run.segmenter = RangeGroundSegmenter(o.params);
      }
    }
    const SensorModel* sensor = context.sensor ? &*context.sensor : run.detected ? &*run.detected : nullptr;
    groundOfScan(o, sensor, cloud, item.source, context.timing, run);
    context.timing.frameMilliseconds.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    context.timing.points += cloud.size();
    {
      ScopedStage stage(context.timing, "write");
      io::writeCloud(io::labelledOutput(cloud, run.classification, run.segment),
                     scans.outputFor(o.output, ".ply"));
    }
    logRangeStats(item.source, run.segmenter.stats());
    progress.update(++done);
  }
  scans.commit();
  return 0;
}

}  // namespace

CommandSpec groundCommand() {
  return {
      "ground",
      "Label ground, noise and objects: on the range image of a spinning sensor's scan (the default), or by "
      "voxel columns for any cloud (stations, airborne). --sensor NAME picks a preset (sieve presets lists "
      "them); without it the preset the scan fits is detected",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<GroundOptions>();
        addGroundOptions(app, *o);
        CLI::App* command = &app;
        return [o, command](Context& context) { return runGround(*o, *command, context); };
      }};
}

}  // namespace sieve::cli

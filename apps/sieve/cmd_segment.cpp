// sieve segment IN -o OUT.ply: voxel-column ground and 3D segments ([B] Algorithms 1-2), with a table of the
// segments beside the cloud and, optionally, one file per segment ready for classification.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <optional>

#include "cli.h"
#include "core/classes.h"
#include "core/errors.h"
#include "core/log.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "ground/scan_segmenter.h"
#include "io/scan_source.h"
#include "io/segment_set.h"

namespace sieve::cli {

namespace {

namespace fs = std::filesystem;

struct SegmentOptions {
  std::string input, output, segmentsDir, truth;
  io::ReadOptions read;
  ScanSegmentationParams segmentation;
};

// A cloud full of object points that gives no segment is a sign of parameters that do not suit it (a
// resolution far too fine for an airborne tile): said, not left silent.
void warnWhenNoSegment(const std::string& file, const PointCloud& cloud, const ColumnGroundResult& result) {
  if (!result.segments.empty()) return;
  std::size_t objects = 0;
  for (std::uint8_t c : result.classification)
    objects += c != code(PointClass::Ground) && c != code(PointClass::Noise);
  constexpr std::size_t kManyObjectPoints = 1000;
  if (objects >= kManyObjectPoints && objects * 20 >= cloud.size())
    logWarning(file + ": no segment among " + std::to_string(objects) +
               " object points: the resolution or min-segment-points may not suit this cloud (try --sensor "
               "als or tls, or --res)");
}

}  // namespace

void applySensorToColumns(const Context& context, ColumnGroundParams& params) {
  if (context.sensor) params.scanLinks.origin = context.sensor->extrinsicTranslation;
}

namespace {

void addSegmentOptions(CLI::App& app, SegmentOptions& o) {
  // Groups in the order a newcomer needs them: what goes in and out and which ground, then each
  // stage's tuning knobs under its heading (docs/ground.md gives the tuning order).
  app.option_defaults()->group("Input and output");
  app.add_option("input", o.input, "Scan, map, folder of scans or .pcap log")->required();
  app.add_option("-o,--output", o.output,
                 "Output .ply (x y z intensity classification segment); a folder for a folder or a .pcap log")
      ->required();
  app.add_option("--segments-dir", o.segmentsDir, "Also write each segment as its own PLY plus labels.csv");
  app.add_option("--truth", o.truth, "SemanticKITTI .label of the input: fills the class of labels.csv");
  addParameters(app, scanSegmentationParameters(o.segmentation));
  app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
  addReadOptions(app, o.read);
}

// The labelled cloud, its segment tables beside it and, under --segments-dir, the scan's segment set (with
// the truth's majority classes when --truth is given).
void writeSegmentOutputs(const SegmentOptions& o, bool many, const io::ScanItem& item,
                         const ColumnGroundResult& result, const std::vector<std::uint32_t>& labels,
                         const std::string& output) {
  const PointCloud& cloud = item.cloud;
  io::writeCloud(io::labelledOutput(cloud, result.classification, result.segment), output);
  const fs::path stem = fs::path(output).parent_path() / fs::path(output).stem();
  io::writeSegmentTables(stem.string(), cloud.origin, result.segments);
  if (!o.segmentsDir.empty()) {
    const std::vector<std::string> classes =
        labels.empty()
            ? std::vector<std::string>()
            : io::majorityClasses(result.segment, result.segments, asprsFromSemanticKittiLabels(labels));
    io::writeSegmentSet(many ? (fs::path(o.segmentsDir) / item.name).string() : o.segmentsDir, cloud,
                        result.segment, result.segments, classes);
  }
}

void logSegmentStats(const io::ScanItem& item, const ColumnGroundStats& s, const ScanLinkParams& scanLinks) {
  logDebug(item.source + " " + item.name + ": " + std::to_string(s.voxels) + " voxels, " +
           std::to_string(s.columns) + " columns (" + std::to_string(s.flatColumns) + " flat, " +
           std::to_string(s.partitions) + " partitions, " + std::to_string(s.joinedPartitions) +
           " joined), " + std::to_string(s.groundPoints) + " ground points, " + std::to_string(s.segments) +
           " segments");
  if (scanLinks.distance > 0 || scanLinks.lineDistance > 0) {
    char line[200];
    std::snprintf(line, sizeof line,
                  "scan links: grid %.4f x %.4f deg (azimuth x elevation), %zu by angle, %zu along lines, "
                  "%zu set back",
                  s.scanLinks.azimuthStepDeg, s.scanLinks.elevationStepDeg, s.scanLinks.angleLinks,
                  s.scanLinks.lineLinks, s.scanLinks.setBackLinks);
    logDebug(item.name + " " + line);
  }
}

int runSegment(SegmentOptions& o, CLI::App& command, Context& context) {
  // A folder or a Velodyne log gives many scans: the output is then a folder, one PLY (and its
  // segment tables, and a segment set under --segments-dir) per scan, made once the first scan has
  // been read (a bad input leaves nothing) and renamed into place at the end.
  const bool many = holdsManyScans(o.input);
  if (many && !o.truth.empty()) throw UsageError("--truth labels one scan; " + o.input + " holds many");
  const auto files = expandInputs({o.input});
  if (o.segmentation.columns.noGround && o.segmentation.groundMethod == "range")
    throw UsageError("--no-ground clusters every point; it takes no --ground-method range");
  applySensorToRead(context, o.read);
  ScanRun scans(files, o.read, context.timing);
  if (many) scans.openOutputFolder(o.input, o.output, {".ply", ".csv", ".json"});
  ColumnGroundResult result;
  // Built at the first scan: without --sensor, the preset that scan fits (a spinning sensor's rings;
  // a station or a map fits none) brings its [segment] values first, as --sensor would (the command
  // line and a config file still win).
  std::optional<ScanSegmenter> segmenter;
  for (; scans.have(); scans.next()) {
    const io::ScanItem& item = scans.item();
    const PointCloud& cloud = item.cloud;
    std::vector<std::uint32_t> labels;
    if (!o.truth.empty()) labels = io::readSemanticKittiLabels(o.truth, (long long)cloud.size());
    const auto start = std::chrono::steady_clock::now();
    {
      ScopedStage stage(context.timing, "segment");
      if (!segmenter) {
        std::optional<SensorModel> sensor = context.sensor;
        if (!sensor) sensor = detectAndApplyPreset(cloud, item.source, command, "segment");
        segmenter.emplace(o.segmentation, sensor);
      }
      segmenter->segment(cloud, item.source, result);
    }
    warnWhenNoSegment(item.source, cloud, result);
    context.timing.frameMilliseconds.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    context.timing.points += cloud.size();
    ScopedStage stage(context.timing, "write");
    writeSegmentOutputs(o, many, item, result, labels, scans.outputFor(o.output, ".ply"));
    logSegmentStats(item, result.stats, segmenter->params().columns.scanLinks);
  }
  scans.commit();
  return 0;
}

}  // namespace

CommandSpec segmentCommand() {
  return {
      "segment",
      "Ground and 3D voxel segments of any cloud, with a table of the segments: the ground by the range "
      "image for a spinning sensor's scan, by voxel columns otherwise (--ground-method). --sensor NAME picks "
      "a preset (sieve presets lists them); without it the preset the scan fits is detected",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<SegmentOptions>();
        addSegmentOptions(app, *o);
        CLI::App* command = &app;
        return [o, command](Context& context) { return runSegment(*o, *command, context); };
      }};
}

}  // namespace sieve::cli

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

}  // namespace

namespace {

// The tree separation's options (tree_separation.h) under their own heading, the caller's heading restored.
void addTreeOptions(CLI::App& app, TreeSeparationParams& p,
                    const std::function<std::string(const char*)>& name) {
  const std::string callerGroup = app.option_defaults()->get_group();
  app.option_defaults()->group("Trees (segments of several stems split at them)");
  app.add_flag(name("separate-trees"), p.separate,
               "Split a segment holding several tree stems: each voxel goes to the stem nearest along the "
               "segment (forest plots; on in the tls preset)");
  app.add_option(name("stem-slice-low"), p.sliceLow, "m: bottom of the stem slice above the ground")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  app.add_option(name("stem-slice-high"), p.sliceHigh, "m: top of the stem slice above the ground")
      ->check(CLI::Range(0.0, 50.0))
      ->capture_default_str();
  app.add_option(name("stem-max-width"), p.stemMaxWidth, "m: widest a stem's slice may be on x and on y")
      ->check(CLI::Range(0.01, 20.0))
      ->capture_default_str();
  app.add_option(name("stem-min-points"), p.stemMinPoints, "Fewest points of a stem's slice")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  app.add_option(name("crown-min-width"), p.crownMinWidth,
                 "m: a stem splits its segment only when its share 1 m and more above the slice is this wide "
                 "(twice the standard deviation across its narrower axis), as a crown is")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(
         name("crown-reach"), p.crownReach,
         "m: a piece of crown apart from its stem (no stem, wholly above the slice) joins the tree of the "
         "crowned stem nearest to it within this (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.option_defaults()->group(callerGroup);
}

// Airborne ground by densification (surface_densification.h), in place of Algorithm 1 when its seed cell is
// set.
void addDensificationOptions(CLI::App& app, DensificationParams& p,
                             const std::function<std::string(const char*)>& name) {
  const std::string callerGroup = app.option_defaults()->get_group();
  app.option_defaults()->group("Airborne ground by densification (in place of [B]'s ground; the als preset)");
  app.add_option(name("densify-seed-cell"), p.seedCell,
                 "m: the lowest point of each cell of this size seeds the ground, which grows by the points "
                 "near the plane through the ground about them (0: off, [B]'s flat columns)")
      ->check(CLI::Range(0.0, 10000.0))
      ->capture_default_str();
  app.add_option(name("densify-radius"), p.radius,
                 "m: the local plane fits the ground within this (twice, four times where sparse)")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  app.add_option(name("densify-tolerance"), p.tolerance, "m: a point joins within this of the local plane")
      ->check(CLI::Range(0.001, 100.0))
      ->capture_default_str();
  app.add_option(name("densify-angle"), p.angleDeg,
                 "deg: ...and within this angle of the nearest ground point")
      ->check(CLI::Range(0.1, 89.0))
      ->capture_default_str();
  app.add_option(name("densify-passes"), p.passes, "Densification passes at most")
      ->check(CLI::Range(0, 1000))
      ->capture_default_str();
  app.add_option(name("densify-noise-factor"), p.noiseFactor,
                 "The last surface keeps points within this many times the ground's robust spread about it")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("densify-min-band"), p.minBand, "m: ...and within this at least")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("densify-slope-allowance"), p.slopeAllowance,
                 "m: the bands grow by the local slope times this (a return's horizontal uncertainty)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("densify-patch-slope"), p.patchSlope,
                 "Steepest rise (m/m) between two ground points of one patch; a wall is steeper")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option(name("densify-patch-rise"), p.patchRise,
                 "m: a ground patch this far above the largest one's plane is a roof, not ground (0: off)")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.option_defaults()->group(callerGroup);
}

}  // namespace

void addColumnOptions(CLI::App& app, ColumnGroundParams& p, bool withSegmentPoints,
                      const std::string& prefix) {
  const bool withScanLinks = prefix.empty();  // a single station's grid: not on a merged map
  auto name = [&](const char* option) { return "--" + prefix + option; };
  app.add_option(name("res"), p.resolution, "m: voxel edge (0.2 Velodyne/terrestrial, ~1 airborne)")
      ->check(CLI::Range(0.001, 100.0))
      ->capture_default_str();
  app.add_option(name("sd-threshold"), p.sdThreshold, "m: max vertical std dev of a flat column")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option(name("height-threshold"), p.heightThreshold, "m: max height step between joined flat cells")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option(name("max-run-voxels"), p.maxRunVoxels, "A thicker lowest run is not flat")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option(name("ground-band"), p.groundBand,
                 "m: ground points lie within this of their column's elevation")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option(name("edge-band"), p.edgeBand,
                 "m: in a column beside the ground that is not ground, points within this of the ground's "
                 "elevation are ground (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option(name("join-max-gap"), p.joinMaxGap,
                 "m: partitions farther than this from the ground never join")
      ->check(CLI::Range(0.0, 10000.0))
      ->capture_default_str();
  app.add_option(
         name("join-slope-radius"), p.joinSlopeRadius,
         "m: a partition also joins when one of its cells is within height-threshold of the plane "
         "through the ground columns around it within this radius (terrain keeps its slope across a gap; "
         "0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("surface-tolerance"), p.surfaceTolerance,
                 "m: a ground column more than this above the plane through the ground columns around it is "
                 "not ground (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("surface-radius"), p.surfaceRadius, "m: reach of the surface test's plane")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option(name("surface-passes"), p.surfacePasses, "Passes of the surface test at most")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option(name("surface-noise-factor"), p.surfaceNoiseFactor,
                 "The surface test's tolerance is the larger of surface-tolerance and this many times the "
                 "robust spread of the ground columns below their planes (0: surface-tolerance alone)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(name("link-radius"), p.linkRadius,
                 "Voxels on each axis within which object voxels join one segment (1 = [B]'s 26-adjacency; 2 "
                 "bridges the gaps of sparse far returns)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  if (withScanLinks) {
    app.add_option(
           name("scan-link-distance"), p.scanLinks.distance,
           "m: join neighbours in a single station's scan grid up to this far apart by depth_clustering's "
           "angle (0: off)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    app.add_option(
           name("scan-link-line-distance"), p.scanLinks.lineDistance,
           "m: join neighbours in a single station's scan grid up to this far apart when they continue an "
           "evenly spaced line (0: off)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    app.add_option(name("scan-link-angle"), p.scanLinks.angleDeg,
                   "deg: depth_clustering's theta for scan links")
        ->check(CLI::Range(0.0, 90.0))
        ->capture_default_str();
    app.add_option(name("scan-link-collinear-tolerance"), p.scanLinks.collinearTolerance,
                   "m: a return continues the line of its scan neighbours within this")
        ->check(CLI::Range(0.0, 10.0))
        ->capture_default_str();
    app.add_option(name("scan-link-spacing-ratio"), p.scanLinks.spacingRatio,
                   "Most uneven spacing of three returns on a grazing line")
        ->check(CLI::Range(1.0, 100.0))
        ->capture_default_str();
    app.add_option(name("scan-link-setback"), p.scanLinks.setback,
                   "m: scan-grid neighbours up the elevation join when the upper one lies at most this much "
                   "farther on a run along its row no wider than the lower one's (0: off)")
        ->check(CLI::Range(0.0, 100.0))
        ->capture_default_str();
    app.add_option(name("scan-link-cell-gap"), p.scanLinks.maxCellGap,
                   "Empty scan-grid cells a scan link may skip")
        ->check(CLI::Range(0, 16))
        ->capture_default_str();
  }
  addDensificationOptions(app, p.densify, name);
  addTreeOptions(app, p.trees, name);
  app.add_flag(name("no-ground"), p.noGround,
               "Cluster every point, without extracting ground first (the input has no ground left)");
  app.add_flag(name("fast"), p.fast,
               "Keep only large flat partitions, no nearest-first joining ([B]: ~34x faster)");
  app.add_option(name("min-partition-cells"), p.minPartitionCells, "Cells of a partition kept by --fast")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  if (withSegmentPoints)
    app.add_option(name("min-segment-points"), p.minSegmentPoints, "Smaller segments stay unsegmented")
        ->check(CLI::Range(1, 100000000))
        ->capture_default_str();
}

void addRingLinkOptions(CLI::App& app, RingLinkParams& p) {
  app.add_option("--ring-link-distance", p.distance,
                 "m: spinning sensors: range-image neighbours this near that pass the angle test join "
                 "(0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--ring-link-beam-gap-factor", p.beamGapFactor,
                 "Spinning sensors: across the rings a link may also reach this times the gap between "
                 "the two beams on a vertical surface at the pair's range (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--ring-link-setback", p.setback,
                 "m: spinning sensors: ring neighbours across the rings join when the upper one lies at "
                 "most this much farther on a run along its ring no wider than the lower one's (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--shadow-link-distance", p.shadowDistance,
                 "m: spinning sensors: the two sides of an object's shadow on a ring this near that "
                 "pass the angle test join (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--ring-link-angle", p.angleDeg, "deg: depth_clustering's theta for ring links")
      ->check(CLI::Range(0.1, 89.0))
      ->capture_default_str();
  app.add_option("--ring-link-collinear-tolerance", p.collinearTolerance,
                 "m: ring neighbours that fail the angle test join when they and the returns beside "
                 "them lie on one evenly spaced line within this (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--ring-link-spacing-ratio", p.spacingRatio, "Most uneven spacing of such a line")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
}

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

void applySensorToColumns(const Context& context, ColumnGroundParams& params) {
  if (context.sensor) params.scanLinks.origin = context.sensor->extrinsicTranslation;
}

CommandSpec segmentCommand() {
  return {
      "segment",
      "Ground and 3D voxel segments of any cloud, with a table of the segments: the ground by the range "
      "image "
      "for a spinning sensor's scan, by voxel columns otherwise (--ground-method). --sensor NAME picks a "
      "preset "
      "(sieve presets lists them); without it the preset the scan fits is detected",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<SegmentOptions>();
        CLI::App* command = &app;
        // Groups in the order a newcomer needs them: what goes in and out and which ground, then each
        // stage's tuning knobs under its heading (docs/ground.md gives the tuning order).
        app.option_defaults()->group("Input and output");
        app.add_option("input", o->input, "Scan, map, folder of scans or .pcap log")->required();
        app.add_option(
               "-o,--output", o->output,
               "Output .ply (x y z intensity classification segment); a folder for a folder or a .pcap log")
            ->required();
        app.add_option("--segments-dir", o->segmentsDir,
                       "Also write each segment as its own PLY plus labels.csv");
        app.add_option("--truth", o->truth,
                       "SemanticKITTI .label of the input: fills the class of labels.csv");
        app.add_option("--ground-method", o->segmentation.groundMethod,
                       "Ground under the segments: range (the range image's, [A]: spinning sensors), column "
                       "([B]'s voxel columns), or auto (range when a spinning sensor's preset applies, named "
                       "or detected, and the scan has its rings; else column)")
            ->check(CLI::IsMember({"auto", "range", "column"}))
            ->capture_default_str();
        app.option_defaults()->group("Voxel columns and segments ([B] Algorithms 1-2)");
        addColumnOptions(app, o->segmentation.columns, true);
        app.option_defaults()->group("Range-image ground ([A]; --ground-method range)");
        addRangeGroundOptions(app, o->segmentation.rangeGround);
        app.option_defaults()->group("Ring links (segments across a spinning sensor's range image)");
        addRingLinkOptions(app, o->segmentation.ringLinks);
        app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
        addReadOptions(app, o->read);
        return [o, command](Context& context) {
          // A folder or a Velodyne log gives many scans: the output is then a folder, one PLY (and its
          // segment tables, and a segment set under --segments-dir) per scan, made once the first scan has
          // been read (a bad input leaves nothing) and renamed into place at the end.
          const bool many = holdsManyScans(o->input);
          if (many && !o->truth.empty())
            throw UsageError("--truth labels one scan; " + o->input + " holds many");
          const auto files = expandInputs({o->input});
          if (o->segmentation.columns.noGround && o->segmentation.groundMethod == "range")
            throw UsageError("--no-ground clusters every point; it takes no --ground-method range");
          applySensorToRead(context, o->read);
          ScanRun scans(files, o->read, context.timing);
          if (many) scans.openOutputFolder(o->input, o->output, {".ply", ".csv", ".json"});
          ColumnGroundResult result;
          // Built at the first scan: without --sensor, the preset that scan fits (a spinning sensor's rings;
          // a station or a map fits none) brings its [segment] values first, as --sensor would (the command
          // line and a config file still win).
          std::optional<ScanSegmenter> segmenter;
          for (; scans.have(); scans.next()) {
            const io::ScanItem& item = scans.item();
            const PointCloud& cloud = item.cloud;
            std::vector<std::uint32_t> labels;
            if (!o->truth.empty()) labels = io::readSemanticKittiLabels(o->truth, (long long)cloud.size());
            const auto start = std::chrono::steady_clock::now();
            {
              ScopedStage stage(context.timing, "segment");
              if (!segmenter) {
                std::optional<SensorModel> sensor = context.sensor;
                if (!sensor) sensor = detectSensorPreset(cloud, item.source, *command, "segment");
                segmenter.emplace(o->segmentation, sensor);
              }
              segmenter->segment(cloud, item.source, result);
            }
            warnWhenNoSegment(item.source, cloud, result);
            context.timing.frameMilliseconds.push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
            context.timing.points += cloud.size();
            ScopedStage stage(context.timing, "write");
            const std::string output = scans.outputFor(o->output, ".ply");
            io::writeCloud(io::labelledOutput(cloud, result.classification, result.segment), output);
            const fs::path stem = fs::path(output).parent_path() / fs::path(output).stem();
            io::writeSegmentTables(stem.string(), cloud.origin, result.segments);
            if (!o->segmentsDir.empty()) {
              const std::vector<std::string> classes =
                  labels.empty() ? std::vector<std::string>()
                                 : io::majorityClasses(result.segment, result.segments,
                                                       asprsFromSemanticKittiLabels(labels));
              io::writeSegmentSet(many ? (fs::path(o->segmentsDir) / item.name).string() : o->segmentsDir,
                                  cloud, result.segment, result.segments, classes);
            }
            const auto& s = result.stats;
            logDebug(item.source + " " + item.name + ": " + std::to_string(s.voxels) + " voxels, " +
                     std::to_string(s.columns) + " columns (" + std::to_string(s.flatColumns) + " flat, " +
                     std::to_string(s.partitions) + " partitions, " + std::to_string(s.joinedPartitions) +
                     " joined), " + std::to_string(s.groundPoints) + " ground points, " +
                     std::to_string(s.segments) + " segments");
            const ScanLinkParams& scanLinks = segmenter->params().columns.scanLinks;
            if (scanLinks.distance > 0 || scanLinks.lineDistance > 0) {
              char line[200];
              std::snprintf(
                  line, sizeof line,
                  "scan links: grid %.4f x %.4f deg (azimuth x elevation), %zu by angle, %zu along lines, "
                  "%zu set back",
                  s.scanLinks.azimuthStepDeg, s.scanLinks.elevationStepDeg, s.scanLinks.angleLinks,
                  s.scanLinks.lineLinks, s.scanLinks.setBackLinks);
              logDebug(item.name + " " + line);
            }
          }
          scans.commit();
          return 0;
        };
      }};
}

}  // namespace sieve::cli

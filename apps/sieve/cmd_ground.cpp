// sieve ground IN -o OUT.ply: ground, noise and range-image segments per point (docs/ground.md; README "Formats").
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

}  // namespace

// The options of the range-image ground ([A] stages 1-4 and its graph), without its segments' options:
// shared by `ground` and `segment --ground-method range`.
void addRangeGroundOptions(CLI::App& app, RangeGroundParams& p) {
  app.add_option("--gradient-threshold", p.gradientThreshold, "Max ground gradient |dz|/horizontal distance")
      ->check(CLI::Range(0.01, 10.0))
      ->capture_default_str();
  app.add_option("--gradient-baseline", p.gradientBaseline, "m: min horizontal span of a gradient")
      ->check(CLI::Range(0.0, 5.0))
      ->capture_default_str();
  app.add_option("--grazing-face-slope", p.grazingFaceSlopeDeg,
                 "deg: ring and cross-ring walks nearly parallel spanning a steeper plane are not flat "
                 "(0: off)")
      ->check(CLI::Range(0.0, 89.0))
      ->capture_default_str();
  app.add_option("--foot-level-slope", p.footLevelSlopeDeg,
                 "deg: ground at the foot of an object: a steep walk up from a point does not count when "
                 "the walk down is within this slope of level (0: off)")
      ->check(CLI::Range(0.0, 45.0))
      ->capture_default_str();
  app.add_option("--foot-max-step", p.footMaxStep,
                 "m: and when that walk down rises or falls at most this much")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--occluder-margin", p.occluderMargin,
                 "m: a return whose walk down the rings lands farther from the sensor than this stands in "
                 "front of the beam below and is not flat (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--max-edge-length", p.image.maxEdgeLength, "m: edge limit at zero range")
      ->check(CLI::Range(0.01, 100.0))
      ->capture_default_str();
  app.add_option("--ring-spacing-factor", p.image.ringSpacingFactor,
                 "Up edges may reach this times the ring spacing on flat ground (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--max-edge-growth", p.image.maxEdgeGrowth, "m/m: growth of the edge limit with range")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--max-column-gap", p.image.maxColumnGap,
                 "Columns a ring edge may skip over missing returns")
      ->check(CLI::Range(1, 64))
      ->capture_default_str();
  app.add_option("--seed-height-tolerance", p.seedHeightTolerance,
                 "m: other flat runs of the seed ring within this height of the longest seed too (0: "
                 "the longest only)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--seed-min-run", p.seedMinRun, "points: shortest extra seed run")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  app.add_option("--plane-seed-tolerance", p.planeSeedTolerance,
                 "m: unreached flat runs of the higher rings within this of the grown ground's plane "
                 "seed too (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option(
         "--plane-seed-sectors", p.planeSeedSectors,
         "Azimuth sectors whose own ground planes the plane seeds may also lie on (0: the scan's only)")
      ->check(CLI::Range(0, 360))
      ->capture_default_str();
  app.add_option("--far-seed-slope", p.farSeedSlope,
                 "Unreached flat runs whose nearest return below is ground, nearer, and within this slope "
                 "(rise / horizontal distance) seed too (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--break-lambda", p.breakLambdaDeg, "deg: Borges-Aldon lambda of the break-point test")
      ->check(CLI::Range(0.5, 89.0))
      ->capture_default_str();
  app.add_option("--range-sigma", p.rangeSigma, "m: range noise of the break-point test (<0: the sensor's)")
      ->capture_default_str();
  app.add_option("--break-max-step", p.breakMaxStep,
                 "m: max height step to a ground neighbour for a break-point join")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--break-max-face-slope", p.breakMaxFaceSlopeDeg,
                 "deg: a break-point join needs a segment to the ring below less steep than this")
      ->check(CLI::Range(1.0, 90.0))
      ->capture_default_str();
  app.add_option("--break-max-foot-slope", p.breakMaxFootSlopeDeg,
                 "deg: a break-point join needs a segment to the ring above less steep than this")
      ->check(CLI::Range(1.0, 90.0))
      ->capture_default_str();
  app.add_option("--max-obstacle-run-points", p.maxObstacleRunPoints,
                 "Longest ring run that break points remove as an obstacle")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--obstacle-min-rise", p.obstacleMinRise,
                 "m: an obstacle run rises at least this far above the returns beside it")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--break-iterations", p.breakIterations, "Passes of the break-point stage")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--mean-height-threshold", p.meanHeightThreshold,
                 "m: max |z - window mean| to join the ground")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--window-columns", p.windowColumns, "Columns of the mean-height window")
      ->check(CLI::Range(1, 1001))
      ->capture_default_str();
  app.add_option("--window-rings", p.windowRings, "Rings of the mean-height window")
      ->check(CLI::Range(1, 65))
      ->capture_default_str();
  app.add_option("--mean-height-iterations", p.meanHeightIterations, "Passes of the mean-height stage")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--bank-max-slope", p.bankMaxSlopeDeg,
                 "deg: non-ground returns of a column between two ground returns join when the chain "
                 "recedes, steps no steeper than this, and does not rise then fall (0: off)")
      ->check(CLI::Range(0.0, 89.0))
      ->capture_default_str();
  app.add_option("--bank-max-rings", p.bankMaxRings, "Most returns such a bank may hold")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
}

const std::vector<std::string>& rangeGroundOptionNames() {
  static const std::vector<std::string> names = [] {
    CLI::App app;
    RangeGroundParams params;
    addRangeGroundOptions(app, params);
    std::vector<std::string> out;
    for (const CLI::Option* option : app.get_options())
      for (const auto& name : option->get_lnames())
        if (name != "help") out.push_back(name);
    return out;
  }();
  return names;
}

CommandSpec groundCommand() {
  return {
      "ground",
      "Label ground, noise and objects: on the range image of a spinning sensor's scan (the default), or by "
      "voxel columns for any cloud (stations, airborne). --sensor NAME picks a preset (sieve presets lists "
      "them); without it the preset the scan fits is detected",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<GroundOptions>();
        CLI::App* command = &app;
        auto& p = o->params;
        // Groups in the order a newcomer needs them: what goes in and out and which method, then each
        // method's tuning knobs under its heading (docs/ground.md gives the tuning order).
        app.option_defaults()->group("Input and output");
        app.add_option("input", o->input, "Scan file or folder of scans")->required();
        app.add_option("-o,--output", o->output,
                       "Output .ply (a folder of one .ply per scan for a folder or a .pcap log)")
            ->required();
        app.add_option("--method", o->method,
                       "range (the range image: gradients, region growing, break points, mean height; "
                       "spinning sensors), naive (the range image's plain baseline), column (voxel columns: "
                       "any cloud; the tls and als presets take it), mean-map or minmax-map (2.5D "
                       "elevation maps, for comparison)")
            ->check(CLI::IsMember({"range", "naive", "column", "mean-map", "minmax-map"}))
            ->capture_default_str();
        app.option_defaults()->group("Range-image ground ([A]; --method range, naive)");
        addRangeGroundOptions(app, p);
        app.option_defaults()->group("Range-image segments (depth_clustering)");
        app.add_option("--segment-angle", p.segmentAngleDeg,
                       "deg: depth_clustering angle for joining neighbours")
            ->check(CLI::Range(0.1, 89.0))
            ->capture_default_str();
        app.add_option("--segment-collinear-tolerance", p.segmentCollinearTolerance,
                       "m: ring neighbours that fail the angle test join when they and the returns beside "
                       "them lie on one evenly spaced line within this (0: off)")
            ->check(CLI::Range(0.0, 10.0))
            ->capture_default_str();
        app.add_option("--segment-spacing-ratio", p.segmentSpacingRatio, "Most uneven spacing of such a line")
            ->check(CLI::Range(1.0, 100.0))
            ->capture_default_str();
        app.add_option(
               "--segment-setback", p.segmentSetback,
               "m: range-image neighbours across the rings join when the upper one lies at most this much "
               "farther on a ring run no wider than the lower one's (0: off)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--min-segment-points", p.minSegmentPoints, "Smaller components stay unsegmented")
            ->check(CLI::Range(1, 1000000))
            ->capture_default_str();
        app.option_defaults()->group("Voxel columns ([B] Algorithm 1; --method column) and elevation maps");
        addColumnOptions(app, o->column, false);
        app.add_option("--minmax-threshold", o->minMaxThreshold,
                       "m: minmax-map cells with a larger height range are occupied")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
        addReadOptions(app, o->read);
        return [o, command](Context& context) {
          o->column.minSegmentPoints = o->params.minSegmentPoints;
          applySensorToColumns(context, o->column);
          if (o->method == "naive") o->params = naiveBaseline(o->params);
          // A folder or a Velodyne log gives many scans: the output is then a folder of one PLY per scan,
          // written once the first scan has been read (a bad input leaves nothing) and renamed into place
          // at the end.
          const bool folder = holdsManyScans(o->input);
          const auto files = expandInputs({o->input});
          applySensorToRead(context, o->read);
          ScanRun scans(files, o->read, context.timing);
          if (folder) scans.openOutputFolder(o->input, o->output, {".ply"});
          RangeGroundSegmenter segmenter(o->params);
          std::optional<SensorModel> detected;
          Progress progress("ground", knownScanCount(files));
          std::vector<std::uint8_t> classification;
          std::vector<std::uint32_t> segment;
          ColumnGroundResult columnResult;
          ScanOrganisation organisation;  // reused frame after frame
          std::size_t done = 0;
          for (; scans.have(); scans.next()) {
            const io::ScanItem& item = scans.item();
            const PointCloud& cloud = item.cloud;
            const std::string& file = item.source;
            const auto start = std::chrono::steady_clock::now();
            // Without --sensor, the first scan picks the preset: a spinning sensor's that its beams fit, or
            // else the airborne or terrestrial one, whose [ground] table takes the voxel columns (unless
            // --method says otherwise).
            if (!context.sensor && !detected && !cloud.empty() &&
                (o->method == "range" || o->method == "naive")) {
              detected = detectSensorPreset(cloud, file, *command, "ground");
              if (detected) {
                o->column.minSegmentPoints = o->params.minSegmentPoints;
                segmenter = RangeGroundSegmenter(o->params);
              }
            }
            reserveForSegmentation(cloud, file);
            if (cloud.empty()) {  // a valid scan with nothing in it: a zero-point output (docs/ground.md)
              classification.clear();
              segment.clear();
            } else if (o->method == "mean-map" || o->method == "minmax-map") {
              ScopedStage stage(context.timing, "ground");
              ElevationMapParams map;
              map.resolution = o->column.resolution;
              map.sdThreshold = o->column.sdThreshold;
              map.groundBand = o->column.groundBand;
              map.minMaxThreshold = o->minMaxThreshold;
              groundByElevationMap(
                  cloud, o->method == "mean-map" ? ElevationMapKind::Mean : ElevationMapKind::MinMax, map,
                  classification);
              segment.assign(cloud.size(), 0);  // the 2.5D maps have no 3D segmentation ([B] Table 1)
            } else if (o->method == "column") {
              ScopedStage stage(context.timing, "ground");
              segmentByColumns(cloud, o->column, columnResult);
              classification = columnResult.classification;
              segment = columnResult.segment;
            } else {
              const SensorModel* sensor = context.sensor ? &*context.sensor : detected ? &*detected : nullptr;
              if (!sensor || sensor->rings <= 0)
                throw UsageError(
                    file + ": " +
                    (sensor ? "the " + sensor->name + " preset has no beams"
                            : std::string("no sensor preset fits this scan")) +
                    ": the range image needs a spinning sensor's rings; give --sensor NAME|FILE, "
                    "or use --method column");
              ScopedStage stage(context.timing, "ground");
              organiseScan(cloud, *sensor, file, organisation);
              segmenter.segment(cloud, organisation, *sensor, classification, segment);
            }
            context.timing.frameMilliseconds.push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
            context.timing.points += cloud.size();
            const std::string out = scans.outputFor(o->output, ".ply");
            {
              ScopedStage stage(context.timing, "write");
              io::writeCloud(io::labelledOutput(cloud, classification, segment), out);
            }
            const auto& st = segmenter.stats();
            logDebug(file + ": " + std::to_string(st.rings) + "x" + std::to_string(st.columns) +
                     " image, seeds " + std::to_string(st.seeds) + ", grown " + std::to_string(st.grown) +
                     ", break points +" + std::to_string(st.joinedByBreakPoints) + " -" +
                     std::to_string(st.removedByBreakPoints) + ", mean height +" +
                     std::to_string(st.joinedByMeanHeight) + ", banks +" + std::to_string(st.joinedByBanks) +
                     ", ground " + std::to_string(st.ground) + ", noise " + std::to_string(st.noise) +
                     ", segments " + std::to_string(st.segments));
            progress.update(++done);
          }
          scans.commit();
          return 0;
        };
      }};
}

}  // namespace sieve::cli

// sieve segment IN -o OUT.ply: voxel-column ground and 3D segments ([B] Algorithms 1-2), with a table of the
// segments beside the cloud and, optionally, one file per segment ready for classification.
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/classes.h"
#include "core/errors.h"
#include "core/log.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "io/scan_source.h"

namespace sieve::cli {

namespace {

namespace fs = std::filesystem;

struct SegmentOptions {
  std::string input, output, segmentsDir, truth, groundMethod = "auto";
  io::ReadOptions read;
  ColumnGroundParams params;
  RingLinkParams ringLinks;
  RangeGroundParams rangeGround;  // --ground-method range
};

std::string number(double v, int decimals = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

// The class names of a segment set (design.md §7) for the truth classes that have one.
std::string segmentSetClass(std::uint8_t asprs) {
  switch (asprs) {
    case 64:
      return "car";
    case 65:
      return "pole";
    case 5:
      return "tree";
    case 6:
      return "wall";
    case 66:
      return "pedestrian";
    case 67:
      return "other";
    default:
      return "";
  }
}

void writeSegmentTables(const std::string& stem, const PointCloud& cloud, const ColumnGroundResult& r) {
  std::string csv =
      "segment,points,centroid_x,centroid_y,centroid_z,eigen_1,eigen_2,eigen_3,min_x,min_y,min_z,max_x,max_y,"
      "max_z,ground_z,height_above_ground\n";
  std::string json = "{\"origin\": [" + number(cloud.origin[0], 3) + ", " + number(cloud.origin[1], 3) +
                     ", " + number(cloud.origin[2], 3) + "], \"segments\": [";
  for (std::size_t k = 0; k < r.segments.size(); ++k) {
    const auto& s = r.segments[k];
    csv += std::to_string(s.id) + "," + std::to_string(s.points);
    for (double v : s.centroid) csv += "," + number(v);
    for (double v : s.eigenvalues) csv += "," + number(v, 6);
    for (double v : s.boundsMin) csv += "," + number(v);
    for (double v : s.boundsMax) csv += "," + number(v);
    csv += "," + number(s.groundZ) + "," + number(s.heightAboveGround) + "\n";
    json += std::string(k ? ", " : "") + "{\"segment\": " + std::to_string(s.id) +
            ", \"points\": " + std::to_string(s.points) + ", \"centroid\": [" + number(s.centroid[0]) + ", " +
            number(s.centroid[1]) + ", " + number(s.centroid[2]) + "], \"eigenvalues\": [" +
            number(s.eigenvalues[0], 6) + ", " + number(s.eigenvalues[1], 6) + ", " +
            number(s.eigenvalues[2], 6) + "], \"min\": [" + number(s.boundsMin[0]) + ", " +
            number(s.boundsMin[1]) + ", " + number(s.boundsMin[2]) + "], \"max\": [" +
            number(s.boundsMax[0]) + ", " + number(s.boundsMax[1]) + ", " + number(s.boundsMax[2]) +
            "], \"ground_z\": " + number(s.groundZ) +
            ", \"height_above_ground\": " + number(s.heightAboveGround) + "}";
  }
  json += "]}\n";
  AtomicFile c(stem + ".segments.csv");
  c.write(csv);
  c.commit();
  AtomicFile j(stem + ".segments.json");
  j.write(json);
  j.commit();
}

void writeSegmentSet(const std::string& dir, const PointCloud& cloud, const ColumnGroundResult& r,
                     const std::vector<std::uint32_t>* labels) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "cannot create the segment folder");
  std::vector<PointCloud> parts(r.segments.size());
  std::vector<std::map<std::uint8_t, std::size_t>> votes(r.segments.size());
  for (auto& p : parts) {
    p.origin = cloud.origin;
    if (!cloud.intensity.empty()) p.intensity.reserve(16);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t id = r.segment[i];
    if (!id) continue;
    PointCloud& p = parts[id - 1];
    p.points.push_back(cloud.points[i]);
    if (!cloud.intensity.empty()) p.intensity.push_back(cloud.intensity[i]);
    if (labels) ++votes[id - 1][asprsFromSemanticKitti(std::uint16_t((*labels)[i] & 0xFFFF))];
  }
  std::string csv = "file,class,segment,ground_z\n";
  for (std::size_t k = 0; k < parts.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "segment_%06u.ply", r.segments[k].id);
    io::writeCloud(parts[k], (fs::path(dir) / name).string());
    std::string cls;
    if (labels) {
      std::size_t best = 0;
      for (const auto& [c, count] : votes[k])
        if (count > best) {
          best = count;
          cls = segmentSetClass(c);
        }
    }
    csv += std::string(name) + "," + cls + "," + std::to_string(r.segments[k].id) + "," +
           number(cloud.origin[2] + r.segments[k].groundZ) + "\n";
  }
  AtomicFile file((fs::path(dir) / "labels.csv").string());
  file.write(csv);
  file.commit();
}

}  // namespace

void addColumnOptions(CLI::App& app, ColumnGroundParams& p, bool withSegmentPoints) {
  app.add_option("--res", p.resolution, "m: voxel edge (0.2 Velodyne/terrestrial, ~1 airborne)")
      ->check(CLI::Range(0.001, 100.0))
      ->capture_default_str();
  app.add_option("--sd-threshold", p.sdThreshold, "m: max vertical std dev of a flat column")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--height-threshold", p.heightThreshold, "m: max height step between joined flat cells")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--max-run-voxels", p.maxRunVoxels, "A thicker lowest run is not flat")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--ground-band", p.groundBand,
                 "m: ground points lie within this of their column's elevation")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--edge-band", p.edgeBand,
                 "m: in a column beside the ground that is not ground, points within this of the ground's "
                 "elevation are ground (0: off)")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--join-max-gap", p.joinMaxGap, "m: partitions farther than this from the ground never join")
      ->check(CLI::Range(0.0, 10000.0))
      ->capture_default_str();
  app.add_option(
         "--join-slope-radius", p.joinSlopeRadius,
         "m: a partition also joins when one of its cells is within height-threshold of the plane "
         "through the ground columns around it within this radius (terrain keeps its slope across a gap; "
         "0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--surface-tolerance", p.surfaceTolerance,
                 "m: a ground column more than this above the plane through the ground columns around it is "
                 "not ground (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--surface-radius", p.surfaceRadius, "m: reach of the surface test's plane")
      ->check(CLI::Range(0.0, 1000.0))
      ->capture_default_str();
  app.add_option("--surface-passes", p.surfacePasses, "Passes of the surface test at most")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--surface-noise-factor", p.surfaceNoiseFactor,
                 "The surface test's tolerance is the larger of surface-tolerance and this many times the "
                 "robust spread of the ground columns below their planes (0: surface-tolerance alone)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--link-radius", p.linkRadius,
                 "Voxels on each axis within which object voxels join one segment (1 = [B]'s 26-adjacency; 2 "
                 "bridges the gaps of sparse far returns)")
      ->check(CLI::Range(1, 4))
      ->capture_default_str();
  app.add_option(
         "--scan-link-distance", p.scanLinks.distance,
         "m: join neighbours in a single station's scan grid up to this far apart by depth_clustering's "
         "angle (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option(
         "--scan-link-line-distance", p.scanLinks.lineDistance,
         "m: join neighbours in a single station's scan grid up to this far apart when they continue an "
         "evenly spaced line (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--scan-link-angle", p.scanLinks.angleDeg, "deg: depth_clustering's theta for scan links")
      ->check(CLI::Range(0.0, 90.0))
      ->capture_default_str();
  app.add_option("--scan-link-collinear-tolerance", p.scanLinks.collinearTolerance,
                 "m: a return continues the line of its scan neighbours within this")
      ->check(CLI::Range(0.0, 10.0))
      ->capture_default_str();
  app.add_option("--scan-link-spacing-ratio", p.scanLinks.spacingRatio,
                 "Most uneven spacing of three returns on a grazing line")
      ->check(CLI::Range(1.0, 100.0))
      ->capture_default_str();
  app.add_option("--scan-link-setback", p.scanLinks.setback,
                 "m: scan-grid neighbours up the elevation join when the upper one lies at most this much "
                 "farther on a run along its row no wider than the lower one's (0: off)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--scan-link-cell-gap", p.scanLinks.maxCellGap, "Empty scan-grid cells a scan link may skip")
      ->check(CLI::Range(0, 16))
      ->capture_default_str();
  app.add_flag("--no-ground", p.noGround,
               "Cluster every point, without extracting ground first (the input has no ground left)");
  app.add_flag("--fast", p.fast,
               "Keep only large flat partitions, no nearest-first joining ([B]: ~34x faster)");
  app.add_option("--min-partition-cells", p.minPartitionCells, "Cells of a partition kept by --fast")
      ->check(CLI::Range(1, 100000000))
      ->capture_default_str();
  if (withSegmentPoints)
    app.add_option("--min-segment-points", p.minSegmentPoints, "Smaller segments stay unsegmented")
        ->check(CLI::Range(1, 100000000))
        ->capture_default_str();
}

void applySensorToColumns(const Context& context, ColumnGroundParams& params) {
  if (context.sensor) params.scanLinks.origin = context.sensor->extrinsicTranslation;
}

CommandSpec segmentCommand() {
  return {
      "segment", "Voxel-column ground and 3D segments of any cloud ([B]), with a table of the segments",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<SegmentOptions>();
        CLI::App* command = &app;
        app.add_option("input", o->input, "Scan, map, folder of scans or .pcap log")->required();
        app.add_option(
               "-o,--output", o->output,
               "Output .ply (x y z intensity classification segment); a folder for a folder or a .pcap log")
            ->required();
        app.add_option("--segments-dir", o->segmentsDir,
                       "Also write each segment as its own PLY plus labels.csv");
        app.add_option("--truth", o->truth,
                       "SemanticKITTI .label of the input: fills the class of labels.csv");
        app.add_option("--ground-method", o->groundMethod,
                       "Ground under the segments: range (the range image's, [A]: spinning sensors), column "
                       "([B]'s voxel columns), or auto (range when a spinning sensor's preset applies, named "
                       "or detected, and the scan has its rings; else column)")
            ->check(CLI::IsMember({"auto", "range", "column"}))
            ->capture_default_str();
        addColumnOptions(app, o->params, true);
        addRangeGroundOptions(app, o->rangeGround);
        app.add_option("--ring-link-distance", o->ringLinks.distance,
                       "m: spinning sensors: range-image neighbours this near that pass the angle test join "
                       "(0: off)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--ring-link-beam-gap-factor", o->ringLinks.beamGapFactor,
                       "Spinning sensors: across the rings a link may also reach this times the gap between "
                       "the two beams on a vertical surface at the pair's range (0: off)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option(
               "--ring-link-setback", o->ringLinks.setback,
               "m: spinning sensors: ring neighbours across the rings join when the upper one lies at "
               "most this much farther on a run along its ring no wider than the lower one's (0: off)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--shadow-link-distance", o->ringLinks.shadowDistance,
                       "m: spinning sensors: the two sides of an object's shadow on a ring this near that "
                       "pass the angle test join (0: off)")
            ->check(CLI::Range(0.0, 100.0))
            ->capture_default_str();
        app.add_option("--ring-link-angle", o->ringLinks.angleDeg,
                       "deg: depth_clustering's theta for ring links")
            ->check(CLI::Range(0.1, 89.0))
            ->capture_default_str();
        app.add_option("--ring-link-collinear-tolerance", o->ringLinks.collinearTolerance,
                       "m: ring neighbours that fail the angle test join when they and the returns beside "
                       "them lie on one evenly spaced line within this (0: off)")
            ->check(CLI::Range(0.0, 10.0))
            ->capture_default_str();
        app.add_option("--ring-link-spacing-ratio", o->ringLinks.spacingRatio,
                       "Most uneven spacing of such a line")
            ->check(CLI::Range(1.0, 100.0))
            ->capture_default_str();
        addReadOptions(app, o->read);
        return [o, command](Context& context) {
          std::error_code ec;
          // A folder or a Velodyne log gives many scans: the output is then a folder, one PLY (and its
          // segment tables, and a segment set under --segments-dir) per scan.
          const bool many = holdsManyScans(o->input);
          if (many && !o->truth.empty())
            throw UsageError("--truth labels one scan; " + o->input + " holds many");
          const auto files = expandInputs({o->input});
          if (many) fs::create_directories(o->output, ec);
          if (o->params.noGround && o->groundMethod == "range")
            throw UsageError("--no-ground clusters every point; it takes no --ground-method range");
          applySensorToRead(context, o->read);
          applySensorToColumns(context, o->params);
          io::ScanSource source(files, o->read);
          io::ScanItem item;
          ColumnGroundResult result;
          // Without --sensor, the preset the first scan fits (a spinning sensor's rings; a station or a map
          // fits none) brings its [segment] values, as --sensor would (the command line and a config file
          // still win). Ring links need the scan's rings.
          std::vector<std::pair<std::uint32_t, std::uint32_t>> links;
          RingLinkScratch scratch;
          ScanOrganisation organisation;
          std::optional<SensorModel> detected;
          bool detectionDone = context.sensor.has_value();
          auto detect = [&](const PointCloud& cloud, const std::string& file) {
            detectionDone = true;
            detected = detectSensorPreset(cloud, file, *command, "segment");
            if (detected) o->params.scanLinks.origin = detected->extrinsicTranslation;
          };
          // Built at the first scan that needs it, once the detected preset's values are in; the ring links
          // use the same graph limits.
          std::optional<RangeGroundSegmenter> rangeGround;
          std::vector<std::uint8_t> rangeClasses;
          // The scan's rings, when a spinning sensor's preset applies and they can be found.
          auto organise = [&](const PointCloud& cloud, const std::string& file) -> const SensorModel* {
            const SensorModel* sensor = context.sensor ? &*context.sensor : detected ? &*detected : nullptr;
            if (!sensor || sensor->rings <= 0) {
              logDebug(file + ": no spinning sensor's preset fits, so no rings");
              return nullptr;
            }
            try {
              organiseScan(cloud, *sensor, file, organisation);
            } catch (const UsageError&) {
              logDebug(file + ": no ring structure");
              return nullptr;
            }
            return sensor;
          };
          auto segmentScan = [&](const PointCloud& cloud, const std::string& file) {
            const bool wantsLinks = o->ringLinks.distance > 0 || o->ringLinks.shadowDistance > 0;
            const SensorModel* sensor =
                wantsLinks || o->groundMethod != "column" ? organise(cloud, file) : nullptr;
            if (o->groundMethod == "range" && !sensor)
              throw UsageError(file +
                               ": --ground-method range needs a spinning sensor's rings; give --sensor "
                               "NAME|FILE, or use --ground-method column");
            // --no-ground clusters every point: no ground method runs.
            const bool byRange = sensor && o->groundMethod != "column" && !o->params.noGround;
            o->ringLinks.image = o->rangeGround.image;
            if (byRange) {
              if (!rangeGround) rangeGround.emplace(o->rangeGround);
              rangeGround->classify(cloud, organisation, *sensor, rangeClasses);
              // The ground's own range image serves the ring links.
              findRingLinks(cloud, rangeGround->image(), *sensor, o->ringLinks, scratch, links);
              segmentByColumns(cloud, o->params, result, &links, &rangeClasses);
              return;
            }
            if (sensor && wantsLinks)
              findRingLinks(cloud, organisation, *sensor, o->ringLinks, scratch, links);
            segmentByColumns(cloud, o->params, result, &links);
          };
          for (;;) {
            {
              ScopedStage stage(context.timing, "read");
              if (!source.next(item)) break;
            }
            const PointCloud& cloud = item.cloud;
            std::vector<std::uint32_t> labels;
            if (!o->truth.empty()) labels = io::readSemanticKittiLabels(o->truth, (long long)cloud.size());
            const auto start = std::chrono::steady_clock::now();
            {
              ScopedStage stage(context.timing, "segment");
              links.clear();
              if (!detectionDone) detect(cloud, item.source);
              segmentScan(cloud, item.source);
            }
            context.timing.frameMilliseconds.push_back(
                std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
            context.timing.points += cloud.size();
            ScopedStage stage(context.timing, "write");
            const std::string output =
                many ? (fs::path(o->output) / (item.name + ".ply")).string() : o->output;
            io::writeCloud(io::labelledOutput(cloud, result.classification, result.segment), output);
            const fs::path stem = fs::path(output).parent_path() / fs::path(output).stem();
            writeSegmentTables(stem.string(), cloud, result);
            if (!o->segmentsDir.empty())
              writeSegmentSet(many ? (fs::path(o->segmentsDir) / item.name).string() : o->segmentsDir, cloud,
                              result, labels.empty() ? nullptr : &labels);
            const auto& s = result.stats;
            logDebug(item.source + " " + item.name + ": " + std::to_string(s.voxels) + " voxels, " +
                     std::to_string(s.columns) + " columns (" + std::to_string(s.flatColumns) + " flat, " +
                     std::to_string(s.partitions) + " partitions, " + std::to_string(s.joinedPartitions) +
                     " joined), " + std::to_string(s.groundPoints) + " ground points, " +
                     std::to_string(s.segments) + " segments");
            if (o->params.scanLinks.distance > 0 || o->params.scanLinks.lineDistance > 0) {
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
          return 0;
        };
      }};
}

}  // namespace sieve::cli

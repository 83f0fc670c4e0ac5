// sieve evaluate ground|poses|segments|sharpness|terrain: scores against the truth (issue 3), of maps too.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <thread>

#include "classify/classification_report.h"
#include "classify/segment_classification.h"
#include "cli.h"
#include "core/partial_folder.h"
#include "core/timing.h"
#include "eval/evaluate.h"
#include "ground/elevation_maps.h"
#include "io/cloud_io.h"
#include "mapping/map_folder.h"
#include "mapping/map_quality.h"

namespace sieve::cli {

namespace {
struct EvaluateOptions {
  std::string predicted, truth, protocol = "auto";
  double resolution = 0.2;
  double cell = 0.1;
  std::vector<std::string> inputs;
  std::string segments, labels, method = "all", report;
  int threads = 0;
  std::size_t minClassSegments = 3;
  std::vector<int> ks{1, 11, 101, 1001};
  ClassifyParams classify;
  std::size_t minInstancePoints = eval::kSemanticKittiMinInstancePoints;
  bool json = false;
};

void addPair(CLI::App& sub, EvaluateOptions& o, const char* what) {
  sub.add_option("--pred", o.predicted, std::string("Predicted ") + what + " (file or folder)")->required();
  sub.add_option("--truth", o.truth, "Truth (file or folder; folders pair by file name)")->required();
  sub.add_flag("--json", o.json, "JSON instead of a table");
}

// The subcommands' options, each its own function (the order `sieve evaluate --help` lists them).
CLI::App* addGroundScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* ground =
      app.add_subcommand("ground", "Ground precision, recall, F1, IoU, accuracy, total error, kappa");
  addPair(*ground, o, "labelled clouds (classification 2 = ground), or a map folder");
  ground->add_option("--protocol", o.protocol, "exact, patchworkpp, patchwork or auto")
      ->check(CLI::IsMember({"auto", "exact", "patchworkpp", "patchwork"}))
      ->capture_default_str();
  return ground;
}

CLI::App* addPoseScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* poses = app.add_subcommand("poses", "ATE and relative translation/rotation errors");
  addPair(*poses, o, "pose file (KITTI, TUM or 4x4), or a map or simulator folder (its poses.txt)");
  return poses;
}

CLI::App* addSegmentScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* segments = app.add_subcommand("segments", "Per-instance IoU and adjusted Rand index of segments");
  addPair(*segments, o, "clouds with a segment field");
  segments
      ->add_option("--min-instance-points", o.minInstancePoints,
                   "points: truth instances with fewer get no IoU (SemanticKITTI panoptic protocol: 30)")
      ->capture_default_str();
  return segments;
}

CLI::App* addSharpnessScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* sharpness = app.add_subcommand(
      "sharpness", "[B]'s map sharpness: occupied cells of one shared grid (fewer = sharper)");
  sharpness->add_option("input", o.inputs, "Map folders or clouds (the first is the reference)")->required();
  sharpness->add_option("--cell", o.cell, "m: the grid's cell")
      ->check(CLI::Range(0.001, 100.0))
      ->capture_default_str();
  sharpness->add_flag("--json", o.json, "JSON instead of text");
  return sharpness;
}

CLI::App* addClassifyScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* classify = app.add_subcommand("classify",
                                          "Leave-one-out classification of a labelled segment set ([B] "
                                          "§4: template ICP, spin images, PCA)");
  classify
      ->add_option("--segments", o.segments,
                   "Labelled segment set (labels.csv + one file per segment), or a map folder mapped with "
                   "--truth (its segments/ with truth.csv)")
      ->required();
  classify->add_option("--labels", o.labels,
                       "The set's table of classes (default: labels.csv; a map folder's truth.csv)");
  classify->add_option("--method", o.method, "icp, spin, pca or all")
      ->check(CLI::IsMember({"icp", "spin", "pca", "all"}))
      ->capture_default_str();
  classify
      ->add_option("--min-class-segments", o.minClassSegments,
                   "Only the classes with at least this many segments are scored ([B]: 3)")
      ->check(CLI::Range(2, 100000))
      ->capture_default_str();
  classify->add_option("--knn", o.ks, "K of the KNN methods ([B] Table 3), capped at the set's size")
      ->delimiter(',')
      ->capture_default_str();
  classify->add_option("--report", o.report,
                       "Also write report.json, report.csv and report.html (pictures embedded) here");
  classify->add_option("--threads", o.threads, "Pairs matched at once (0: every core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
  addClassifyOptions(*classify, o.classify);
  classify->add_flag("--json", o.json, "JSON instead of text");
  return classify;
}

CLI::App* addTerrainScoring(CLI::App& app, EvaluateOptions& o) {
  CLI::App* terrain =
      app.add_subcommand("terrain", "[B] Table 1 RMSE of the mean map, the min-max map and the voxel model");
  terrain->add_option("input", o.predicted, "Scan or map")->required();
  terrain->add_option("--res", o.resolution, "m: cell and voxel edge")
      ->check(CLI::Range(0.001, 100.0))
      ->capture_default_str();
  terrain->add_flag("--json", o.json, "JSON instead of text");
  return terrain;
}

// Leave-one-out classification of a segment set, its report folder written when asked for.
std::string scoreClassification(EvaluateOptions& o) {
  if (!o.report.empty()) checkClassifyOutputTarget(o.report, {o.segments});
  o.classify.threads = o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
  const auto report =
      evaluateClassification(o.segments, o.labels, o.method, o.classify, o.minClassSegments, o.ks);
  if (!o.report.empty()) {
    PartialFolder folder(o.report);
    writeReportFiles(reportOf(report), folder.path());
    folder.commit();
  }
  return o.json ? toJson(report) + "\n" : toText(report);
}

// [B] Table 1's terrain models of one cloud.
std::string scoreTerrain(const EvaluateOptions& o) {
  const PointCloud cloud = io::readCloud(o.predicted);
  const TerrainRmse r = terrainRmse(cloud, o.resolution);
  char buf[512];
  if (o.json)
    std::snprintf(buf, sizeof buf,
                  "{\"points\": %zu, \"res\": %.4f, \"rmse_m\": {\"mean_map\": %.6f, "
                  "\"minmax_map\": %.6f, \"voxel_model\": %.6f}}\n",
                  r.points, o.resolution, r.meanMap, r.minMaxMap, r.voxelModel);
  else
    std::snprintf(buf, sizeof buf,
                  "terrain models at %.3f m, %zu points ([B] Table 1 RMSE)\n  mean elevation map     %.4f m\n"
                  "  min-max elevation map  %.4f m\n  voxel model (Sieve)    %.4f m\n",
                  o.resolution, r.points, r.meanMap, r.minMaxMap, r.voxelModel);
  return buf;
}

}  // namespace

CommandSpec evaluateCommand() {
  return {"evaluate", "Score ground, poses, segments, classification (leave-one-out) or map sharpness",
          [](CLI::App& app) -> CommandRunner {
            auto o = std::make_shared<EvaluateOptions>();
            app.require_subcommand(1);
            CLI::App* ground = addGroundScoring(app, *o);
            CLI::App* poses = addPoseScoring(app, *o);
            addSegmentScoring(app, *o);
            CLI::App* sharpness = addSharpnessScoring(app, *o);
            CLI::App* classify = addClassifyScoring(app, *o);
            CLI::App* terrain = addTerrainScoring(app, *o);
            return [o, ground, poses, terrain, sharpness, classify](Context& context) {
              ScopedStage stage(context.timing, "evaluate");
              std::string text;
              if (ground->parsed()) {
                // A map folder: its points scored against the labels of the scans they came from.
                auto report = isMapFolder(o->predicted)
                                  ? evaluateMapGround(o->predicted, o->truth)
                                  : eval::evaluateGround(o->predicted, o->truth, o->protocol);
                text = o->json ? eval::toJson(report) + "\n" : eval::toText(report);
              } else if (poses->parsed()) {
                auto errors = eval::evaluatePoseFiles(poseFileOf(o->predicted), poseFileOf(o->truth));
                text = o->json ? eval::toJson(errors) + "\n" : eval::toText(errors);
              } else if (classify->parsed()) {
                text = scoreClassification(*o);
              } else if (sharpness->parsed()) {
                const auto s = evaluateSharpness(o->inputs, o->cell);
                text = o->json ? toJson(s, o->cell) + "\n" : toText(s, o->cell);
              } else if (terrain->parsed()) {
                text = scoreTerrain(*o);
              } else {
                auto report = eval::evaluateSegmentFiles(o->predicted, o->truth, o->minInstancePoints);
                text = o->json ? eval::toJson(report) + "\n" : eval::toText(report);
              }
              std::fputs(text.c_str(), stdout);
              return 0;
            };
          }};
}

}  // namespace sieve::cli

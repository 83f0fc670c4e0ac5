// sieve export MAPDIR --to las|ply|pcd|octomap|all -o DIR: the map's files for planners and GIS tools
// (src/export, docs/export.md). Parsing only.
#include <CLI/CLI.hpp>

#include "cli.h"
#include "core/log.h"
#include "core/timing.h"
#include "export/map_export.h"

namespace sieve::cli {

namespace {

struct ExportOptions {
  std::string map, output;
  ExportParams params;
};

}  // namespace

CommandSpec exportCommand() {
  return {"export",
          "Export a map folder: labelled clouds (LAS 1.4 with its CRS, PLY, PCD), OctoMap trees (.bt, .ot), "
          "GeoTIFF "
          "rasters, a ROS traversability grid and top-down pictures",
          [](CLI::App& app) -> CommandRunner {
            auto o = std::make_shared<ExportOptions>();
            o->params.targets = {"all"};
            app.option_defaults()->group("Input and output");
            app.add_option("map", o->map, "Map folder (sieve map)")->required();
            app.add_option("-o,--output", o->output, "Folder of the exported files (replaced as a whole)")
                ->required();
            std::vector<std::string> choices = exportTargets();
            choices.push_back("all");
            app.add_option("--to", o->params.targets,
                           "What to write: las, ply, pcd, octomap, raster, picture or all (several allowed)")
                ->check(CLI::IsMember(choices))
                ->capture_default_str();
            app.option_defaults()->group("Rasters");
            app.add_option("--cell-size", o->params.raster.cellSize, "m: the rasters' pixel edge")
                ->check(CLI::Range(0.01, 1000.0))
                ->capture_default_str();
            app.add_option("--max-raster-cells", o->params.raster.maxCells,
                           "A map whose rasters would have more cells is refused")
                ->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 40))
                ->capture_default_str();
            app.add_option("--robot-height", o->params.raster.robotHeight,
                           "m: a cell with an object return between max-step and this above its ground is "
                           "not traversable")
                ->check(CLI::Range(0.0, 100.0))
                ->capture_default_str();
            app.add_option("--max-step", o->params.raster.maxStep,
                           "m: object returns this near the ground are stepped over, not obstacles")
                ->check(CLI::Range(0.0, 100.0))
                ->capture_default_str();
            app.add_option("--max-slope", o->params.raster.maxSlopeDeg,
                           "deg: steeper ground is not traversable")
                ->check(CLI::Range(0.0, 90.0))
                ->capture_default_str();
            app.option_defaults()->group("Pictures");
            app.add_option("--picture-scale", o->params.pictureScale,
                           "m per pixel of the top-down pictures (0: 0.1 m, coarser for maps over 200 m)")
                ->check(CLI::Range(0.0, 100.0))
                ->capture_default_str();
            app.option_defaults()->group("OctoMap");
            app.add_option("--octomap-resolution", o->params.octomap.resolution, "m: the trees' leaf edge")
                ->check(CLI::Range(0.01, 10.0))
                ->capture_default_str();
            app.add_flag("--carve-free-space,!--no-carve-free-space", o->params.octomap.carveFreeSpace,
                         "Carve free space along each frame's rays from its sensor pose (slower)")
                ->capture_default_str();
            app.add_option("--octomap-max-range", o->params.octomap.maxRange,
                           "m: rays longer than this are cut there when carving (< 0: no limit)")
                ->capture_default_str();
            return [o](Context& context) {
              ExportSummary summary;
              {
                ScopedStage stage(context.timing, "export");
                summary = exportMapFolder(o->map, o->params, o->output);
              }
              logInfo(toText(summary, o->output));
              return 0;
            };
          }};
}

}  // namespace sieve::cli

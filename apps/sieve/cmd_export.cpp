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
            app.option_defaults()->group("Input and output");
            app.add_option("map", o->map, "Map folder (sieve map)")->required();
            app.add_option("-o,--output", o->output, "Folder of the exported files (replaced as a whole)")
                ->required();
            addParameters(app, exportParameters(o->params));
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

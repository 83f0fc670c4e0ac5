// sieve info FILE...: what a scan holds — points, fields, bounds, invalid points, organisation, sensor (the
// words are the library's: report/scan_summary.h).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/timing.h"
#include "io/scan_source.h"
#include "range/scan_structure.h"
#include "report/scan_summary.h"

namespace sieve::cli {

namespace {

struct InfoOptions {
  std::vector<std::string> inputs;
  io::ReadOptions read;
  bool json = false;
};

}  // namespace

CommandSpec infoCommand() {
  return {"info", "Describe scans: points, fields, bounds, invalid points, organisation, sensor",
          [](CLI::App& app) -> CommandRunner {
            auto options = std::make_shared<InfoOptions>();
            app.add_option("inputs", options->inputs, "Scan files or folders")->required();
            addReadOptions(app, options->read);
            app.add_flag("--json", options->json, "One JSON object per file, one per line");
            return [options](Context& context) {
              std::vector<SensorModel> presets;
              if (context.sensor)
                presets.push_back(*context.sensor);
              else
                presets = loadAllSensorPresets();
              const auto files = expandInputs(options->inputs);
              Progress progress("info", knownScanCount(files));
              std::size_t done = 0;
              applySensorToRead(context, options->read);
              for (const auto& file : files) {
                if (io::formatFromPath(file) == io::CloudFormat::Pcap) {
                  ScopedStage stage(context.timing, "read");
                  std::string text =
                      describeVelodyneLog(file, options->read, options->json, context.timing.points);
                  std::printf("%s%s", text.c_str(), options->json ? "\n" : "");
                  progress.update(++done);
                  continue;
                }
                PointCloud cloud;
                {
                  ScopedStage stage(context.timing, "read");
                  cloud = io::readCloud(file, options->read);
                }
                context.timing.points += cloud.size();
                ScanStructure structure;
                {
                  ScopedStage stage(context.timing, "analyse");
                  structure = analyseScanStructure(cloud, presets);
                }
                std::string text = describeScan(file, cloud, structure, options->json);
                std::printf("%s%s", text.c_str(), options->json ? "\n" : "");
                progress.update(++done);
              }
              return 0;
            };
          }};
}

}  // namespace sieve::cli

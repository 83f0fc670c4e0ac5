// sieve convert IN OUT: any reader to any writer, keeping every field and label the output can represent.
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/timing.h"
#include "io/scan_source.h"

namespace sieve::cli {

namespace {

struct ConvertOptions {
  std::string input, output, labels, outputLabels, format = "pcd";
  io::ReadOptions read;
  io::WriteOptions write;
};
// A folder or a Velodyne log into a folder of one file per scan (frames.csv lists the frames of logs).
int convertMany(ConvertOptions& options, Context& context) {
  if (!options.labels.empty() || !options.outputLabels.empty())
    throw UsageError("--labels and --output-labels convert one scan; " + options.input + " holds many");
  applySensorToRead(context, options.read);
  const auto files = expandInputs({options.input});
  ScanRun scans(files, options.read, context.timing);
  scans.openOutputFolder(options.input, options.output, {"." + options.format, ".csv"});
  std::string table = "name,source,frame,start_time,points,complete\n";
  bool anyLog = false;
  Progress progress("convert", knownScanCount(files));
  std::size_t done = 0;
  for (; scans.have(); scans.next()) {
    const io::ScanItem& item = scans.item();
    ScopedStage stage(context.timing, "write");
    context.timing.points += item.cloud.size();
    io::writeCloud(item.cloud, scans.outputFor(options.output, "." + options.format), options.write);
    char line[96];
    std::snprintf(line, sizeof line, ",%zu,%.6f,%zu,%d\n", item.frame, item.startTime, item.cloud.size(),
                  item.complete ? 1 : 0);
    table += item.name + "," + item.source + line;
    anyLog = anyLog || item.fromLog;
    progress.update(++done);
  }
  if (anyLog) {
    AtomicFile out(scans.inOutputFolder("frames.csv"));
    out.write(table);
    out.commit();
  }
  scans.commit();
  logInfo(options.output + ": " + std::to_string(done) + " scans written");
  return 0;
}

}  // namespace

CommandSpec convertCommand() {
  return {"convert", "Convert a scan between formats (bin, pcd, ply, las, xyz), keeping fields and labels",
          [](CLI::App& app) -> CommandRunner {
            auto options = std::make_shared<ConvertOptions>();
            app.option_defaults()->group("Input and output");
            app.add_option("input", options->input, "Input scan")->required();
            app.add_option("output", options->output, "Output scan; the format follows the extension")
                ->required();
            app.add_option("--labels", options->labels,
                           "SemanticKITTI .label file for the input (classes and instances)");
            app.add_option("--output-labels", options->outputLabels,
                           "Also write classification/segment as a .label file");
            app.add_option(
                   "--format", options->format,
                   "Format of the files written into the output folder when the input is a folder or a "
                   ".pcap log (one file per scan or revolution)")
                ->check(CLI::IsMember({"bin", "pcd", "ply", "las", "xyz"}))
                ->capture_default_str();
            app.option_defaults()->group("Reading (.bin layouts, Velodyne logs)");
            addReadOptions(app, options->read);
            app.option_defaults()->group("Writing");
            addWriteOptions(app, options->write);
            return [options](Context& context) {
              if (holdsManyScans(options->input)) return convertMany(*options, context);
              PointCloud cloud;
              {
                ScopedStage stage(context.timing, "read");
                applySensorToRead(context, options->read);
                cloud = io::readCloud(options->input, options->read);
                if (!options->labels.empty())
                  io::applySemanticKittiLabels(
                      cloud, io::readSemanticKittiLabels(options->labels, (long long)cloud.size()), true);
              }
              context.timing.points = cloud.size();
              ScopedStage stage(context.timing, "write");
              if (io::formatFromPath(options->output) == io::CloudFormat::Unknown)
                throw UsageError(options->output +
                                 ": unknown output type (expected .bin .pcd .ply .las .xyz .txt .csv)");
              io::writeCloud(cloud, options->output, options->write);
              if (!options->outputLabels.empty())
                io::writeSemanticKittiLabels(options->outputLabels, io::semanticKittiLabelsFromCloud(cloud));
              return 0;
            };
          }};
}

}  // namespace sieve::cli

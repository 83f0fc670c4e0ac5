// sieve convert IN OUT: any reader to any writer, keeping every field and label the output can represent.
#include <CLI/CLI.hpp>

#include "cli.h"
#include "core/errors.h"
#include "core/timing.h"

namespace sieve::cli {

namespace {
struct ConvertOptions {
  std::string input, output, labels, outputLabels;
  io::ReadOptions read;
  io::WriteOptions write;
};
}  // namespace

CommandSpec convertCommand() {
  return {"convert", "Convert a scan between formats (bin, pcd, ply, las, xyz), keeping fields and labels",
          [](CLI::App& app) -> CommandRunner {
            auto options = std::make_shared<ConvertOptions>();
            app.add_option("input", options->input, "Input scan")->required();
            app.add_option("output", options->output, "Output scan; the format follows the extension")
                ->required();
            app.add_option("--labels", options->labels,
                           "SemanticKITTI .label file for the input (classes and instances)");
            app.add_option("--output-labels", options->outputLabels,
                           "Also write classification/segment as a .label file");
            addReadOptions(app, options->read);
            addWriteOptions(app, options->write);
            return [options](Context& context) {
              PointCloud cloud;
              {
                ScopedStage stage(context.timing, "read");
                cloud = io::readCloud(options->input, options->read);
                if (!options->labels.empty())
                  io::applySemanticKittiLabels(
                      cloud, io::readSemanticKittiLabels(options->labels, (long long)cloud.size()));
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

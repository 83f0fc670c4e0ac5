// sieve classify INPUT... -o OUT: segment sets and map folders classified against a template library ([B]
// §3-4; src/classify), and sieve templates build (the library from labelled sets). Parsing only.
#include <CLI/CLI.hpp>
#include <thread>

#include "classify/batch_classification.h"
#include "classify/classification_report.h"
#include "classify/template_library.h"
#include "cli.h"
#include "core/log.h"

namespace sieve::cli {

namespace {

struct ClassifyOptions {
  std::vector<std::string> inputs;
  std::string output, templates, method = "icp", labels;
  ClassifyParams params;
  TemplateLibraryParams library;
  int threads = 0;
};

int threadCount(int requested) {
  return requested > 0 ? requested : int(std::max(1u, std::thread::hardware_concurrency()));
}

}  // namespace

void addClassifyRunOptions(CLI::App& app, std::string& templates, int& threads) {
  app.add_option("--templates", templates,
                 "Template library (a segment set with every class; default: the shipped templates/default)");
  app.add_option("--threads", threads, "Segments classified at once (0: every core)")
      ->check(CLI::Range(0, 256))
      ->capture_default_str();
}

CommandSpec classifyCommand() {
  return {
      "classify",
      "Classify segment sets or map folders against templates ([B] §3-4): results.csv per input, a batch "
      "report, map folders updated in place",
      [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<ClassifyOptions>();
        app.option_defaults()->group("Input and output");
        app.add_option("input", o->inputs, "Segment sets (labels.csv + one file per segment) or map folders")
            ->required();
        app.add_option("-o,--output", o->output, "Folder of the results and the report (replaced as a whole)")
            ->required();
        app.option_defaults()->group("Classification");
        app.add_option("--method", o->method, "icp (template ICP), spin (spin images + KNN) or pca")
            ->check(CLI::IsMember({"icp", "spin", "pca"}))
            ->capture_default_str();
        app.add_option("--knn-k", o->params.k, "K of the KNN methods")
            ->check(CLI::Range(1, 100000))
            ->capture_default_str();
        addClassifyRunOptions(app, o->templates, o->threads);
        addClassifyOptions(app, o->params);
        return [o](Context& context) {
          checkClassifyOutputTarget(o->output, o->inputs);
          o->params.threads = threadCount(o->threads);
          ClassifyBatch batch;
          {
            ScopedStage stage(context.timing, "classify");
            batch = classifyBatch(o->inputs, o->templates, classifyMethodFromName(o->method), o->params);
          }
          {
            ScopedStage stage(context.timing, "write");
            writeClassifyOutput(batch, o->output);
          }
          for (const auto& in : batch.inputs) logInfo(in.input + ": " + classCountsText(in.predictions));
          logInfo("results and report in " + o->output);
          return 0;
        };
      }};
}

CommandSpec templatesCommand() {
  return {
      "templates", "Template libraries for classification", [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<ClassifyOptions>();
        app.require_subcommand(1);
        CLI::App* build = app.add_subcommand(
            "build", "A template library from labelled segment sets or map folders mapped with --truth");
        build->add_option("--segments", o->inputs, "Labelled segment sets or map folders (several allowed)")
            ->required();
        build->add_option("--labels", o->labels,
                          "The sets' table of classes (default: labels.csv; a map folder's truth.csv)");
        build->add_option("-o,--output", o->output, "The library folder to write")->required();
        build
            ->add_option("--min-template-points", o->library.minPoints,
                         "Segments with fewer points (after thinning) are left out")
            ->check(CLI::Range(1, 100000000))
            ->capture_default_str();
        build
            ->add_option("--template-voxel", o->library.voxel,
                         "m: templates keep one point per voxel (0: all)")
            ->check(CLI::Range(0.0, 10.0))
            ->capture_default_str();
        build
            ->add_option("--max-template-points", o->library.maxPoints,
                         "Larger templates are thinned further, 1.25 x the voxel at a time (0: no limit)")
            ->check(CLI::Range(0, 100000000))
            ->capture_default_str();
        build
            ->add_option("--max-per-class", o->library.maxPerClass,
                         "At most this many templates of a class, spread over sizes (0: all)")
            ->check(CLI::Range(0, 100000000))
            ->capture_default_str();
        return [o](Context& context) {
          ScopedStage stage(context.timing, "templates");
          const auto summary = buildTemplateLibrary(o->inputs, o->labels, o->library, o->output);
          logInfo(toText(summary, o->output));
          return 0;
        };
      }};
}

}  // namespace sieve::cli

// sieve evaluate ground|poses|segments: scores against the truth (issue 3).
#include <CLI/CLI.hpp>
#include <cstdio>

#include "cli.h"
#include "core/timing.h"
#include "eval/evaluate.h"

namespace sieve::cli {

namespace {
struct EvaluateOptions {
  std::string predicted, truth, protocol = "auto";
  bool json = false;
};

void addPair(CLI::App& sub, EvaluateOptions& o, const char* what) {
  sub.add_option("--pred", o.predicted, std::string("Predicted ") + what + " (file or folder)")->required();
  sub.add_option("--truth", o.truth, "Truth (file or folder; folders pair by file name)")->required();
  sub.add_flag("--json", o.json, "JSON instead of a table");
}
}  // namespace

CommandSpec evaluateCommand() {
  return {
      "evaluate", "Score ground, poses or segments against the truth", [](CLI::App& app) -> CommandRunner {
        auto o = std::make_shared<EvaluateOptions>();
        app.require_subcommand(1);
        CLI::App* ground =
            app.add_subcommand("ground", "Ground precision, recall, F1, IoU, accuracy, total error, kappa");
        addPair(*ground, *o, "labelled clouds (classification 2 = ground)");
        ground->add_option("--protocol", o->protocol, "exact, patchworkpp, patchwork or auto")
            ->check(CLI::IsMember({"auto", "exact", "patchworkpp", "patchwork"}))
            ->capture_default_str();
        CLI::App* poses = app.add_subcommand("poses", "ATE and relative translation/rotation errors");
        addPair(*poses, *o, "pose file (KITTI, TUM or 4x4)");
        CLI::App* segments =
            app.add_subcommand("segments", "Per-instance IoU and adjusted Rand index of segments");
        addPair(*segments, *o, "clouds with a segment field");
        return [o, ground, poses](Context& context) {
          ScopedStage stage(context.timing, "evaluate");
          std::string text;
          if (ground->parsed()) {
            auto report = eval::evaluateGround(o->predicted, o->truth, o->protocol);
            text = o->json ? eval::toJson(report) + "\n" : eval::toText(report);
          } else if (poses->parsed()) {
            auto errors = eval::evaluatePoseFiles(o->predicted, o->truth);
            text = o->json ? eval::toJson(errors) + "\n" : eval::toText(errors);
          } else {
            auto report = eval::evaluateSegmentFiles(o->predicted, o->truth);
            text = o->json ? eval::toJson(report) + "\n" : eval::toText(report);
          }
          std::fputs(text.c_str(), stdout);
          return 0;
        };
      }};
}

}  // namespace sieve::cli

// sieve report MAPDIR... -o report.html: the mission page of one or many map folders (src/report,
// docs/report.md). Parsing only.
#include <CLI/CLI.hpp>
#include <filesystem>

#include "cli.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/timing.h"
#include "report/mission_report.h"

namespace sieve::cli {

namespace {

struct ReportOptions {
  std::vector<std::string> maps;
  std::string output;
  double pictureScale = 0.2;
};

}  // namespace

CommandSpec reportCommand() {
  return {"report", "A self-contained HTML mission report (and report.json) of one or many map folders",
          [](CLI::App& app) -> CommandRunner {
            auto o = std::make_shared<ReportOptions>();
            app.option_defaults()->group("Input and output");
            app.add_option("maps", o->maps, "Map folders (sieve map); one section each and the totals")
                ->required();
            app.add_option("-o,--output", o->output, "The page to write (report.json is written beside it)")
                ->required();
            app.option_defaults()->group("Pictures");
            app.add_option("--picture-scale", o->pictureScale,
                           "m per pixel of the map pictures (0: automatic)")
                ->check(CLI::Range(0.0, 100.0))
                ->capture_default_str();
            return [o](Context& context) {
              if (std::filesystem::is_directory(o->output))
                throw UsageError(o->output + ": is a folder; give the report's file name (report.html)");
              MissionReportFiles report;
              {
                ScopedStage stage(context.timing, "report");
                report = buildMissionReport(o->maps, o->pictureScale);
                writeMissionReport(report, o->output);
              }
              logInfo(o->output + ": " + std::to_string(report.maps) + " map folder(s)");
              return 0;
            };
          }};
}

}  // namespace sieve::cli

// sieve: LiDAR logs to labelled 3D maps. Exit status (README): 0 success, 2 bad usage or unusable
// input, 1 internal error.
#include <malloc.h>
#include <CLI/CLI.hpp>
#include <chrono>
#include <cstdio>
#include <optional>
#include <utility>
#include <vector>

#include "cli.h"
#include "core/errors.h"
#include "core/log.h"
#include "core/memory_limit.h"

namespace {

// The selected command and the dotted path of its config table ("ground", "evaluate.ground").
CLI::App* selectedCommand(CLI::App& root, std::string& path) {
  CLI::App* app = &root;
  path.clear();
  while (true) {
    auto subs = app->get_subcommands();
    if (subs.empty()) break;
    app = subs.front();
    path += (path.empty() ? "" : ".") + app->get_name();
  }
  return app == &root ? nullptr : app;
}

using Runners = std::vector<std::pair<CLI::App*, sieve::cli::CommandRunner>>;

// The global options (before the command) and every command with its runner.
void addCommands(CLI::App& root, sieve::cli::Context& context, Runners& runners) {
  using namespace sieve;
  root.set_version_flag("--version", "sieve " SIEVE_VERSION);
  root.require_subcommand(1);
  root.fallthrough();
  root.add_option("--config", context.global.configFile, "TOML config file (keys = long option names)");
  root.add_option("--sensor", context.global.sensor, "Sensor preset NAME (in configs/) or a preset FILE");
  root.add_flag("-v,--verbose", context.global.verbose, "More messages");
  root.add_flag("-q,--quiet", context.global.quiet, "Only errors");
  root.add_flag("--timing", context.global.timing, "Print stage timings as JSON, the last line of stderr");
  root.add_option("--max-memory", context.global.maxMemory,
                  "Memory a run may use (512M, 4G; default 0: the machine's): a file or map that would need "
                  "more fails with one line instead of being killed");
  for (auto& spec : cli::allCommands()) {
    CLI::App* sub = root.add_subcommand(spec.name, spec.description);
    runners.emplace_back(sub, spec.setup(*sub));
  }
  // `sieve defaults`: every option of every command with its default, as a config file (configs/defaults.toml
  // is its output; a test keeps the two equal).
  CLI::App* defaults = root.add_subcommand(
      "defaults", "Print every option of every command with its default, as a TOML config file");
  runners.emplace_back(defaults, [&root, defaults](cli::Context&) {
    std::fputs(cli::defaultsToml(root, {defaults}).c_str(), stdout);
    return 0;
  });
  // `sieve presets`: the sensor presets, one line each (what --sensor takes, and what detection picks from).
  CLI::App* presets = root.add_subcommand(
      "presets",
      "List the sensor presets (--sensor NAME): what sensor, its beams and the ground method each takes");
  runners.emplace_back(presets, [](cli::Context&) {
    for (const sieve::SensorModel& preset : sieve::loadAllSensorPresets())
      std::printf("%s\n", sieve::describePreset(preset).c_str());
    return 0;
  });
}

// A config file may name the sensor and the memory limit too (below the command line): the command's table
// first, then the top level.
void pickFromConfig(const sieve::ConfigFile* config, const std::string& commandPath, const char* key,
                    std::string& value) {
  if (!value.empty() || !config) return;
  auto pick = [&](const sieve::ConfigTable& table) {
    auto it = table.find(key);
    if (it != table.end() && !it->second.items.empty()) value = it->second.items[0];
  };
  auto table = config->tables.find(commandPath);
  if (table != config->tables.end()) pick(table->second);
  if (value.empty()) pick(config->topLevel);
}

// After parsing: verbosity, the config file, the memory limit, the preset, the configuration of the
// command's options, then the command itself. Returns its exit status.
int runCommand(CLI::App& root, sieve::cli::Context& context, const Runners& runners,
               std::chrono::steady_clock::time_point start) {
  using namespace sieve;
  setVerbosity(context.global.quiet     ? Verbosity::Quiet
               : context.global.verbose ? Verbosity::Verbose
                                        : Verbosity::Normal);
  std::string commandPath;
  CLI::App* command = selectedCommand(root, commandPath);
  if (!command) throw UsageError("no command given");
  std::optional<ConfigFile> config;
  if (!context.global.configFile.empty()) config = loadConfigFile(context.global.configFile);
  pickFromConfig(config ? &*config : nullptr, commandPath, "sensor", context.global.sensor);
  pickFromConfig(config ? &*config : nullptr, commandPath, "max-memory", context.global.maxMemory);
  if (!context.global.maxMemory.empty()) setMemoryLimit(parseByteSize(context.global.maxMemory));
  if (!context.global.sensor.empty()) context.sensor = loadSensorPreset(context.global.sensor);
  cli::applyConfiguration(root, *command, commandPath, config ? &*config : nullptr,
                          context.sensor ? &*context.sensor : nullptr);
  context.timing.command = commandPath;
  int status = 1;
  for (auto& [app, run] : runners)
    if (app == command || command->get_parent() == app) status = run(context);
  if (context.global.timing) {
    context.timing.totalSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%s\n", context.timing.toJson().c_str());
  }
  return status;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sieve;
  const auto start = std::chrono::steady_clock::now();
  // Frame after frame the same large buffers are allocated and freed. By default glibc maps each one afresh
  // or trims it back to the kernel, and on this kind of VM every first touch of a page costs a fault
  // (measured: a 2 MB KITTI frame read went from 0.5 ms to 13 ms when its buffers were faulted in anew). Keep
  // them.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  cli::Context context;
  CLI::App root{"Sieve: raw LiDAR scans and logs to ground, objects and labelled 3D maps.", "sieve"};
  Runners runners;
  addCommands(root, context, runners);
  try {
    root.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return root.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return root.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "sieve: %s\n", e.what());
    std::fprintf(stderr, "Run with --help for more information.\n");
    return 2;
  }
  try {
    return runCommand(root, context, runners, start);
  } catch (const InputError& e) {
    std::fprintf(stderr, "sieve: %s\n", e.what());
    return 2;
  } catch (const UsageError& e) {
    std::fprintf(stderr, "sieve: %s\n", e.what());
    return 2;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "sieve: out of memory\n");
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sieve: internal error: %s\n", e.what());
    return 1;
  }
}

// The command-line layer shared by every subcommand: global options, config files and sensor presets
// (README "Exit status"), and the option groups several commands share. Only parsing lives in apps/; the work
// is in src/.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "classify/classifier.h"
#include "core/config.h"
#include "core/parameters.h"
#include "core/partial_folder.h"
#include "core/timing.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "io/cloud_io.h"
#include "io/scan_source.h"

namespace CLI {
class App;
}

namespace sieve::cli {

struct GlobalOptions {
  std::string configFile;
  std::string sensor;     // NAME or FILE, empty = detect
  std::string maxMemory;  // a size (512M, 4G), empty or 0 = the machine's memory
  bool verbose = false;
  bool quiet = false;
  bool timing = false;
};

// What a running command may use: the global options, the preset chosen with --sensor (if any) and the
// timing record printed by --timing.
struct Context {
  GlobalOptions global;
  std::optional<SensorModel> sensor;
  RunTiming timing;
};

// A subcommand registers its options on `app` and returns the function that runs it (exit status).
using CommandRunner = std::function<int(Context&)>;
using CommandSetup = std::function<CommandRunner(CLI::App& app)>;

struct CommandSpec {
  std::string name;
  std::string description;
  CommandSetup setup;
};

// Every subcommand, in the order `sieve --help` lists them.
std::vector<CommandSpec> allCommands();

// Option groups shared by commands that read or write scans.
void addReadOptions(CLI::App& app, io::ReadOptions& options);
void addWriteOptions(CLI::App& app, io::WriteOptions& options);
// The Velodyne model of .pcap logs follows --sensor when it names one (hdl32e, vlp16, vlp32c, hdl64e,
// vls128).
void applySensorToRead(const Context& context, io::ReadOptions& options);

// A stage's parameter list (core/parameters.h) as options: --NAME bound to its field, its range checked, its
// default shown, under its heading (or the app's current one).
void addParameters(CLI::App& app, const ParameterList& parameters);
// Classification's options (`classify`, `evaluate classify`, `map`): template ICP, spin images, KNN.
void addClassifyOptions(CLI::App& app, ClassifyParams& params);
// --templates and --threads of the commands that classify (`classify`, `map`).
void addClassifyRunOptions(CLI::App& app, std::string& templates, int& threads);
// The column method's inputs that come from the sensor preset (the station of the scan links).
void applySensorToColumns(const Context& context, ColumnGroundParams& params);

// Applies config-file keys (then preset method keys) to the options of the selected subcommand that were not
// given on the command line. Throws UsageError naming an unknown key.
void applyConfiguration(CLI::App& root, CLI::App& command, const std::string& commandPath,
                        const ConfigFile* config, const SensorModel* preset);
// The preset's [commandPath] keys alone, onto the options still unset: for a sensor detected from the data
// after the command line was read.
void applyPresetTable(CLI::App& command, const std::string& commandPath, const SensorModel& preset);

// The preset a scan fits (the library's detectSensorPreset, range/scan_structure.h), with its
// [commandPath] values applied as if it had been named (the command line and a config file still win); none
// when no preset fits.
std::optional<SensorModel> detectAndApplyPreset(const PointCloud& cloud, const std::string& file,
                                                CLI::App& command, const std::string& commandPath);

// Every long option of every subcommand of `root` (except those in `skip`) with its default value and help
// text, as TOML tables named like config tables ("ground", "evaluate.ground"); options without a default
// (paths) are left out.
std::string defaultsToml(CLI::App& root, const std::vector<const CLI::App*>& skip);

// Expands folders into their scan files (sorted; non-scan files are skipped with a warning, counted in
// *skipped) and list files (.lst: one path per line, relative to the list) into the files they name.
std::vector<std::string> expandInputs(const std::vector<std::string>& inputs, std::size_t* skipped = nullptr);
// Whether an input names many scans (a folder, or a Velodyne log of many turns): outputs then go to a folder.
bool holdsManyScans(const std::string& input);
// How many scans the files hold, for progress bars: 0 (unknown) when a Velodyne log is among them.
std::size_t knownScanCount(const std::vector<std::string>& files);
// From here on, SIGINT and SIGTERM print `message` and end the process at once (exit 128 + signal), as
// SIGKILL would: a map build's checkpoint is whole after every scan, so nothing is gained by unwinding.
void exitOnInterrupt(const std::string& message);

// The scans of a command, one at a time, each read timed as "read". The first is read on construction, so a
// bad input is named before any output is made; then openOutputFolder() checks and makes the folder of a
// command over many scans (io::checkScanOutputFolder), written as OUT.partial and renamed by commit().
class ScanRun {
 public:
  ScanRun(const std::vector<std::string>& files, const io::ReadOptions& read, RunTiming& timing);
  bool have() const { return have_; }
  io::ScanItem& item() { return item_; }
  void next();
  void openOutputFolder(const std::string& input, const std::string& output,
                        const std::vector<std::string>& extensions);
  // Where a scan's output goes: OUT itself, or NAME.EXT in the output folder when there is one.
  std::string outputFor(const std::string& output, const std::string& extension) const;
  std::string inOutputFolder(const std::string& name) const;  // a file of the (partial) output folder
  void commit();

 private:
  io::ScanSource source_;
  io::ScanItem item_;
  RunTiming& timing_;
  bool have_ = false;
  std::optional<PartialFolder> folder_;
};

}  // namespace sieve::cli

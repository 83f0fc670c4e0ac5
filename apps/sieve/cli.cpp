#include "cli.h"

#include <signal.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <type_traits>
#include <variant>

#include "core/atomic_file.h"
#include "core/errors.h"
#include "core/log.h"
#include "io/io_parameters.h"
#include "io/poses.h"
#include "range/scan_structure.h"

namespace sieve::cli {

CommandSpec infoCommand();
CommandSpec convertCommand();
CommandSpec simulateCommand();
CommandSpec evaluateCommand();
CommandSpec groundCommand();
CommandSpec segmentCommand();
CommandSpec mapCommand();
CommandSpec classifyCommand();
CommandSpec templatesCommand();
CommandSpec exportCommand();
CommandSpec planCommand();
CommandSpec reportCommand();

std::vector<CommandSpec> allCommands() {
  return {infoCommand(),    convertCommand(), simulateCommand(), groundCommand(),
          segmentCommand(), mapCommand(),     classifyCommand(), templatesCommand(),
          exportCommand(),  planCommand(),    reportCommand(),   evaluateCommand()};
}

void addReadOptions(CLI::App& app, io::ReadOptions& options) {
  addParameters(app, io::readParameters(options));
}

void addClassifyOptions(CLI::App& app, ClassifyParams& p) {
  addParameters(app, classifyParameters(p));
}

namespace {

// One parameter as an option: bound to its field, its range or choices checked, its default shown.
CLI::Option* addParameterOption(CLI::App& app, const Parameter& p) {
  const std::string flag = "--" + p.name;
  return std::visit(
      [&](auto& field) -> CLI::Option* {
        using F = std::decay_t<decltype(field)>;
        if constexpr (std::is_same_v<F, ChoiceAccess>) {
          return app.add_option_function<std::string>(flag, field.set, p.description)
              ->check(CLI::IsMember(p.choices))
              ->default_str(field.get());
        } else if constexpr (std::is_same_v<F, bool*>) {
          if (p.negatable) return app.add_flag(flag + ",!--no-" + p.name, *field, p.description);
          return app.add_flag(flag, *field, p.description);
        } else {
          CLI::Option* o = app.add_option(flag, *field, p.description);
          using T = std::remove_pointer_t<F>;
          // An empty list has no default to show (nor to write into defaults.toml).
          if constexpr (std::is_same_v<T, std::vector<std::string>>) {
            if (!field->empty()) o->capture_default_str();
          } else {
            o->capture_default_str();
          }
          if constexpr (std::is_same_v<T, std::vector<double>>) o->delimiter(',');
          if constexpr (std::is_same_v<T, std::vector<std::string>>) {
            if (p.choices.empty()) o->delimiter(',');  // names; choices are given one after another
          }
          if constexpr (std::is_same_v<T, std::string> || std::is_same_v<T, std::vector<std::string>>) {
            if (!p.choices.empty()) o->check(CLI::IsMember(p.choices));
          } else if constexpr (std::is_same_v<T, char>) {
            // One character: CLI11 takes any.
          } else if constexpr (std::is_integral_v<T>) {
            if (!p.choices.empty())
              o->check(CLI::IsMember(p.choices));
            else if (p.max <= double(std::numeric_limits<int>::max()))
              o->check(CLI::Range(int(p.min), int(p.max)));
            else if (std::is_unsigned_v<T> && !p.wholeTomlRange)
              o->check(CLI::Range(std::uint64_t(p.min), std::uint64_t(p.max)));
          } else if (std::isfinite(p.min) && std::isfinite(p.max)) {
            o->check(CLI::Range(p.min, p.max));
          }
          return o;
        }
      },
      p.field);
}

}  // namespace

namespace {

// The parameter lists behind each command's options (addParameters). A config file's or a preset's value for
// one of them is set by the library's parser (ParameterList::set), the one a library caller's configuration
// goes through too (core/parameters.h: configureParameters); CLI11 parses the command line. One command line
// per process, so one registry.
struct ListedParameters {
  std::vector<ParameterList> lists;
  std::set<std::string> setFromFiles;  // keys a config file or a preset has set through a list
};

std::map<const CLI::App*, ListedParameters>& listedParameters() {
  static std::map<const CLI::App*, ListedParameters> registry;
  return registry;
}

// The list holding `app`'s option --NAME, or null when it is not a listed parameter.
const ParameterList* listHolding(const CLI::App& app, const std::string& name) {
  auto listed = listedParameters().find(&app);
  if (listed == listedParameters().end()) return nullptr;
  for (const ParameterList& list : listed->second.lists)
    if (list.find(name)) return &list;
  return nullptr;
}

const Parameter* listedParameter(const CLI::App& app, const std::string& name) {
  const ParameterList* list = listHolding(app, name);
  return list ? list->find(name) : nullptr;
}

}  // namespace

void addParameters(CLI::App& app, const ParameterList& parameters) {
  listedParameters()[&app].lists.push_back(parameters);
  for (const Parameter& p : parameters.parameters()) {
    CLI::Option* option = addParameterOption(app, p);
    if (!p.group.empty()) option->group(p.group);
    if (p.onSet) option->each([onSet = p.onSet](const std::string&) { onSet(); });
  }
}

void applySensorToRead(const Context& context, io::ReadOptions& options) {
  if (context.sensor) options.velodyne.model = velodyne::modelFromName(context.sensor->name);
}

void addWriteOptions(CLI::App& app, io::WriteOptions& options) {
  addParameters(app, io::writeParameters(options));
}

namespace {

CLI::Option* findLongOption(CLI::App& app, const std::string& key) {
  for (CLI::Option* option : app.get_options())
    for (const auto& name : option->get_lnames())
      if (name == key) return option;
  return nullptr;
}

// True when some subcommand (at any depth) or the root has --key.
bool anyCommandHas(CLI::App& app, const std::string& key) {
  if (findLongOption(app, key)) return true;
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
    if (anyCommandHas(*sub, key)) return true;
  return false;
}

CLI::App* commandByPath(CLI::App& root, const std::string& dotted) {
  CLI::App* app = &root;
  std::size_t start = 0;
  while (start <= dotted.size()) {
    std::size_t dot = dotted.find('.', start);
    std::string part = dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    CLI::App* next = nullptr;
    for (CLI::App* sub : app->get_subcommands([](CLI::App*) { return true; }))
      if (sub->get_name() == part) next = sub;
    if (!next) return nullptr;
    app = next;
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  return app;
}

// Sets an option of `owner` that the command line (or a higher layer) left unset: through its parameter list
// when a stage lists it, else through CLI11.
void setIfUnset(CLI::App& owner, CLI::Option& option, const ConfigValue& value, const std::string& origin,
                const std::string& key) {
  if (option.count() > 0) return;
  if (const ParameterList* list = listHolding(owner, key)) {
    if (listedParameters()[&owner].setFromFiles.insert(key).second) list->set(key, value, origin);
    return;
  }
  try {
    option.clear();
    for (const auto& item : value.items) option.add_result(item);
    option.run_callback();
  } catch (const CLI::Error& e) {
    throw UsageError(origin + ": key '" + key + "': " + e.what());
  }
}

}  // namespace

void applyConfiguration(CLI::App& root, CLI::App& command, const std::string& commandPath,
                        const ConfigFile* config, const SensorModel* preset) {
  std::vector<std::pair<std::string, const ConfigValue*>> fromConfig;
  if (config) {
    // Every key of the file is checked, not only those this command uses, so a typo never goes unnoticed.
    for (const auto& [key, value] : config->topLevel) {
      if (key == "config") throw UsageError(config->path + ": key 'config' cannot be set in a config file");
      if (!anyCommandHas(root, key)) throw UsageError(config->path + ": unknown key '" + key + "'");
    }
    for (const auto& [table, keys] : config->tables) {
      CLI::App* target = commandByPath(root, table);
      if (!target) throw UsageError(config->path + ": unknown table [" + table + "] (no such command)");
      for (const auto& [key, value] : keys)
        if (!findLongOption(*target, key) && !findLongOption(root, key))
          throw UsageError(config->path + ": unknown key '" + key + "' in [" + table + "]");
    }
    // The command's own table wins over top-level keys.
    auto table = config->tables.find(commandPath);
    if (table != config->tables.end())
      for (const auto& [key, value] : table->second) fromConfig.emplace_back(key, &value);
    for (const auto& [key, value] : config->topLevel) fromConfig.emplace_back(key, &value);
  }
  for (const auto& [key, value] : fromConfig) {
    CLI::App* owner = &command;
    CLI::Option* option = findLongOption(command, key);
    if (!option) option = findLongOption(*(owner = &root), key);
    if (option) setIfUnset(*owner, *option, *value, config->path, key);
  }
  if (preset) applyPresetTable(command, commandPath, *preset);
}

std::optional<SensorModel> detectAndApplyPreset(const PointCloud& cloud, const std::string& file,
                                                CLI::App& command, const std::string& commandPath) {
  std::optional<SensorModel> preset = detectSensorPreset(cloud, file);
  if (preset) applyPresetTable(command, commandPath, *preset);
  return preset;
}

void applyPresetTable(CLI::App& command, const std::string& commandPath, const SensorModel& preset) {
  RangeGroundParams rangeGround;
  const ParameterList rangeGroundList = rangeGroundParameters(rangeGround);
  auto fromGround = [&](const std::string& key) { return rangeGroundList.find(key) != nullptr; };
  for (const PresetSetting& setting : presetSettings(preset, commandPath, fromGround)) {
    CLI::Option* option = findLongOption(command, setting.key);
    if (!option && setting.ownTable)
      throw UsageError(preset.sourcePath + ": unknown key '" + setting.key + "' in [" + commandPath + "]");
    if (option) setIfUnset(command, *option, *setting.value, preset.sourcePath, setting.key);
  }
}

namespace {

// A list of scans (.lst): one path per line, relative to the list's folder; blank lines and # comments
// skipped.
std::vector<std::string> readScanList(const std::string& list) {
  namespace fs = std::filesystem;
  const std::string text = readWholeFile(list);
  std::vector<std::string> files;
  std::size_t pos = 0, line = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string entry = text.substr(pos, end - pos);
    pos = end + 1;
    ++line;
    if (entry.find('#') != std::string::npos) entry = entry.substr(0, entry.find('#'));
    while (!entry.empty() && std::isspace(static_cast<unsigned char>(entry.back()))) entry.pop_back();
    std::size_t first = 0;
    while (first < entry.size() && std::isspace(static_cast<unsigned char>(entry[first]))) ++first;
    entry = entry.substr(first);
    if (entry.empty()) continue;
    fs::path path(entry);
    if (path.is_relative()) path = fs::path(list).parent_path() / path;
    std::error_code ec;
    if (!fs::is_regular_file(path, ec))
      throw InputError(list, "line " + std::to_string(line) + ": " + path.string() + " is not a file");
    if (io::formatFromPath(path.string()) == io::CloudFormat::Unknown)
      throw InputError(list, "line " + std::to_string(line) + ": " + path.string() + " is not a scan file");
    files.push_back(path.string());
  }
  if (files.empty()) throw InputError(list, "lists no scan");
  return files;
}

}  // namespace

std::vector<std::string> expandInputs(const std::vector<std::string>& inputs, std::size_t* skipped) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  for (const auto& input : inputs) {
    std::error_code ec;
    if (fs::path(input).extension() == ".lst" && !fs::is_directory(input, ec)) {
      const auto listed = readScanList(input);
      files.insert(files.end(), listed.begin(), listed.end());
      continue;
    }
    if (!fs::is_directory(input, ec)) {
      if (!fs::exists(input, ec)) throw InputError(input, "no such file or folder");
      files.push_back(input);
      continue;
    }
    std::vector<std::string> found;
    for (const auto& entry : fs::directory_iterator(input, ec)) {
      if (!entry.is_regular_file(ec)) continue;
      std::string path = entry.path().string();
      // What is not a scan is skipped with a warning and counted, never read as one: label files beside
      // their scans silently; a KITTI pose file (.txt like an ASCII cloud); a LAZ, which Sieve cannot read.
      std::string why;
      const std::string ext = entry.path().extension().string();
      if (io::formatFromPath(path) == io::CloudFormat::Unknown)
        why = ext == ".label" ? "" : "not a scan file";
      else if (ext == ".laz" || ext == ".LAZ")
        why = "LAZ (compressed LAS) is not supported: decompress it to .las (laszip, pdal translate)";
      else if (io::formatFromPath(path) == io::CloudFormat::Xyz && io::looksLikeKittiPoses(path))
        why = "a pose file (12 numbers per line), not a cloud";
      else {
        found.push_back(path);
        continue;
      }
      if (!why.empty()) {
        logWarning(path + ": " + why + ", skipped");
        if (skipped) ++*skipped;
      }
    }
    std::sort(found.begin(), found.end());
    if (found.empty()) throw InputError(input, "folder holds no scan files");
    files.insert(files.end(), found.begin(), found.end());
  }
  return files;
}

ScanRun::ScanRun(const std::vector<std::string>& files, const io::ReadOptions& read, RunTiming& timing)
    : source_(files, read), timing_(timing) {
  next();
}

void ScanRun::next() {
  ScopedStage stage(timing_, "read");
  have_ = source_.next(item_);
}

void ScanRun::openOutputFolder(const std::string& input, const std::string& output,
                               const std::vector<std::string>& extensions) {
  io::checkScanOutputFolder(input, output, extensions);
  folder_.emplace(output);
}

std::string ScanRun::outputFor(const std::string& output, const std::string& extension) const {
  return folder_ ? inOutputFolder(item_.name + extension) : output;
}

std::string ScanRun::inOutputFolder(const std::string& name) const {
  if (!folder_) throw std::logic_error("ScanRun::inOutputFolder before openOutputFolder");
  return (std::filesystem::path(folder_->path()) / name).string();
}

void ScanRun::commit() {
  if (folder_) folder_->commit();
}

bool holdsManyScans(const std::string& input) {
  std::error_code ec;
  return std::filesystem::is_directory(input, ec) || io::formatFromPath(input) == io::CloudFormat::Pcap ||
         std::filesystem::path(input).extension() == ".lst";
}

std::size_t knownScanCount(const std::vector<std::string>& files) {
  for (const auto& f : files)
    if (io::formatFromPath(f) == io::CloudFormat::Pcap || io::formatFromPath(f) == io::CloudFormat::Ptx)
      return 0;
  return files.size();
}

namespace {

void collectDefaults(const CLI::App& app, const std::string& path, std::string& out) {
  std::string table;
  for (const CLI::Option* option : app.get_options()) {
    if (option->get_lnames().empty()) continue;
    const std::string name = option->get_lnames().front();
    if (name == "help") continue;
    const bool flag = option->get_expected_min() == 0;
    std::string value = option->get_default_str();
    // A listed flag's default is its field's: CLI11's default text of a negatable flag (--self-hits, on by
    // default) reads false.
    if (const Parameter* p = listedParameter(app, name); p && flag) value = currentValue(*p);
    if (!flag && value.empty()) continue;  // a path or a list without a default: nothing to set
    table += name + " = " + tomlValueText(value, flag) + "  # " + option->get_description() + "\n";
  }
  if (!table.empty()) out += "\n[" + path + "]\n" + table;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    collectDefaults(*sub, path + "." + sub->get_name(), out);
}

}  // namespace

std::string defaultsToml(CLI::App& root, const std::vector<const CLI::App*>& skip) {
  std::string out =
      "# Every option of every Sieve command with its default (`sieve defaults` writes this file; a test "
      "keeps it\n"
      "# current). Keys are the long option names; tables are the commands. Units are in the comments. Copy "
      "the\n"
      "# lines you change into your own file and pass it with --config.\n";
  for (const CLI::App* sub : root.get_subcommands([](const CLI::App*) { return true; })) {
    if (std::find(skip.begin(), skip.end(), sub) != skip.end()) continue;
    collectDefaults(*sub, sub->get_name(), out);
  }
  return out;
}

namespace {

char interruptMessage[1024];
std::size_t interruptLength = 0;

extern "C" void exitOnSignal(int signal) {
  // Only async-signal-safe calls here.
  if (interruptLength) {
    const ssize_t written = ::write(STDERR_FILENO, interruptMessage, interruptLength);
    (void)written;
  }
  ::_exit(128 + signal);
}

}  // namespace

void exitOnInterrupt(const std::string& message) {
  const std::string line = message.substr(0, sizeof interruptMessage - 2) + "\n";
  std::memcpy(interruptMessage, line.data(), line.size());
  interruptLength = line.size();
  struct sigaction action {};
  action.sa_handler = exitOnSignal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

}  // namespace sieve::cli

#include "config.h"

#include <toml++/toml.h>
#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <set>
#include <sstream>

#include "errors.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

std::string scalarToString(const toml::node& node) {
  if (auto s = node.as_string()) return s->get();
  if (auto i = node.as_integer()) return std::to_string(i->get());
  if (auto f = node.as_floating_point()) {
    std::ostringstream out;
    out.precision(17);
    out << f->get();
    return out.str();
  }
  if (auto b = node.as_boolean()) return b->get() ? "true" : "false";
  return {};
}

ConfigValue toValue(const toml::node& node, const std::string& file, const std::string& key) {
  ConfigValue value;
  if (auto array = node.as_array()) {
    value.isArray = true;
    for (const auto& item : *array) {
      if (item.is_array() || item.is_table())
        throw InputError(file, "key '" + key + "': nested arrays are not supported");
      value.items.push_back(scalarToString(item));
    }
  } else {
    value.items.push_back(scalarToString(node));
  }
  return value;
}

void collect(const toml::table& table, const std::string& prefix, ConfigFile& out) {
  for (const auto& [key, node] : table) {
    std::string name(key.str());
    if (auto sub = node.as_table()) {
      collect(*sub, prefix.empty() ? name : prefix + "." + name, out);
      continue;
    }
    ConfigValue value = toValue(node, out.path, name);
    if (prefix.empty())
      out.topLevel[name] = value;
    else
      out.tables[prefix][name] = value;
  }
}

double toDouble(const ConfigValue& v, const std::string& file, const std::string& key) {
  if (v.isArray || v.items.size() != 1) throw InputError(file, "key '" + key + "' must be a number");
  char* end = nullptr;
  double d = std::strtod(v.items[0].c_str(), &end);
  if (end == v.items[0].c_str() || *end != '\0') throw InputError(file, "key '" + key + "' must be a number");
  if (!std::isfinite(d)) throw InputError(file, "key '" + key + "' must be a finite number");
  return d;
}

// A whole number in [lo, hi], checked before the conversion (a double beyond int's range is undefined
// behaviour to convert).
int toInt(const std::string& item, const std::string& file, const std::string& key, int lo, int hi) {
  const double d = toDouble(ConfigValue{{item}, false}, file, key);
  if (!(d >= lo && d <= hi) || d != std::floor(d))
    throw InputError(file, "key '" + key + "' must be a whole number between " + std::to_string(lo) +
                               " and " + std::to_string(hi) + ", not " + item);
  return int(d);
}

std::vector<double> toDoubles(const ConfigValue& v, const std::string& file, const std::string& key) {
  std::vector<double> out;
  for (const auto& item : v.items) out.push_back(toDouble(ConfigValue{{item}, false}, file, key));
  return out;
}

std::array<double, 3> toTriple(const ConfigValue& v, const std::string& file, const std::string& key) {
  auto values = toDoubles(v, file, key);
  if (values.size() != 3) throw InputError(file, "key '" + key + "' must be an array of 3 numbers");
  return {values[0], values[1], values[2]};
}

// Sets one [sensor] key of the model; the self-hit box's two corners are noted as they come.
void setSensorKey(SensorModel& model, const std::string& key, const ConfigValue& value,
                  const std::string& file, bool& hasMinBox, bool& hasMaxBox) {
  auto text = [&] {
    if (value.isArray || value.items.size() != 1)
      throw InputError(file, "key '" + key + "' must be a string");
    return value.items[0];
  };
  if (key == "name")
    model.name = text();
  else if (key == "description")
    model.description = text();
  else if (key == "kind")
    model.kind = text();
  else if (key == "point-order")
    model.pointOrder = text();
  else if (key == "rings") {
    if (value.isArray || value.items.size() != 1) throw InputError(file, "key 'rings' must be a number");
    model.rings = toInt(value.items[0], file, key, 0, 1024);
  } else if (key == "elevation-deg")
    model.elevationDeg = toDoubles(value, file, key);
  else if (key == "azimuth-direction") {
    std::string d = text();
    if (d != "clockwise" && d != "counter-clockwise")
      throw InputError(file, "azimuth-direction must be 'clockwise' or 'counter-clockwise'");
    model.azimuthClockwise = d == "clockwise";
  } else if (key == "min-range")
    model.minRange = toDouble(value, file, key);
  else if (key == "max-range")
    model.maxRange = toDouble(value, file, key);
  else if (key == "range-noise-sigma")
    model.rangeNoiseSigma = toDouble(value, file, key);
  else if (key == "mounting-height")
    model.mountingHeight = toDouble(value, file, key);
  else if (key == "extrinsic-translation")
    model.extrinsicTranslation = toTriple(value, file, key);
  else if (key == "extrinsic-rpy-deg")
    model.extrinsicRpyDeg = toTriple(value, file, key);
  else if (key == "self-hit-box-min") {
    model.selfHitMin = toTriple(value, file, key);
    hasMinBox = true;
  } else if (key == "self-hit-box-max") {
    model.selfHitMax = toTriple(value, file, key);
    hasMaxBox = true;
  } else if (key == "simulation-rates-hz")
    model.simulationRatesHz = toDoubles(value, file, key);
  else if (key == "simulation-columns") {
    for (const auto& item : value.items)
      model.simulationColumns.push_back(toInt(item, file, key, 16, 100000));
  } else if (key == "firing-offsets-us")
    model.firingOffsetsUs = toDoubles(value, file, key);
  else
    throw InputError(file, "unknown key '" + key + "' in [sensor]");
}

// The model's values against each other and their ranges, once every key is read.
void checkSensor(const SensorModel& model, const std::string& file, bool hasMinBox, bool hasMaxBox) {
  if (hasMinBox != hasMaxBox) throw InputError(file, "self-hit-box-min and self-hit-box-max go together");
  if (model.kind != "spinning" && model.kind != "terrestrial" && model.kind != "airborne")
    throw InputError(file, "kind must be spinning, terrestrial or airborne");
  if (model.elevationDeg.size() != std::size_t(model.rings))
    throw InputError(file, "elevation-deg has " + std::to_string(model.elevationDeg.size()) + " angles for " +
                               std::to_string(model.rings) + " rings");
  if (!std::is_sorted(model.elevationDeg.begin(), model.elevationDeg.end()))
    throw InputError(file, "elevation-deg must be ascending (ring 0 = lowest beam)");
  if (!(model.minRange >= 0 && model.maxRange > model.minRange && model.maxRange <= 1e5))
    throw InputError(file, "need 0 <= min-range < max-range <= 100000 m");
  for (double e : model.elevationDeg)
    if (!(e >= -90 && e <= 90)) throw InputError(file, "elevation-deg must lie in [-90, 90]");
  for (double rate : model.simulationRatesHz)
    if (!(rate > 0 && rate <= 1000)) throw InputError(file, "simulation-rates-hz must lie in (0, 1000] Hz");
  if (!(model.rangeNoiseSigma >= 0 && model.rangeNoiseSigma <= 10))
    throw InputError(file, "range-noise-sigma must lie in [0, 10] m");
  if (!(std::abs(model.mountingHeight) <= 1000))
    throw InputError(file, "mounting-height must lie in [-1000, 1000] m");
  if (model.simulationRatesHz.size() != model.simulationColumns.size())
    throw InputError(file, "simulation-rates-hz and simulation-columns need one entry each");
  if (!model.firingOffsetsUs.empty() && model.firingOffsetsUs.size() != std::size_t(model.rings))
    throw InputError(file, "firing-offsets-us needs one offset per ring");
  for (double offset : model.firingOffsetsUs)
    if (!(offset >= 0 && offset < 1000)) throw InputError(file, "firing-offsets-us must be in [0, 1000) us");
}

SensorModel parseSensor(const ConfigFile& config) {
  const std::string& file = config.path;
  auto it = config.tables.find("sensor");
  if (it == config.tables.end()) throw InputError(file, "a sensor preset needs a [sensor] table");
  if (!config.topLevel.empty())
    throw InputError(file, "unknown key '" + config.topLevel.begin()->first + "' outside the [sensor] table");
  SensorModel model;
  model.sourcePath = file;
  model.name = fs::path(file).stem().string();
  bool hasMinBox = false, hasMaxBox = false;
  for (const auto& [key, value] : it->second) setSensorKey(model, key, value, file, hasMinBox, hasMaxBox);
  model.hasSelfHitBox = hasMinBox && hasMaxBox;
  checkSensor(model, file, hasMinBox, hasMaxBox);
  for (const auto& [table, values] : config.tables)
    if (table != "sensor") model.methodTables[table] = values;
  return model;
}

}  // namespace

ConfigFile loadConfigFile(const std::string& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "no such file");
  if (fs::is_directory(path, ec)) throw InputError(path, "is a folder, not a file");
  ConfigFile config;
  config.path = path;
  try {
    toml::table table = toml::parse_file(path);
    collect(table, "", config);
  } catch (const toml::parse_error& e) {
    throw InputError(path,
                     "line " + std::to_string(e.source().begin.line) + ": " + std::string(e.description()));
  }
  return config;
}

std::vector<std::string> presetFolders() {
  std::vector<std::string> folders;
  if (const char* env = std::getenv("SIEVE_CONFIG_DIR")) folders.emplace_back(env);
#ifdef SIEVE_SOURCE_CONFIG_DIR
  folders.emplace_back(SIEVE_SOURCE_CONFIG_DIR);
#endif
#ifdef SIEVE_INSTALL_CONFIG_DIR
  folders.emplace_back(SIEVE_INSTALL_CONFIG_DIR);
#endif
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) folders.push_back((self.parent_path().parent_path() / "share/sieve/configs").string());
  return folders;
}

SensorModel loadSensorPreset(const std::string& nameOrPath) {
  std::error_code ec;
  bool looksLikePath = nameOrPath.find('/') != std::string::npos ||
                       (nameOrPath.size() > 5 && nameOrPath.substr(nameOrPath.size() - 5) == ".toml");
  if (looksLikePath) return parseSensor(loadConfigFile(nameOrPath));
  for (const auto& folder : presetFolders()) {
    fs::path candidate = fs::path(folder) / (nameOrPath + ".toml");
    if (fs::is_regular_file(candidate, ec)) return parseSensor(loadConfigFile(candidate.string()));
  }
  std::string known;
  for (const auto& model : loadAllSensorPresets()) known += (known.empty() ? "" : ", ") + model.name;
  throw UsageError("unknown sensor '" + nameOrPath + "' (known: " + known + ")");
}

std::vector<SensorModel> loadAllSensorPresets() {
  std::vector<SensorModel> models;
  std::set<std::string> seen;
  std::error_code ec;
  for (const auto& folder : presetFolders()) {
    if (!fs::is_directory(folder, ec)) continue;
    std::vector<fs::path> files;
    for (const auto& entry : fs::directory_iterator(folder, ec))
      if (entry.path().extension() == ".toml") files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const auto& file : files) {
      ConfigFile config = loadConfigFile(file.string());
      if (!config.tables.count("sensor")) continue;  // method presets live beside the sensor presets
      SensorModel model = parseSensor(config);
      if (seen.insert(model.name).second) models.push_back(std::move(model));
    }
  }
  std::sort(models.begin(), models.end(), [](const auto& a, const auto& b) { return a.name < b.name; });
  return models;
}

std::vector<PresetSetting> presetSettings(const SensorModel& preset, const std::string& commandPath,
                                          const std::function<bool(const std::string&)>& fromGround) {
  std::vector<PresetSetting> settings;
  std::set<std::string> seen;
  auto take = [&](const std::string& table, bool ownTable, bool groundKeysOnly) {
    auto found = preset.methodTables.find(table);
    if (found == preset.methodTables.end()) return;
    for (const auto& [key, value] : found->second)
      if ((!groundKeysOnly || fromGround(key)) && seen.insert(key).second)
        settings.push_back({key, &value, ownTable});
  };
  take(commandPath, true, false);
  if (commandPath == "map") take("segment", false, false);
  if (commandPath == "segment" || commandPath == "map") take("ground", false, true);
  return settings;
}

std::string describePreset(const SensorModel& preset) {
  auto valueIn = [&](const char* table, const char* key) -> std::string {
    auto t = preset.methodTables.find(table);
    if (t == preset.methodTables.end()) return "";
    auto v = t->second.find(key);
    return v == t->second.end() || v->second.items.empty() ? "" : v->second.items[0];
  };
  std::ostringstream line;
  line << preset.name << std::string(preset.name.size() < 10 ? 10 - preset.name.size() : 1, ' ')
       << preset.description << " (" << preset.kind;
  if (preset.rings > 0) {
    line.precision(3);
    line << ", " << preset.rings << " beams " << preset.elevationDeg.front() << " to "
         << preset.elevationDeg.back() << " deg";
  }
  line << "): ground ";
  const std::string method = valueIn("ground", "method");
  if (method == "column" || (method.empty() && preset.kind != "spinning")) {
    const std::string res = valueIn("ground", "res"), seedCell = valueIn("ground", "densify-seed-cell");
    if (!seedCell.empty() && std::atof(seedCell.c_str()) > 0)
      line << "by densification from the lowest point of each " << seedCell
           << " m cell, segments by voxel columns" << (res.empty() ? "" : " of " + res + " m");
    else
      line << "by voxel columns" << (res.empty() ? "" : " of " + res + " m");
    if (valueIn("segment", "separate-trees") == "true") line << ", trees split at their stems";
  } else {
    line << "on the range image, segments by voxel columns over it";
  }
  return line.str();
}

std::string tomlValueText(const std::string& text, bool flag) {
  if (flag) return text.empty() || text == "false" || text == "0" ? "false" : "true";
  char* end = nullptr;
  std::strtod(text.c_str(), &end);
  if (!text.empty() && end && *end == '\0' && text.find_first_of("xXnN") == std::string::npos) return text;
  std::string quoted = "\"";
  for (char c : text) quoted += c == '"' || c == '\\' ? std::string("\\") + c : std::string(1, c);
  return quoted + "\"";
}

}  // namespace sieve

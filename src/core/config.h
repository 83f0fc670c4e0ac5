// TOML files read into plain string tables, so no TOML header leaks beyond config.cpp.
// Command configs (README "Configuration"): keys are long option names, at top level or in a table named
// after the subcommand ("[ground]", "[evaluate.ground]"). Sensor presets: a [sensor] table plus method
// tables.
#pragma once

#include <array>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace sieve {

// A scalar is one item; an array is several. Numbers and booleans are given as TOML prints them.
struct ConfigValue {
  std::vector<std::string> items;
  bool isArray = false;
};

using ConfigTable = std::map<std::string, ConfigValue>;

struct ConfigFile {
  std::string path;
  ConfigTable topLevel;
  std::map<std::string, ConfigTable> tables;  // dotted names for nested tables
};

// Throws InputError naming the file (and line) when it is missing or not valid TOML.
ConfigFile loadConfigFile(const std::string& path);

// A value as a config file writes it (defaults.toml, scene.toml): a flag as true or false (empty, false and 0
// are false), a number as it is, anything else quoted.
std::string tomlValueText(const std::string& text, bool flag);

// The sensor model (README "Sensor presets").
struct SensorModel {
  std::string name;                  // preset name, e.g. "hdl32e"
  std::string description;           // "Velodyne HDL-32E"
  std::string kind = "spinning";     // spinning | terrestrial | airborne
  std::string pointOrder = "any";    // firing (ring field) | kitti (ring by ring) | organised | any
  int rings = 0;                     // 0 for scanners without beams
  std::vector<double> elevationDeg;  // one per ring, ascending: ring 0 = lowest beam
  bool azimuthClockwise = false;     // azimuth advances clockwise along a ring in stored order
  double minRange = 0.0;             // m
  double maxRange = 1000.0;          // m
  double rangeNoiseSigma = 0.02;     // m, 1 sigma
  double mountingHeight = 0.0;       // m, sensor above the ground plane at rest
  std::array<double, 3> extrinsicTranslation{0, 0, 0};  // m, sensor origin in the base frame
  std::array<double, 3> extrinsicRpyDeg{0, 0, 0};       // deg, sensor-to-base roll, pitch, yaw
  bool hasSelfHitBox = false;
  std::array<double, 3> selfHitMin{0, 0, 0}, selfHitMax{0, 0, 0};  // m, base frame
  // Simulation only: azimuth columns per revolution at given rotation rates (columns come from the data when
  // scans are read; real sensors' firing cycles do not scale exactly with the rate).
  std::vector<double> simulationRatesHz;
  std::vector<int> simulationColumns;
  // us after its firing's first laser at which each ring fires (Velodyne firing tables; empty = all at once).
  // The simulator turns each beam by this much, as the sensor does; the pcap decoder uses the model's table.
  std::vector<double> firingOffsetsUs;
  std::string sourcePath;                           // file it was read from
  std::map<std::string, ConfigTable> methodTables;  // [ground], [segment], ... parameters of later stages
};

// One value a preset gives a command; `ownTable`: from the command's own table, where every key must be one
// of the command's (the other tables hold keys of other commands too).
struct PresetSetting {
  std::string key;
  const ConfigValue* value = nullptr;
  bool ownTable = false;
};

// What a preset sets for COMMAND (a dotted command path), the first of a key winning: its [COMMAND] table;
// for `map`, then its [segment] table (a map segments each scan as `segment` does); for `segment` and `map`,
// then the keys of its [ground] table that `fromGround` accepts (the range-image ground both run on a
// spinning sensor's scans).
std::vector<PresetSetting> presetSettings(const SensorModel& preset, const std::string& commandPath,
                                          const std::function<bool(const std::string&)>& fromGround);

// NAME (searched in the preset folders) or a path to a .toml file. Throws UsageError for an unknown name and
// InputError for a bad file (unknown keys in [sensor] are errors naming the key).
SensorModel loadSensorPreset(const std::string& nameOrPath);
// Every preset found in the preset folders, sorted by name (duplicates: the first folder wins).
std::vector<SensorModel> loadAllSensorPresets();
// One line for `sieve presets`: name, what sensor, its beams, and the ground method `ground` and `segment`
// take with it (the range image of a spinning sensor's scan, or voxel columns for stations and airborne
// clouds, at the preset's resolution).
std::string describePreset(const SensorModel& preset);
// Where presets are looked for, in order: $SIEVE_CONFIG_DIR, the source tree's configs/, the installed
// share/sieve/configs, and share/sieve/configs beside the running binary.
std::vector<std::string> presetFolders();

}  // namespace sieve

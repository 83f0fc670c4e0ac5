// Stage parameters as data (core/parameters.h): values set and checked as config files give them, and the
// library's configuration call taking presets and config files in the command's order.
#include <gtest/gtest.h>

#include <type_traits>
#include <variant>

#include "core/errors.h"
#include "core/parameters.h"
#include "export/map_export.h"
#include "ground/scan_segmenter.h"
#include "io/io_parameters.h"
#include "mapping/map_pipeline.h"
#include "planning/plan_files.h"
#include "sim/simulate.h"

namespace sieve {
namespace {

struct Knobs {
  double size = 1.0;
  int passes = 3;
  std::size_t points = 10;
  bool fast = false;
  std::string method = "auto";
  double tied = 0;
};

ParameterList knobList(Knobs& k) {
  ParameterList list;
  list.add("size", k.size, "m: a size", 0.1, 10.0).onSet = [&k] { k.tied = k.size; };
  list.add("passes", k.passes, "passes", 1, 5);
  list.add("points", k.points, "points", 1, 1000);
  list.addFlag("fast", k.fast, "fast");
  list.addChoice("method", k.method, "method", {"auto", "range", "column"});
  return list;
}

ConfigValue value(const std::string& text) {
  return ConfigValue{{text}, false};
}

std::string errorOf(const ParameterList& list, const std::string& key, const ConfigValue& v) {
  try {
    list.set(key, v, "my.toml");
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(ParameterList, SetsEachKindAndRunsTheTie) {
  Knobs k;
  const ParameterList list = knobList(k);
  list.set("size", value("2.5"), "x");
  list.set("passes", value("4"), "x");
  list.set("points", value("700"), "x");
  list.set("fast", value("true"), "x");
  list.set("method", value("column"), "x");
  EXPECT_EQ(k.size, 2.5);
  EXPECT_EQ(k.tied, 2.5);
  EXPECT_EQ(k.passes, 4);
  EXPECT_EQ(k.points, 700u);
  EXPECT_TRUE(k.fast);
  EXPECT_EQ(k.method, "column");
  EXPECT_EQ(currentValue(list.parameters()[0]), "2.5");
  EXPECT_EQ(currentValue(list.parameters()[3]), "true");
}

TEST(ParameterList, RefusesBadValuesNamingTheFileAndKey) {
  Knobs k;
  const ParameterList list = knobList(k);
  EXPECT_EQ(errorOf(list, "size", value("20")), "my.toml: key 'size': 20 is outside [0.1, 10]");
  EXPECT_EQ(errorOf(list, "size", value("1m")), "my.toml: key 'size': '1m' is not a number");
  EXPECT_EQ(errorOf(list, "size", value("nan")), "my.toml: key 'size': 'nan' is not a number");
  EXPECT_EQ(errorOf(list, "passes", value("2.5")), "my.toml: key 'passes': '2.5' is not a whole number");
  EXPECT_EQ(errorOf(list, "points", value("-1")), "my.toml: key 'points': -1 is outside [1, 1000]");
  EXPECT_EQ(errorOf(list, "fast", value("yes")), "my.toml: key 'fast': 'yes' is not true or false");
  EXPECT_EQ(errorOf(list, "method", value("ransac")),
            "my.toml: key 'method': 'ransac' is not one of its choices");
  EXPECT_EQ(errorOf(list, "passes", ConfigValue{{"1", "2"}, true}),
            "my.toml: key 'passes': takes one value, not a list");
  EXPECT_EQ(errorOf(list, "size-typo", value("1")), "my.toml: unknown key 'size-typo'");
  // Nothing was changed by the refused values.
  EXPECT_EQ(k.size, 1.0);
  EXPECT_EQ(k.passes, 3);
  EXPECT_EQ(k.points, 10u);
  EXPECT_EQ(k.method, "auto");
}

TEST(ParameterList, PrefixAndHeadingsReachEveryEntry) {
  ColumnGroundParams columns;
  const ParameterList map = columnGroundParameters(columns, true, "map-");
  ASSERT_NE(map.find("map-res"), nullptr);
  EXPECT_EQ(map.find("res"), nullptr);
  EXPECT_EQ(map.find("map-scan-link-distance"), nullptr);  // a merged map has no station grid
  ASSERT_NE(map.find("map-densify-seed-cell"), nullptr);
  EXPECT_EQ(map.find("map-densify-seed-cell")->group.rfind("Airborne ground by densification", 0), 0u);
  EXPECT_EQ(map.find("map-res")->group, "");  // the lister's heading
  const ParameterList scan = columnGroundParameters(columns, false);
  EXPECT_NE(scan.find("scan-link-distance"), nullptr);
  EXPECT_EQ(scan.find("min-segment-points"), nullptr);
}

// The command's order: the command line, the config file's [COMMAND] table, its top level, the preset's
// [COMMAND] table, then (segment and map) its [ground] table's range-ground keys, never its column keys.
TEST(ConfigureParameters, TakesLayersInTheCommandsOrder) {
  SensorModel preset;
  preset.sourcePath = "preset.toml";
  preset.methodTables["segment"]["res"] = value("0.3");
  preset.methodTables["segment"]["link-radius"] = value("2");
  preset.methodTables["segment"]["edge-band"] = value("0.05");
  preset.methodTables["ground"]["gradient-threshold"] = value("0.4");
  preset.methodTables["ground"]["sd-threshold"] = value("0.5");  // a column key: [ground]'s own
  preset.methodTables["ground"]["edge-band"] = value("0.2");
  ConfigFile config;
  config.path = "mine.toml";
  config.topLevel["res"] = value("0.25");
  config.topLevel["output"] = value("x.ply");  // not a parameter: the command's own business
  config.tables["segment"]["res"] = value("0.35");
  config.tables["segment"]["max-run-voxels"] = value("7");
  config.tables["ground"]["min-segment-points"] = value("99");  // another command's table

  ScanSegmentationParams p;
  configureParameters(scanSegmentationParameters(p), "segment", &preset, &config, {"link-radius"});
  EXPECT_EQ(p.columns.resolution, 0.35);  // config [segment] over its top level and the preset
  EXPECT_EQ(p.columns.maxRunVoxels, 7);
  EXPECT_EQ(p.columns.linkRadius, 1);               // given on the command line: left as it is
  EXPECT_EQ(p.columns.edgeBand, 0.05);              // the preset's [segment], not its [ground]
  EXPECT_EQ(p.rangeGround.gradientThreshold, 0.4);  // a range-ground key of [ground] reaches segment
  EXPECT_EQ(p.columns.sdThreshold, ColumnGroundParams().sdThreshold);
  EXPECT_EQ(p.columns.minSegmentPoints, ColumnGroundParams().minSegmentPoints);

  ScanSegmentationParams fromTopLevel;
  config.tables.clear();
  configureParameters(scanSegmentationParameters(fromTopLevel), "segment", &preset, &config);
  EXPECT_EQ(fromTopLevel.columns.resolution, 0.25);
  EXPECT_EQ(fromTopLevel.columns.linkRadius, 2);
}

// Checks that every value the preset gives COMMAND (its own table, and what presetSettings routes to it) is
// the configured value of its parameter. Returns how many were checked.
std::size_t expectPresetValues(const SensorModel& preset, const std::string& command,
                               const ParameterList& list) {
  auto fromGround = [&](const std::string& key) {
    const Parameter* p = list.find(key);
    return p && p->fromGroundTable;
  };
  std::size_t checked = 0;
  for (const PresetSetting& setting : presetSettings(preset, command, fromGround)) {
    const Parameter* parameter = list.find(setting.key);
    if (!parameter) {
      EXPECT_FALSE(setting.ownTable) << preset.name << " [" << command << "] " << setting.key;
      continue;
    }
    const std::string& text = setting.value->items.at(0);
    const std::string value = currentValue(*parameter);
    if (text == "true" || text == "false" || !parameter->choices.empty())
      EXPECT_EQ(value, text) << preset.name << ": " << setting.key;
    else
      EXPECT_EQ(std::stod(value), std::stod(text)) << preset.name << ": " << setting.key;
    ++checked;
  }
  return checked;
}

// The presets reach a library caller as they reach `sieve segment` and `sieve map`.
// Several choices, a flag that is on by default, an enum through its names, a count past 2^31: set from a
// config file's tables as `sieve export`, `plan` and `simulate` take them, and refused when out of range.
TEST(ConfigureParameters, ExportPlanAndSimulateFromAConfigFile) {
  ConfigFile config;
  config.path = "mine.toml";
  config.tables["export"]["to"] = ConfigValue{{"las", "octomap"}, true};
  config.tables["export"]["max-raster-cells"] = value("4000000000");
  config.tables["export"]["carve-free-space"] = value("true");
  config.tables["plan"]["terrain"] = value("mean-map");
  config.tables["plan"]["driven-radius"] = value("2.5");
  config.tables["simulate"]["self-hits"] = value("false");
  config.tables["simulate"]["seed"] = value("9007199254740992");
  config.tables["simulate"]["point-order"] = value("ring");

  ExportParams exportParams;
  EXPECT_EQ(exportParams.targets, std::vector<std::string>{"all"});  // the CLI's default is the library's
  configureParameters(exportParameters(exportParams), "export", nullptr, &config);
  EXPECT_EQ(exportParams.targets, (std::vector<std::string>{"las", "octomap"}));
  EXPECT_EQ(exportParams.raster.maxCells, 4000000000u);
  EXPECT_TRUE(exportParams.octomap.carveFreeSpace);
  PlanParams planParams;
  configureParameters(planParameters(planParams), "plan", nullptr, &config);
  EXPECT_EQ(planParams.terrain, PlanTerrain::MeanMap);
  EXPECT_EQ(planParams.drivenRadius, 2.5);
  EXPECT_EQ(currentValue(*planParameters(planParams).find("terrain")), "mean-map");
  sim::SimulationOptions simulation;
  EXPECT_TRUE(simulation.selfHits);
  configureParameters(sim::simulationParameters(simulation), "simulate", nullptr, &config);
  EXPECT_FALSE(simulation.selfHits);
  EXPECT_EQ(simulation.scene.seed, 9007199254740992ull);
  EXPECT_EQ(simulation.order, "ring");
  // scene.toml records what is in force.
  const std::string scene = sim::describeSimulation(sim::simulationParameters(simulation), "hdl32e");
  EXPECT_NE(scene.find("\nself-hits = false\n"), std::string::npos) << scene;
  EXPECT_NE(scene.find("\npoint-order = \"ring\"\n"), std::string::npos) << scene;
  EXPECT_NE(scene.find("\nseed = 9007199254740992\n"), std::string::npos) << scene;

  const ParameterList exportList = exportParameters(exportParams);
  EXPECT_EQ(errorOf(exportList, "to", ConfigValue{{"las", "tiff"}, true}),
            "my.toml: key 'to': 'tiff' is not one of its choices");
  EXPECT_EQ(errorOf(exportList, "max-raster-cells", value("2000000000000")),
            "my.toml: key 'max-raster-cells': 2000000000000 is outside [1, 1099511627776]");
  EXPECT_EQ(errorOf(planParameters(planParams), "terrain", value("flat")),
            "my.toml: key 'terrain': 'flat' is not one of its choices");
}

// Reading and writing options from a config file: names, free text, an enum, a whole number of a set, one
// character.
TEST(ConfigureParameters, ReadAndWriteOptionsFromAConfigFile) {
  ConfigFile config;
  config.path = "mine.toml";
  config.tables["convert"]["columns"] = ConfigValue{{"x", "y", "z", "skip", "intensity"}, true};
  config.tables["convert"]["frames"] = value("2:4");
  config.tables["convert"]["azimuth-model"] = value("nebula");
  config.tables["convert"]["las-point-format"] = value("7");
  config.tables["convert"]["xyz-delimiter"] = value(",");
  io::ReadOptions read;
  io::WriteOptions write;
  configureParameters(io::readParameters(read), "convert", nullptr, &config);
  configureParameters(io::writeParameters(write), "convert", nullptr, &config);
  EXPECT_EQ(read.xyzColumns, (std::vector<std::string>{"x", "y", "z", "skip", "intensity"}));
  io::readParameters(read).set("columns", value("x,y,z,classification"), "x");  // as on the command line
  EXPECT_EQ(read.xyzColumns, (std::vector<std::string>{"x", "y", "z", "classification"}));
  EXPECT_EQ(read.frames, "2:4");
  EXPECT_EQ(read.velodyne.azimuthModel, velodyne::DecodeOptions::AzimuthModel::Nebula);
  EXPECT_EQ(write.lasPointFormat, 7);
  EXPECT_EQ(write.xyzDelimiter, ',');
  const ParameterList writeList = io::writeParameters(write);
  EXPECT_EQ(currentValue(*writeList.find("xyz-delimiter")), ",");
  EXPECT_EQ(errorOf(writeList, "las-point-format", value("4")),
            "my.toml: key 'las-point-format': '4' is not one of its choices");
  EXPECT_EQ(errorOf(writeList, "las-point-format", value("9")),
            "my.toml: key 'las-point-format': 9 is outside [-1, 8]");
  EXPECT_EQ(errorOf(writeList, "xyz-delimiter", value("ab")),
            "my.toml: key 'xyz-delimiter': 'ab' is not one character");
  EXPECT_EQ(errorOf(io::readParameters(read), "azimuth-model", value("fast")),
            "my.toml: key 'azimuth-model': 'fast' is not one of its choices");
}

TEST(ConfigureParameters, EveryShippedPresetReachesTheLibrary) {
  std::size_t checked = 0;
  for (const SensorModel& preset : loadAllSensorPresets()) {
    ScanSegmentationParams segmentation = scanSegmentationParamsFor(&preset);
    checked += expectPresetValues(preset, "segment", scanSegmentationParameters(segmentation));
    MapParams map = mapParamsFor(&preset);
    checked += expectPresetValues(preset, "map", mapParameters(map));
  }
  EXPECT_GE(checked, 100u);
  const SensorModel als = loadSensorPreset("als");
  const ScanSegmentationParams p = scanSegmentationParamsFor(&als);
  EXPECT_EQ(p.columns.resolution, 0.5);
  EXPECT_EQ(p.columns.densify.seedCell, 8);
  EXPECT_EQ(p.columns.surfacePasses, 3);
  const SensorModel hdl64e = loadSensorPreset("hdl64e");
  const ScanSegmentationParams h = scanSegmentationParamsFor(&hdl64e);
  EXPECT_EQ(h.columns.linkRadius, 2);
  EXPECT_EQ(h.ringLinks.distance, 1.5);
  EXPECT_EQ(h.rangeGround.grazingFaceSlopeDeg, 45);  // its [ground] table's range-ground key
  const SensorModel tls = loadSensorPreset("tls");
  EXPECT_TRUE(mapParamsFor(&tls).mapColumns.trees.separate);  // its [map] table
  EXPECT_TRUE(
      mapParamsFor(&tls).segmentation.columns.trees.separate);  // its [segment] table, as map takes it
}

}  // namespace
}  // namespace sieve

// Laser tables: the published ones per model, Velodyne's db.xml, and YAML laser tables (the layout of the
// ROS and nebula drivers' calibration files).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <numeric>
#include <sstream>

#include "../core/angles.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../core/log.h"
#include "velodyne.h"

namespace sieve::velodyne {

namespace {

// Elevations by laser id (degrees), from the models' user manuals.
constexpr double kHdl32eElevation[32] = {-30.67, -9.33, -29.33, -8.00, -28.00, -6.67, -26.67, -5.33,
                                         -25.33, -4.00, -24.00, -2.67, -22.67, -1.33, -21.33, 0.00,
                                         -20.00, 1.33,  -18.67, 2.67,  -17.33, 4.00,  -16.00, 5.33,
                                         -14.67, 6.67,  -13.33, 8.00,  -12.00, 9.33,  -10.67, 10.67};
constexpr double kVlp16Elevation[16] = {-15, 1, -13, 3, -11, 5, -9, 7, -7, 9, -5, 11, -3, 13, -1, 15};
// VLP-32C: elevation and the manual's azimuth offset (the beam points that far clockwise of the block
// azimuth).
constexpr double kVlp32cTable[32][2] = {
    {-25, 1.4},    {-1, -4.2},     {-1.667, 1.4}, {-15.639, -1.4}, {-11.31, 1.4}, {0, -1.4},
    {-0.667, 4.2}, {-8.843, -1.4}, {-7.254, 1.4}, {0.333, -4.2},   {-0.333, 1.4}, {-6.148, -1.4},
    {-5.333, 4.2}, {1.333, -1.4},  {0.667, 4.2},  {-4, -1.4},      {-4.667, 1.4}, {1.667, -4.2},
    {1, 1.4},      {-3.667, -4.2}, {-3.333, 4.2}, {3.333, -1.4},   {2.333, 1.4},  {-2.667, -1.4},
    {-3, 1.4},     {7, -1.4},      {4.667, 1.4},  {-2.333, -4.2},  {-2, 4.2},     {15, -1.4},
    {10.333, 1.4}, {-1.333, -1.4}};
// VLS-128 elevations by laser id; its rotational corrections repeat every 8 lasers.
constexpr double kVls128Elevation[128] = {
    -11.742, -1.99, 3.4,     -5.29, -0.78,   4.61,   -4.08,   1.31,  -6.5,  -1.11,   4.28,  -4.41,  0.1,
    6.48,    -3.2,  2.19,    -3.86, 1.53,    -9.244, -1.77,   2.74,  -5.95, -0.56,   4.83,  -2.98,  2.41,
    -6.28,   -0.89, 3.62,    -5.07, 0.32,    7.58,   -0.34,   5.18,  -3.64, 1.75,    -25,   -2.43,  2.96,
    -5.73,   0.54,  9.7,     -2.76, 2.63,    -7.65,  -1.55,   3.84,  -4.85, 3.18,    -5.51, -0.12,  5.73,
    -4.3,    1.09,  -16.042, -2.21, 4.06,    -4.63,  0.76,    15,    -3.42, 1.97,    -6.85, -1.33,  -5.62,
    -0.23,   5.43,  -3.53,   0.98,  -19.582, -2.32,  3.07,    -4.74, 0.65,  11.75,   -2.65, 1.86,   -7.15,
    -1.44,   3.95,  -2.1,    3.29,  -5.4,    -0.01,  4.5,     -4.19, 1.2,   -13.565, -1.22, 4.17,   -4.52,
    0.87,    6.08,  -3.31,   2.08,  -6.65,   1.42,   -10.346, -1.88, 3.51,  -6.06,   -0.67, 4.72,   -3.97,
    2.3,     -6.39, -1.0,    4.39,  -5.18,   0.21,   6.98,    -3.09, 4.98,  -3.75,   1.64,  -8.352, -2.54,
    2.85,    -5.84, -0.45,   8.43,  -2.87,   2.52,   -6.17,   -1.66, 3.73,  -4.96,   0.43};
constexpr double kVls128Rotation[8] = {-6.354, -4.548, -2.732, -0.911, 0.911, 2.732, 4.548, 6.354};

std::string readText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot open the calibration file");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

double toNumber(const std::string& text, const std::string& path, const std::string& what) {
  try {
    std::size_t used = 0;
    const double v = std::stod(text, &used);
    if (used == 0 || !std::isfinite(v)) throw std::invalid_argument(text);
    return v;
  } catch (const std::exception&) {
    throw InputError(path, "calibration value of " + what + " is not a number: '" + text + "'");
  }
}

// The lasers of a table by id: ids must be whole numbers 0..n-1, each once.
std::vector<LaserCalibration> inIdOrder(std::vector<std::pair<double, LaserCalibration>> lasers,
                                        const std::string& path) {
  for (const auto& [id, laser] : lasers)
    if (id < 0 || id > 127 || id != std::floor(id)) throw InputError(path, "laser id out of range");
  std::sort(lasers.begin(), lasers.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<LaserCalibration> out;
  for (std::size_t k = 0; k < lasers.size(); ++k) {
    if (lasers[k].first != double(k))
      throw InputError(path, "laser ids must run 0.." + std::to_string(lasers.size() - 1) + ", each once");
    out.push_back(lasers[k].second);
  }
  return out;
}

// db.xml: <px><id_>k</id_><rotCorrection_>deg</rotCorrection_><vertCorrection_>deg</vertCorrection_>
// <distCorrection_>cm</distCorrection_><vertOffsetCorrection_>cm</vertOffsetCorrection_>
// <horizOffsetCorrection_>cm</horizOffsetCorrection_>...</px>, one per laser.
Calibration parseDbXml(const std::string& text, const std::string& path) {
  Calibration c;
  std::size_t at = 0;
  auto tag = [&](const std::string& block, const std::string& name, bool required, double fallback) {
    const std::string open = "<" + name + ">", close = "</" + name + ">";
    const std::size_t a = block.find(open);
    if (a == std::string::npos) {
      if (required) throw InputError(path, "a laser entry has no <" + name + ">");
      return fallback;
    }
    const std::size_t b = block.find(close, a);
    if (b == std::string::npos) throw InputError(path, "unterminated <" + name + ">");
    return toNumber(block.substr(a + open.size(), b - a - open.size()), path, name);
  };
  std::vector<std::pair<double, LaserCalibration>> lasers;
  while ((at = text.find("<px", at)) != std::string::npos) {
    const std::size_t end = text.find("</px>", at);
    if (end == std::string::npos) throw InputError(path, "unterminated <px> laser entry");
    const std::string block = text.substr(at, end - at);
    LaserCalibration l;
    const double id = tag(block, "id_", true, 0);
    l.azimuthOffsetDeg = tag(block, "rotCorrection_", true, 0);
    l.elevationDeg = tag(block, "vertCorrection_", true, 0);
    l.distanceCorrection = tag(block, "distCorrection_", false, 0) / 100.0;
    l.verticalOffset = tag(block, "vertOffsetCorrection_", false, 0) / 100.0;
    l.horizontalOffset = tag(block, "horizOffsetCorrection_", false, 0) / 100.0;
    lasers.push_back({id, l});
    at = end;
  }
  if (lasers.empty()) throw InputError(path, "no <px> laser entries: not a Velodyne db.xml");
  c.lasers = inIdOrder(std::move(lasers), path);
  return c;
}

// The `key: number` pairs of a YAML line (flow or block style); values that are not numbers are left out.
std::vector<std::pair<std::string, std::string>> numericPairs(const std::string& line) {
  std::vector<std::pair<std::string, std::string>> pairs;
  std::size_t at = 0;
  while (at < line.size()) {
    if (!(std::isalpha((unsigned char)line[at]) || line[at] == '_')) {
      ++at;
      continue;
    }
    std::size_t end = at;
    while (end < line.size() && (std::isalnum((unsigned char)line[end]) || line[end] == '_')) ++end;
    std::string key = line.substr(at, end - at);
    std::size_t colon = end;
    while (colon < line.size() && (line[colon] == ' ' || line[colon] == '\t')) ++colon;
    at = end;
    if (colon >= line.size() || line[colon] != ':') continue;
    std::size_t value = colon + 1;
    while (value < line.size() && (line[value] == ' ' || line[value] == '\t')) ++value;
    std::size_t valueEnd = value;
    while (valueEnd < line.size() && std::strchr("+-.0123456789eE", line[valueEnd])) ++valueEnd;
    if (valueEnd > value) pairs.emplace_back(std::move(key), line.substr(value, valueEnd - value));
    at = valueEnd > value ? valueEnd : colon + 1;
  }
  return pairs;
}

// YAML laser tables: a `lasers:` list of flow or block mappings, then top-level keys.
Calibration parseYaml(const std::string& text, const std::string& path) {
  Calibration c;
  std::istringstream in(text);
  std::string line;
  std::vector<std::map<std::string, double>> items;
  bool inLasers = false;
  std::size_t lineNumber = 0;
  while (std::getline(in, line)) {
    ++lineNumber;
    const std::size_t hash = line.find('#');
    if (hash != std::string::npos) line.erase(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const bool topLevel = !std::isspace((unsigned char)line[0]) && line[0] != '-';
    if (topLevel) {
      inLasers = line.rfind("lasers", 0) == 0;
      if (!inLasers)
        for (const auto& [key, value] : numericPairs(line))
          if (key == "distance_resolution") c.distanceResolution = toNumber(value, path, key);
      continue;
    }
    if (!inLasers) continue;
    const std::size_t first = line.find_first_not_of(" \t");
    if (line[first] == '-') items.emplace_back();
    if (items.empty())
      throw InputError(path, "line " + std::to_string(lineNumber) + ": expected a '- ' laser entry");
    for (const auto& [key, value] : numericPairs(line)) items.back()[key] = toNumber(value, path, key);
  }
  if (items.empty()) throw InputError(path, "no 'lasers:' entries: not a Velodyne laser table");
  std::vector<std::pair<double, LaserCalibration>> lasers;
  for (const auto& item : items) {
    auto get = [&](const char* key, bool required) {
      auto it = item.find(key);
      if (it == item.end()) {
        if (required) throw InputError(path, std::string("a laser entry has no ") + key);
        return 0.0;
      }
      return it->second;
    };
    LaserCalibration l;
    const double id = get("laser_id", true);
    l.elevationDeg = get("vert_correction", true) * kRadToDeg;
    l.azimuthOffsetDeg = get("rot_correction", false) * kRadToDeg;
    l.distanceCorrection = get("dist_correction", false);
    l.verticalOffset = get("vert_offset_correction", false);
    l.horizontalOffset = get("horiz_offset_correction", false);
    lasers.push_back({id, l});
  }
  c.lasers = inIdOrder(std::move(lasers), path);
  return c;
}

std::size_t lasersOf(Model model) {
  switch (model) {
    case Model::Vlp16:
      return 16;
    case Model::Hdl32e:
    case Model::Vlp32c:
      return 32;
    case Model::Hdl64e:
      return 64;
    case Model::Vls128:
      return 128;
    default:
      return 0;
  }
}

double resolutionOf(Model model) {
  return model == Model::Vlp32c || model == Model::Vls128 ? 0.004 : 0.002;
}

}  // namespace

const char* modelName(Model model) {
  switch (model) {
    case Model::Hdl32e:
      return "hdl32e";
    case Model::Vlp16:
      return "vlp16";
    case Model::Vlp32c:
      return "vlp32c";
    case Model::Hdl64e:
      return "hdl64e";
    case Model::Vls128:
      return "vls128";
    default:
      return "unknown";
  }
}

Model modelFromName(const std::string& name) {
  for (Model m : {Model::Hdl32e, Model::Vlp16, Model::Vlp32c, Model::Hdl64e, Model::Vls128})
    if (name == modelName(m)) return m;
  return Model::Unknown;
}

Model modelFromFactoryByte(std::uint8_t byte) {
  switch (byte) {
    case 0x21:
      return Model::Hdl32e;
    case 0x22:
      return Model::Vlp16;
    case 0x28:
      return Model::Vlp32c;
    case 0xA1:
      return Model::Vls128;
    default:
      return Model::Unknown;
  }
}

std::uint8_t factoryByte(Model model) {
  switch (model) {
    case Model::Hdl32e:
      return 0x21;
    case Model::Vlp16:
      return 0x22;
    case Model::Vlp32c:
      return 0x28;
    case Model::Vls128:
      return 0xA1;
    default:
      return 0;
  }
}

const char* returnModeName(ReturnMode mode) {
  switch (mode) {
    case ReturnMode::Last:
      return "last";
    case ReturnMode::Dual:
      return "dual";
    default:
      return "strongest";
  }
}

void Calibration::finalise() {
  std::vector<std::size_t> order(lasers.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return lasers[a].elevationDeg < lasers[b].elevationDeg;
  });
  for (std::size_t r = 0; r < order.size(); ++r) lasers[order[r]].ring = std::uint16_t(r);
}

Calibration defaultCalibration(Model model) {
  Calibration c;
  c.model = model;
  c.distanceResolution = resolutionOf(model);
  c.source = "built-in";
  switch (model) {
    case Model::Hdl32e:
      for (double e : kHdl32eElevation) c.lasers.push_back({e, 0, 0, 0, 0, 0});
      break;
    case Model::Vlp16:
      // The manual lists vertical offsets of up to 11 mm; like the ROS and nebula tables, the built-in table
      // leaves them at 0 (give a calibration file to apply them).
      for (double e : kVlp16Elevation) c.lasers.push_back({e, 0, 0, 0, 0, 0});
      break;
    case Model::Vlp32c:
      for (const auto& row : kVlp32cTable) c.lasers.push_back({row[0], -row[1], 0, 0, 0, 0});
      break;
    case Model::Vls128:
      for (int k = 0; k < 128; ++k)
        c.lasers.push_back({kVls128Elevation[k], kVls128Rotation[k % 8], 0, 0, 0, 0});
      break;
    case Model::Hdl64e:
      throw UsageError(
          "the HDL-64E has no published laser table (every unit has its own): give --calibration db.xml");
    default:
      throw UsageError("unknown Velodyne model");
  }
  c.finalise();
  return c;
}

Calibration loadCalibration(const std::string& path, Model model) {
  const std::string text = readText(path);
  const bool xml = text.find("<px") != std::string::npos || text.find("<?xml") != std::string::npos;
  Calibration c = xml ? parseDbXml(text, path) : parseYaml(text, path);
  c.model = model;
  c.source = path;
  if (c.distanceResolution <= 0 || c.distanceResolution > 0.1)
    throw InputError(path, "distance_resolution must be in (0, 0.1] m");
  // The packet's distance unit is the model's (its manual; every widely used decoder agrees), whatever a
  // file says: some driver versions ship a VLS-128 YAML with 0.007 m, which would scale every range x1.75.
  const double unit = resolutionOf(model);
  if (!xml && std::abs(c.distanceResolution - unit) > 1e-9)
    logWarning(path + ": distance_resolution " + formatFixed(c.distanceResolution, 4) +
               " m disagrees with the " + modelName(model) + "'s " + formatFixed(unit, 4) + " m; using " +
               formatFixed(unit, 4) + " m");
  c.distanceResolution = unit;
  const std::size_t expected = lasersOf(model);
  if (expected && c.lasers.size() != expected)
    throw InputError(path, std::to_string(c.lasers.size()) + " lasers, but the " + modelName(model) +
                               " has " + std::to_string(expected));
  for (const auto& l : c.lasers)
    if (std::abs(l.elevationDeg) > 90 || std::abs(l.azimuthOffsetDeg) > 180 ||
        std::abs(l.distanceCorrection) > 10 || std::abs(l.verticalOffset) > 1 ||
        std::abs(l.horizontalOffset) > 1)
      throw InputError(path,
                       "a laser correction is out of range (angles in degrees, offsets in cm for db.xml)");
  c.finalise();
  return c;
}

}  // namespace sieve::velodyne

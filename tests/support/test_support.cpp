#include "test_support.h"

#include "ground/scan_segmenter.h"

#include "core/angles.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"

#include <unistd.h>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <random>
#include <sstream>

namespace sieve::test {

namespace fs = std::filesystem;

std::string dataDir() {
  if (const char* env = std::getenv("SIEVE_DATA_DIR")) return fs::exists(env) ? env : "";
#ifdef SIEVE_DEFAULT_DATA_DIR
  if (fs::exists(SIEVE_DEFAULT_DATA_DIR)) return SIEVE_DEFAULT_DATA_DIR;
#endif
  return "";
}

ScratchDir::ScratchDir() {
  static int counter = 0;
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  root_ = fs::temp_directory_path() /
          ("sieve-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + "-" + name);
  fs::remove_all(root_);
  fs::create_directories(root_);
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  fs::remove_all(root_, ec);
}

std::vector<std::string> ScratchDir::entries() const {
  return entriesOf(root_.string());
}

std::vector<std::string> ScratchDir::entriesOf(const std::string& folder) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(folder)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

PointCloud makeTestCloud(std::size_t n, unsigned seed, bool withInvalid) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-50.0f, 50.0f);
  PointCloud cloud;
  cloud.points.resize(n);
  cloud.intensity.resize(n);
  cloud.ring.resize(n);
  cloud.time.resize(n);
  cloud.returnNumber.resize(n);
  cloud.classification.resize(n);
  cloud.segment.resize(n);
  cloud.extras.push_back({"reflectivity", ScalarType::UInt16, std::vector<double>(n)});
  cloud.extras.push_back({"range_m", ScalarType::Float64, std::vector<double>(n)});
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points[i] = {coord(rng), coord(rng), coord(rng) * 0.1f};
    cloud.intensity[i] = float(rng() % 256);
    cloud.ring[i] = std::uint16_t(i % 32);
    cloud.time[i] = double(i) * 1.0e-5 + 1e-9 * double(rng() % 1000);
    cloud.returnNumber[i] = std::uint8_t(1 + i % 2);
    const std::uint8_t classes[] = {1, 2, 5, 6, 7, 64, 65};
    cloud.classification[i] = classes[rng() % 7];
    cloud.segment[i] = std::uint32_t(rng() % 100000);
    cloud.extras[0].values[i] = double(rng() % 65536);
    cloud.extras[1].values[i] = std::sqrt(double(rng() % 100000)) * 0.123456789;
  }
  if (withInvalid && n > 3) {
    cloud.points[1] = {0, 0, 0};
    cloud.points[2] = {NAN, 1.0f, 2.0f};
  }
  return cloud;
}

void writeBytes(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

std::string readBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void expectSamePoints(const PointCloud& a, const PointCloud& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto& p = a.points[i];
    const auto& q = b.points[i];
    for (int axis = 0; axis < 3; ++axis) {
      float u = axis == 0 ? p.x : axis == 1 ? p.y : p.z, v = axis == 0 ? q.x : axis == 1 ? q.y : q.z;
      if (std::isnan(u) && std::isnan(v)) continue;
      ASSERT_EQ(u, v) << "point " << i << " axis " << axis;
    }
  }
}

void expectSameAttribute(const PointCloud& a, const PointCloud& b, const std::string& name) {
  auto find = [&](const PointCloud& c) -> std::optional<FieldView> {
    for (const auto& f : listAttributes(c))
      if (f.name == name) return f;
    return std::nullopt;
  };
  auto fa = find(a), fb = find(b);
  ASSERT_TRUE(fa.has_value()) << name << " missing in first cloud";
  ASSERT_TRUE(fb.has_value()) << name << " missing in second cloud";
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i)
    ASSERT_EQ(fa->get(i), fb->get(i)) << name << " differs at point " << i;
}

ColumnGroundParams airborneColumnParams() {
  const SensorModel als = loadSensorPreset("als");
  return scanSegmentationParamsFor(&als).columns;
}

ColumnGroundParams airborneFlatColumnParams() {
  ColumnGroundParams p = airborneColumnParams();
  p.densify.seedCell = 0;
  return p;
}

namespace {

// The mean x and y of the tile's points, where the warps are centred.
std::pair<double, double> horizontalCentroid(const PointCloud& tile) {
  double cx = 0, cy = 0;
  for (const auto& p : tile.points) {
    cx += p.x;
    cy += p.y;
  }
  const double n = double(std::max<std::size_t>(1, tile.size()));
  return {cx / n, cy / n};
}

}  // namespace

std::pair<double, double> warpOntoHills(PointCloud& tile) {
  const auto [cx, cy] = horizontalCentroid(tile);
  double minSlope = 1e9, maxSlope = 0;
  for (auto& p : tile.points) {
    const double x = p.x - cx, y = p.y - cy;
    const double a = 2 * kPi / 90.0, b = 2 * kPi / 110.0;
    p.z += float(0.25 * (0.8 * x + 0.6 * y) + 1.5 * std::sin(a * x) * std::cos(b * y));
    const double gx = 0.25 * 0.8 + 1.5 * a * std::cos(a * x) * std::cos(b * y),
                 gy = 0.25 * 0.6 - 1.5 * b * std::sin(a * x) * std::sin(b * y);
    minSlope = std::min(minSlope, std::hypot(gx, gy));
    maxSlope = std::max(maxSlope, std::hypot(gx, gy));
  }
  return {std::atan(minSlope) * 180 / kPi, std::atan(maxSlope) * 180 / kPi};
}

double warpOntoSteepHills(PointCloud& tile, double amplitude, double wavelength, double tilt, double phase) {
  const auto [cx, cy] = horizontalCentroid(tile);
  const double a = 2 * kPi / wavelength, b = 2 * kPi / (1.2 * wavelength);
  double maxSlope = 0;
  for (auto& p : tile.points) {
    const double x = p.x - cx, y = p.y - cy;
    p.z += float(tilt * (0.8 * x + 0.6 * y) + amplitude * std::sin(a * x + phase) * std::cos(b * y));
    const double gx = tilt * 0.8 + amplitude * a * std::cos(a * x + phase) * std::cos(b * y),
                 gy = tilt * 0.6 - amplitude * b * std::sin(a * x + phase) * std::sin(b * y);
    maxSlope = std::max(maxSlope, std::hypot(gx, gy));
  }
  return std::atan(maxSlope) * 180 / kPi;
}

sim::SimulatedScan forestHillsTile(std::uint64_t seed) {
  sim::SceneOptions so;
  so.kind = "forest-hills";
  so.seed = seed;
  so.speed = 0;
  so.extent = 80;
  so.terrainCell = 0.5;
  const sim::Scene scene = sim::generateScene(so);
  sim::RayCaster caster(scene);
  return sim::simulateAirborneScan(scene, caster, sim::AirborneOptions{}, seed);
}

sim::SimulatedScan simulateDriveFrame(const SensorModel& sensor, std::uint64_t seed,
                                      const std::string& kind) {
  sim::SceneOptions so;
  so.kind = kind;
  so.seed = seed;
  so.duration = 0.3;
  const sim::Scene scene = sim::generateScene(so);
  sim::RayCaster caster(scene);
  sim::SpinningOptions o;
  o.sensor = sensor;
  o.columns = sim::columnsForRate(o.sensor, 10);
  return sim::simulateSpinningScan(scene, caster, o, 1, seed);
}

}  // namespace sieve::test

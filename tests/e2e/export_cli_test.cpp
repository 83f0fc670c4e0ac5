// End-to-end: `sieve export` of the sample map: LAS 1.4 read back by an independent reader (Python, from the
// specification), PLY and PCD with every field, OctoMap trees loaded by the OctoMap library and by Debian's
// octomap-tools, free space carved along the rays, and bad input.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <zlib.h>

#include <filesystem>
#include <map>
#include <memory>
#include <sstream>

#include "core/classes.h"
#include "core/format.h"
#include "io/cloud_io.h"
#include "mapping/map_folder.h"
#include "planning/wavefront_planner.h"
#include "report/class_colours.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::jsonNumber;
using test::readBytes;
using test::runSieve;
using test::shell;

const std::string kSamples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";

class ExportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string set = kSamples + "/hdl32e_urban";
    try {
      map_ = test::sharedRunOutput("-q map --bin-layout xyzir " + set + "/scans -o {OUT}");
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
  }
  static std::string map_;
};
std::string ExportCli::map_;

TEST_F(ExportCli, LasReadBackByAnIndependentReaderHoldsTheMapsLabelsAndCrs) {
  test::ScratchDir dir;
  // The sample map has no coordinate reference: give its copy one, as a georeferenced input's map has.
  fs::copy(map_, dir.path("map"), fs::copy_options::recursive);
  const std::string wkt =
      "PROJCS[\"WGS 84 / UTM zone 32N\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\",6378137,"
      "298.257223563]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],PROJECTION["
      "\"Transverse_Mercator\"],UNIT[\"metre\",1],AUTHORITY[\"EPSG\",\"32632\"]]";
  test::writeBytes(dir.path("map/crs.wkt"), wkt + "\n");
  const auto r = runSieve("export " + dir.path("map") + " --to las -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto [status, json] = shell("python3 " + std::string(SIEVE_SOURCE_DIR) +
                                    "/tests/e2e/las14_reader.py " + dir.path("out/map.las"));
  if (status == 127) GTEST_SKIP() << "no python3";
  ASSERT_EQ(status, 0) << json;
  const PointCloud map = io::readCloud(dir.path("map/map.ply"));
  std::map<int, std::size_t> classes;
  double segmentSum = 0, meanX = 0;
  for (std::size_t i = 0; i < map.size(); ++i) {
    ++classes[map.classification[i]];
    segmentSum += map.segment[i];
    meanX += map.origin[0] + map.points[i].x;
  }
  meanX /= double(map.size());
  EXPECT_NE(json.find("\"version\": \"1.4\""), std::string::npos) << json;
  EXPECT_EQ(jsonNumber(json, "point_format"), 6);
  EXPECT_EQ(jsonNumber(json, "count"), double(map.size()));
  EXPECT_EQ(jsonNumber(json, "legacy_count"), 0);  // format 6: the legacy count stays 0
  EXPECT_NE(json.find("\"wkt_bit\": true"), std::string::npos) << json;
  EXPECT_NE(json.find("32632"), std::string::npos) << json;  // the WKT record, read back
  EXPECT_NE(json.find("\"inside_bounds\": true"), std::string::npos) << json;
  for (const auto& [code, n] : classes)
    EXPECT_EQ(jsonNumber(json, std::to_string(code)), double(n)) << "class " << code;
  EXPECT_NE(json.find("\"segment\""), std::string::npos) << json;
  const auto sums = json.find("\"sums\"");
  ASSERT_NE(sums, std::string::npos);
  EXPECT_EQ(jsonNumber(json.substr(sums), "segment"), segmentSum);
  const auto mean = json.find("\"mean\": [");
  ASSERT_NE(mean, std::string::npos);
  EXPECT_NEAR(std::stod(json.substr(mean + 9)), meanX, 1e-3);
  EXPECT_EQ(readBytes(dir.path("out/crs.wkt")), wkt + "\n");
}

TEST_F(ExportCli, OctomapTreesHoldTheMapAndItsClasses) {
  test::ScratchDir dir;
  const auto r = runSieve("export " + map_ + " --to all -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1)
      << "one summary line, no library chatter: " << r.err;
  EXPECT_EQ(r.out, "");
  for (const char* f : {"map.las", "map.ply", "map.pcd", "map.bt", "map.ot", "export.json"})
    EXPECT_TRUE(fs::exists(dir.path(std::string("out/") + f))) << f;
  EXPECT_FALSE(fs::exists(dir.path("out.partial")));
  const PointCloud map = io::readCloud(map_ + "/map.ply");
  // PLY and PCD keep every field and point.
  const PointCloud pcd = io::readCloud(dir.path("out/map.pcd"));
  ASSERT_EQ(pcd.size(), map.size());
  EXPECT_EQ(pcd.classification, map.classification);
  EXPECT_EQ(pcd.segment, map.segment);
  EXPECT_EQ(readBytes(dir.path("out/map.ply")), readBytes(map_ + "/map.ply"));
  // The trees, relative to the map's origin (export.json says which).
  const std::string json = readBytes(dir.path("out/export.json"));
  EXPECT_NE(json.find("\"origin\": ["), std::string::npos);
  octomap::OcTree tree(0.1);
  ASSERT_TRUE(tree.readBinary(dir.path("out/map.bt")));
  EXPECT_DOUBLE_EQ(tree.getResolution(), 0.1);
  std::size_t occupied = 0;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) occupied += tree.isNodeOccupied(*it);
  EXPECT_EQ(double(occupied), jsonNumber(json, "occupied_leaves"));
  std::unique_ptr<octomap::AbstractOcTree> read(octomap::AbstractOcTree::read(dir.path("out/map.ot")));
  auto* colour = dynamic_cast<octomap::ColorOcTree*>(read.get());
  ASSERT_NE(colour, nullptr);
  // Every non-noise point lies in an occupied leaf of both; a car point's leaf is mostly car blue.
  std::size_t checked = 0, missing = 0, carLeaves = 0, blue = 0;
  for (std::size_t i = 0; i < map.size(); i += 7) {
    if (map.classification[i] == code(PointClass::Noise)) continue;
    const auto& p = map.points[i];
    const auto* node = tree.search(p.x, p.y, p.z);
    const auto* cnode = colour->search(p.x, p.y, p.z);
    missing += !node || !tree.isNodeOccupied(node) || !cnode || !colour->isNodeOccupied(cnode);
    ++checked;
    if (cnode && map.classification[i] == code(PointClass::Car)) {
      ++carLeaves;
      const auto c = cnode->getColor();
      blue += c.b > c.r && c.b > c.g;
    }
  }
  EXPECT_GT(checked, 20000u);
  EXPECT_EQ(missing, 0u);
  EXPECT_GT(carLeaves, 100u);
  EXPECT_GT(double(blue) / double(carLeaves), 0.8);
  // The same map gives the same bytes.
  ASSERT_EQ(runSieve("-q export " + map_ + " --to all -o " + dir.path("again")).status, 0);
  for (const char* f : {"map.las", "map.pcd", "map.bt", "map.ot", "export.json"})
    EXPECT_EQ(readBytes(dir.path(std::string("again/") + f)), readBytes(dir.path(std::string("out/") + f)))
        << f;
  // Debian's octomap-tools read them too.
  if (!fs::exists("/usr/bin/convert_octree")) GTEST_SKIP() << "no octomap-tools installed";
  for (const char* f : {"map.bt", "map.ot"}) {
    const auto [status, out] = shell("/usr/bin/convert_octree " + dir.path(std::string("out/") + f) + " " +
                                     dir.path(std::string("converted_") + f + ".bt"));
    EXPECT_EQ(status, 0) << f << ": " << out;
    octomap::OcTree converted(0.1);
    ASSERT_TRUE(converted.readBinary(dir.path(std::string("converted_") + f + ".bt"))) << f;
    EXPECT_GT(converted.getNumLeafNodes(), 1000u) << f;
  }
}

TEST_F(ExportCli, CarvedFreeSpaceLiesBetweenTheSensorAndWhatItSaw) {
  test::ScratchDir dir;
  // Coarse leaves and short rays keep the ray casting quick (7 s at 0.2 m and 30 m, 45 s at 0.1 m unlimited).
  const auto r =
      runSieve("export " + map_ +
               " --to octomap --carve-free-space --octomap-resolution 0.4 --octomap-max-range 20 -o " +
               dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = readBytes(dir.path("out/export.json"));
  EXPECT_GT(jsonNumber(json, "free_leaves"), jsonNumber(json, "occupied_leaves"));
  octomap::OcTree tree(0.4);
  ASSERT_TRUE(tree.readBinary(dir.path("out/map.bt")));
  // Half way from the first sensor position to a far map point: free.
  const PointCloud map = io::readCloud(map_ + "/map.ply");
  std::size_t tested = 0, free = 0;
  for (std::size_t i = 0; i < map.size(); i += 101) {
    const auto& p = map.points[i];
    if (std::hypot(p.x, p.y) < 10 || std::hypot(p.x, p.y) > 18 ||
        map.classification[i] == code(PointClass::Noise))
      continue;
    const auto* node = tree.search(0.5 * p.x, 0.5 * p.y, 0.5 * p.z + 0.9);
    ++tested;
    free += node && !tree.isNodeOccupied(node);
  }
  ASSERT_GT(tested, 100u);
  EXPECT_GT(double(free) / double(tested), 0.7);
}

// The rasters through GDAL's own tools (gdalinfo, gdallocationinfo of Debian's gdal-bin), and the ROS grid's
// origin and row order through the map's own points.
TEST_F(ExportCli, RastersAreGeoreferencedAndTheGridIsTheRightWayUp) {
  test::ScratchDir dir;
  fs::copy(map_, dir.path("map"), fs::copy_options::recursive);
  test::writeBytes(
      dir.path("map/crs.wkt"),
      "PROJCS[\"WGS 84 / UTM zone 32N\",GEOGCS[\"WGS 84\",DATUM[\"WGS_1984\",SPHEROID[\"WGS 84\","
      "6378137,298.257223563]],PRIMEM[\"Greenwich\",0],UNIT[\"degree\",0.0174532925199433]],"
      "PROJECTION[\"Transverse_Mercator\"],PARAMETER[\"central_meridian\",9],PARAMETER["
      "\"scale_factor\",0.9996],PARAMETER[\"false_easting\",500000],UNIT[\"metre\",1],AUTHORITY["
      "\"EPSG\",\"32632\"]]\n");
  const auto r = runSieve("export " + dir.path("map") + " --to raster --cell-size 0.5 -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = readBytes(dir.path("out/export.json"));
  const int width = int(jsonNumber(json, "width")), height = int(jsonNumber(json, "height"));
  ASSERT_GT(width, 100);
  const PointCloud map = io::readCloud(dir.path("map/map.ply"));
  // The YAML's origin (relative to the map's origin) and resolution.
  const std::string yaml = readBytes(dir.path("out/traversability.yaml"));
  const auto o = yaml.find("origin: [");
  ASSERT_NE(o, std::string::npos);
  const double ox = std::stod(yaml.substr(o + 9)), oy = std::stod(yaml.substr(yaml.find(',', o) + 1));
  EXPECT_NE(yaml.find("resolution: 0.5000"), std::string::npos);
  if (!fs::exists("/usr/bin/gdalinfo")) GTEST_SKIP() << "no gdal-bin installed";
  for (const char* band : {"elevation.tif", "slope.tif", "clearance.tif"}) {
    const auto [status, info] = shell("gdalinfo -json " + dir.path(std::string("out/") + band));
    ASSERT_EQ(status, 0) << band;
    EXPECT_NE(info.find("\"size\":[\n    " + std::to_string(width) + ",\n    " + std::to_string(height)),
              std::string::npos)
        << info.substr(0, 600);
    EXPECT_NE(info.find("32632"), std::string::npos) << band << ": the map's CRS";
    EXPECT_NE(info.find("\"noDataValue\":\"NaN\""), std::string::npos) << info.substr(0, 3000);
    // North up, the top-left corner = the grid's lower-left corner (absolute) + its height.
    const auto t = info.find("\"geoTransform\":[");
    ASSERT_NE(t, std::string::npos);
    std::vector<double> g;
    std::size_t at = t + 16;
    for (int k = 0; k < 6; ++k) {
      at = info.find_first_of("-0123456789", at);
      std::size_t used = 0;
      g.push_back(std::stod(info.substr(at), &used));
      at += used;
    }
    EXPECT_NEAR(g[0], map.origin[0] + ox, 1e-6);
    EXPECT_NEAR(g[1], 0.5, 1e-9);
    EXPECT_NEAR(g[3], map.origin[1] + oy + height * 0.5, 1e-6);
    EXPECT_NEAR(g[5], -0.5, 1e-9);
  }
  // The elevation under ground points, asked of GDAL at their absolute coordinates.
  std::string coords;
  std::vector<double> groundZ;
  for (std::size_t i = 0; i < map.size() && groundZ.size() < 200; i += 97)
    if (map.classification[i] == code(PointClass::Ground)) {
      coords += formatFixed(map.origin[0] + map.points[i].x, 4) + " " +
                formatFixed(map.origin[1] + map.points[i].y, 4) + "\n";
      groundZ.push_back(map.origin[2] + map.points[i].z);
    }
  test::writeBytes(dir.path("coords.txt"), coords);
  const auto [status, values] = shell("gdallocationinfo -valonly -geoloc " + dir.path("out/elevation.tif") +
                                      " < " + dir.path("coords.txt"));
  ASSERT_EQ(status, 0);
  std::istringstream in(values);
  std::size_t near = 0, read = 0;
  for (double v; in >> v && read < groundZ.size(); ++read) near += std::abs(v - groundZ[read]) < 0.15;
  EXPECT_EQ(read, groundZ.size());
  EXPECT_GT(double(near) / double(groundZ.size()), 0.95) << near << " of " << groundZ.size();
  // The PGM's row 0 is the top: the cells of car points, found through the YAML's origin, are occupied.
  const std::string pgm = readBytes(dir.path("out/traversability.pgm"));
  const std::string head = "P5\n" + std::to_string(width) + " " + std::to_string(height) + "\n255\n";
  ASSERT_EQ(pgm.substr(0, head.size()), head);
  std::size_t cars = 0, blocked = 0, grounds = 0, free = 0;
  for (std::size_t i = 0; i < map.size(); i += 5) {
    const auto col = long(std::floor((map.points[i].x - ox) / 0.5));
    const auto row = long(height) - 1 - long(std::floor((map.points[i].y - oy) / 0.5));
    const auto value =
        std::uint8_t(pgm[head.size() + std::size_t(row) * std::size_t(width) + std::size_t(col)]);
    if (map.classification[i] == code(PointClass::Car)) {
      ++cars;
      blocked += value == 0;
    } else if (map.classification[i] == code(PointClass::Ground)) {
      ++grounds;
      free += value == 254;
    }
  }
  ASSERT_GT(cars, 500u);
  EXPECT_GT(double(blocked) / double(cars), 0.9) << blocked << " of " << cars;
  EXPECT_GT(double(free) / double(grounds), 0.6) << free << " of " << grounds;
}

// Sieve's PNGs: one IDAT of filter-0 RGB rows (src/report/png.cpp); inflated back to width, height and
// pixels.
struct Picture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;
  std::array<std::uint8_t, 3> at(int x, int y) const {
    const std::size_t k = std::size_t(y) * (1 + 3 * std::size_t(width)) + 1 + 3 * std::size_t(x);
    return {rgb[k], rgb[k + 1], rgb[k + 2]};
  }
};

Picture readPicture(const std::string& png) {
  auto u32 = [&](std::size_t k) {
    return std::uint32_t(std::uint8_t(png[k])) << 24 | std::uint32_t(std::uint8_t(png[k + 1])) << 16 |
           std::uint32_t(std::uint8_t(png[k + 2])) << 8 | std::uint32_t(std::uint8_t(png[k + 3]));
  };
  Picture p;
  p.width = int(u32(16));
  p.height = int(u32(20));
  std::string idat;
  for (std::size_t at = 8; at + 12 <= png.size(); at += 12 + u32(at))
    if (png.compare(at + 4, 4, "IDAT") == 0) idat += png.substr(at + 8, u32(at));
  p.rgb.resize(std::size_t(p.height) * (1 + 3 * std::size_t(p.width)));
  uLongf size = uLongf(p.rgb.size());
  if (uncompress(p.rgb.data(), &size, reinterpret_cast<const Bytef*>(idat.data()), uLong(idat.size())) !=
      Z_OK)
    p.rgb.clear();
  return p;
}

TEST_F(ExportCli, PicturesShowTheClassesFromAbove) {
  test::ScratchDir dir;
  const auto r = runSieve("export " + map_ + " --to picture --picture-scale 0.2 -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  const Picture classes = readPicture(readBytes(dir.path("out/map_classes.png")));
  const Picture height = readPicture(readBytes(dir.path("out/map_height.png")));
  ASSERT_FALSE(classes.rgb.empty());
  ASSERT_FALSE(height.rgb.empty());
  const PointCloud map = io::readCloud(map_ + "/map.ply");
  float minX = 1e30f, minY = 1e30f, maxX = -1e30f, maxY = -1e30f;
  for (const auto& p : map.points)
    minX = std::min(minX, p.x), maxX = std::max(maxX, p.x), minY = std::min(minY, p.y),
    maxY = std::max(maxY, p.y);
  EXPECT_EQ(classes.width, int(std::floor((maxX - minX) / 0.2)) + 1);
  EXPECT_EQ(classes.height, int(std::floor((maxY - minY) / 0.2)) + 1);
  // Pixels whose highest return is a car's are car blue, north up (row 0 the largest y).
  std::vector<float> top(std::size_t(classes.width) * std::size_t(classes.height), -1e30f);
  std::vector<std::uint8_t> topClass(top.size(), 0);
  for (std::size_t i = 0; i < map.size(); ++i) {
    const int x = int(std::floor((map.points[i].x - minX) / 0.2));
    const int y = classes.height - 1 - int(std::floor((map.points[i].y - minY) / 0.2));
    const std::size_t k = std::size_t(y) * std::size_t(classes.width) + std::size_t(x);
    if (map.points[i].z > top[k]) top[k] = map.points[i].z, topClass[k] = map.classification[i];
  }
  std::size_t cars = 0, blue = 0;
  for (std::size_t k = 0; k < top.size(); ++k) {
    const int x = int(k % std::size_t(classes.width)), y = int(k / std::size_t(classes.width));
    if (topClass[k] != code(PointClass::Car) || (x < 130 && y < 110)) continue;  // (not under the legend)
    ++cars;
    blue += classes.at(x, y) == classColour(code(PointClass::Car));
  }
  ASSERT_GT(cars, 200u);
  EXPECT_GT(double(blue) / double(cars), 0.95) << blue << " of " << cars;
  // The scale bar: a black run along the bottom left.
  int black = 0;
  for (int x = 10; x < classes.width / 3; ++x)
    black += classes.at(x, classes.height - 15) == std::array<std::uint8_t, 3>{0, 0, 0};
  EXPECT_GT(black, classes.width / 10);
}

TEST_F(ExportCli, BadInputFailsWithOneLineAndLeavesNothing) {
  test::ScratchDir dir;
  auto refuse = [&](const std::string& args, const std::string& says, bool oneLine = true) {
    const auto r = runSieve("export " + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
    if (oneLine) {
      EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    }
    EXPECT_EQ(r.out, "");
  };
  refuse(dir.path("missing") + " -o " + dir.path("out"), "missing");
  EXPECT_FALSE(fs::exists(dir.path("out")));
  fs::create_directories(dir.path("half"));
  test::writeBytes(dir.path("half/poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n");
  refuse(dir.path("half") + " -o " + dir.path("out"), "half");
  EXPECT_FALSE(fs::exists(dir.path("out")));
  EXPECT_FALSE(fs::exists(dir.path("out.partial")));
  fs::create_directories(dir.path("mine"));
  test::writeBytes(dir.path("mine/notes.txt"), "keep me");
  refuse(map_ + " -o " + dir.path("mine"), "not an export folder");
  EXPECT_EQ(readBytes(dir.path("mine/notes.txt")), "keep me");
  refuse(map_ + " --to raster --max-raster-cells 1000 -o " + dir.path("out"), "max-raster-cells");
  EXPECT_FALSE(fs::exists(dir.path("out")));
  EXPECT_FALSE(fs::exists(dir.path("out.partial")));
  // A usage error (CLI11 adds its "Run with --help" line).
  refuse(map_ + " --to geojson -o " + dir.path("out"), "geojson", false);
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

// sieve plan on the same mapped sample (the fixture's map).
class PlanCli : public ExportCli {};

TEST_F(PlanCli, APathAlongTheRoadAndAnUnreachableGoalSkipped) {
  test::ScratchDir dir;
  // The map's origin is (0, 0, 0): goals in absolute coordinates are the map's own. The first is 9.5 m down
  // the road the car drove; the second lies in a part of the map no return reached (unknown: not
  // traversable).
  test::writeBytes(dir.path("goals.csv"), "x,y\n9.5,0\n0,50\n");
  const auto r = runSieve("plan " + map_ + " --goals " + dir.path("goals.csv") + " -o " + dir.path("plan"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("1 of 2 goals reached"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("unreachable, skipped: goal 2"), std::string::npos) << r.err;
  for (const char* f : {"plan.csv", "plan.json", "plan.png", "plan_map.png"})
    EXPECT_TRUE(fs::exists(dir.path(std::string("plan/") + f))) << f;
  const std::string json = readBytes(dir.path("plan/plan.json"));
  // Measured 9.5 m: straight down the driven strip.
  EXPECT_NEAR(jsonNumber(json, "length_m"), 9.5, 1.0);
  const std::string csv = readBytes(dir.path("plan/plan.csv"));
  EXPECT_EQ(csv.rfind("leg,x,y\n", 0), 0u);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 15);
  // The same on the mean elevation map (no overhang on this road).
  ASSERT_EQ(runSieve("-q plan " + map_ + " --goals " + dir.path("goals.csv") + " --terrain mean-map -o " +
                     dir.path("mean"))
                .status,
            0);
  EXPECT_NEAR(jsonNumber(readBytes(dir.path("mean/plan.json")), "length_m"), 9.5, 1.0);
}

TEST_F(PlanCli, BadGoalsFailWithOneLineAndLeaveNothing) {
  test::ScratchDir dir;
  auto refuse = [&](const std::string& goals, const std::string& says) {
    test::writeBytes(dir.path("goals.csv"), goals);
    const auto r = runSieve("plan " + map_ + " --goals " + dir.path("goals.csv") + " -o " + dir.path("plan"));
    EXPECT_EQ(r.status, 2) << goals << "\n" << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(dir.path("plan")));
    EXPECT_FALSE(fs::exists(dir.path("plan.partial")));
  };
  refuse("5000,5000\n", "outside the map");
  refuse("1,2\nthree,4\n", "line 2");
  refuse("x,y\n", "no goal");
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

// sieve plan on a simulated park drive whose path passes under tree canopies and a rope at 2.4 m ([B]
// §2.3.3): 30 HDL-32E frames, mapped without classes.
class ParkPlan : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    try {
      const std::string scene =
          test::sharedRunOutput("-q --sensor hdl32e simulate --scene park --seed 203 --frames 30 -o {OUT}");
      map_ = test::sharedRunOutput("-q map --bin-layout xyzir --no-classify " + scene + "/scans -o {OUT}");
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
  }
  static std::string map_;
};
std::string ParkPlan::map_;

// Goals on every traversable cell under an overhang the robot clears, 5-30 m from the start, each planned
// alone from the start on both terrains: the overhang-aware planner reaches more of them, or the same by
// shorter paths in total ([B] reports 8 % on its scene). Not for every goal: the mean map also lets the
// robot through a thin low obstacle whose few returns barely raise a cell's mean, which the clearance test
// blocks.
TEST_F(ParkPlan, UnderTheOverhangsTheOverhangAwarePathsAreShorter) {
  const MapFolder map = readMapFolder(map_);
  std::vector<std::array<double, 2>> trajectory;
  for (const auto& pose : map.poses.poses) trajectory.push_back({pose(0, 3), pose(1, 3)});  // origin 0
  ASSERT_EQ(map.map.origin, (std::array<double, 3>{0, 0, 0}));
  PlanParams overhang;
  PlanParams meanMap = overhang;
  meanMap.terrain = PlanTerrain::MeanMap;
  const MapRasters rasters = computeRasters(map.map, overhang.raster, "map");
  const std::array<double, 2> start = trajectory.front();
  std::vector<std::array<double, 2>> goals;
  for (int row = 0; row < rasters.height; ++row)
    for (int col = 0; col < rasters.width; ++col) {
      const std::size_t k = std::size_t(row) * rasters.width + col;
      const std::array<double, 2> at{rasters.lowerLeft[0] + (col + 0.5) * rasters.cell,
                                     rasters.lowerLeft[1] + (rasters.height - 1 - row + 0.5) * rasters.cell};
      const double distance = std::hypot(at[0] - start[0], at[1] - start[1]);
      if (rasters.traversable[k] == 254 && rasters.clearance[k] >= overhang.raster.robotHeight &&
          distance >= 5 && distance <= 30)
        goals.push_back(at);
    }
  ASSERT_GE(goals.size(), 40u) << "the drive passes under canopies and the rope";
  const PlanGrid overhangGrid = planGrid(map.map, trajectory, overhang, "map");
  const PlanGrid meanGrid = planGrid(map.map, trajectory, meanMap, "map");
  int reachedOverhang = 0, reachedMean = 0, longerOnMean = 0, both = 0;
  double lengthOverhang = 0, lengthMean = 0;
  for (std::size_t g = 0; g < goals.size(); g += goals.size() / 40) {  // 40 goals spread over the cells
    const PlanLeg a = planThroughGoals(overhangGrid, start, {goals[g]}, "goals").legs[0];
    const PlanLeg b = planThroughGoals(meanGrid, start, {goals[g]}, "goals").legs[0];
    reachedOverhang += a.reached;
    reachedMean += b.reached;
    if (a.reached && b.reached) {
      ++both;
      lengthOverhang += a.length;
      lengthMean += b.length;
      longerOnMean += b.length > a.length + 0.01;
    }
  }
  std::printf(
      "goals under overhangs: overhang-aware reached %d, mean map %d; on the %d both reached, "
      "%.1f m against %.1f m (mean map longer for %d)\n",
      reachedOverhang, reachedMean, both, lengthOverhang, lengthMean, longerOnMean);
  EXPECT_GE(reachedOverhang, reachedMean);
  EXPECT_GT(reachedOverhang + longerOnMean, reachedMean) << "the overhangs make no difference";
  EXPECT_LE(lengthOverhang, lengthMean);
}

// The drive's end lies past the rope (2.4 m above the path, posts 3 m either side): a 1.5 m robot goes
// straight under it, a 3 m one around a post.
TEST_F(ParkPlan, TheRopeIsPassedUnderWhenHighEnoughAndAroundOtherwise) {
  test::ScratchDir dir;
  const MapFolder map = readMapFolder(map_);
  const auto& first = map.poses.poses.front();
  const auto& last = map.poses.poses.back();
  const double straight = std::hypot(last(0, 3) - first(0, 3), last(1, 3) - first(1, 3));
  test::writeBytes(dir.path("goals.csv"),
                   formatFixed(last(0, 3), 2) + "," + formatFixed(last(1, 3), 2) + "\n");
  auto lengthFor = [&](const std::string& height) {
    const std::string out = dir.path("plan" + height);
    const auto r = runSieve("-q plan " + map_ + " --goals " + dir.path("goals.csv") + " --robot-height " +
                            height + " -o " + out);
    EXPECT_EQ(r.status, 0) << r.err;
    const std::string json = readBytes(out + "/plan.json");
    EXPECT_NE(json.find("\"reached\": true"), std::string::npos) << json;
    return jsonNumber(json, "length_m");
  };
  const double under = lengthFor("1.5"), around = lengthFor("3.0");
  EXPECT_LT(under, straight + 1.0) << "a 0.5 m grid's 8-connected path along a straight drive";
  EXPECT_GT(around, under + 2.0) << "around a post 3 m off the path";
}

// sieve report on the mapped sample, twice over (two sections and the totals).
class ReportCli : public ExportCli {};

TEST_F(ReportCli, TwoMapsMakeOnePageWithTheirSectionsAndTotals) {
  test::ScratchDir dir;
  fs::copy(map_, dir.path("again"), fs::copy_options::recursive);
  const auto r = runSieve("report " + map_ + " " + dir.path("again") + " -o " + dir.path("report.html"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = readBytes(dir.path("report.json"));
  EXPECT_EQ(jsonNumber(json, "frames"), 20);
  const auto totals = json.find("\"totals\"");
  ASSERT_NE(totals, std::string::npos);
  EXPECT_EQ(jsonNumber(json.substr(totals), "maps"), 2);
  EXPECT_EQ(jsonNumber(json.substr(totals), "map_points"), 2 * jsonNumber(json, "map_points"));
  const std::string html = readBytes(dir.path("report.html"));
  EXPECT_NE(html.find("<h2>again</h2>"), std::string::npos);
  EXPECT_NE(html.find("data:image/png;base64,"), std::string::npos);
  // Deterministic: the same folders give the same page.
  ASSERT_EQ(runSieve("-q report " + map_ + " " + dir.path("again") + " -o " + dir.path("b.html")).status, 0);
  EXPECT_EQ(readBytes(dir.path("b.html")), html);
  const std::string browser = test::findBrowser();
  if (browser.empty()) GTEST_SKIP() << "no Chromium installed (Debian: apt-get install chromium)";
  const auto [status, dom] = test::renderInBrowser(browser, dir.path("report.html"), dir.path("profile"));
  ASSERT_EQ(status, 0);
  // The two map pictures and a thumbnail per segment of each.
  std::size_t segments = 0;
  for (const std::string& map : {map_, dir.path("again")}) {
    const std::string csv = readBytes(map + "/segments.csv");
    segments += std::size_t(std::count(csv.begin(), csv.end(), '\n')) - 1;
  }
  const std::string shown =
      std::to_string(2 + segments) + " of " + std::to_string(2 + segments) + " pictures shown";
  EXPECT_NE(dom.find(shown), std::string::npos) << shown << "\n" << dom.substr(0, 1500);
  EXPECT_NE(dom.find("Sieve mission report"), std::string::npos);
}

TEST_F(ReportCli, BadInputFailsWithOneLineAndLeavesNothing) {
  test::ScratchDir dir;
  const auto r = runSieve("report " + map_ + " " + dir.path("missing") + " -o " + dir.path("report.html"));
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("missing"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(dir.path("report.html")));
  EXPECT_FALSE(fs::exists(dir.path("report.json")));
  const auto folder = runSieve("report " + map_ + " -o " + dir.root().string());
  EXPECT_EQ(folder.status, 2) << folder.err;
  EXPECT_NE(folder.err.find("is a folder"), std::string::npos) << folder.err;
}

}  // namespace
}  // namespace sieve

// End-to-end: `sieve export` of the sample map: LAS 1.4 read back by an independent reader (Python, from the
// specification), PLY and PCD with every field, OctoMap trees loaded by the OctoMap library and by Debian's
// octomap-tools, free space carved along the rays, and bad input.
#include <gtest/gtest.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <filesystem>
#include <map>
#include <memory>

#include "core/classes.h"
#include "io/cloud_io.h"
#include "report/class_colours.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::jsonNumber;
using test::readBytes;
using test::runSieve;

const std::string kSamples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";

class ExportCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scratch_ = new test::ScratchDir;
    const std::string set = kSamples + "/hdl32e_urban";
    const auto r = runSieve("-q map --bin-layout xyzir " + set + "/scans -o " + scratch_->path("map"));
    ASSERT_EQ(r.status, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete scratch_;
    scratch_ = nullptr;
  }
  static test::ScratchDir* scratch_;
};
test::ScratchDir* ExportCli::scratch_ = nullptr;

// The output of a shell command (stderr to /dev/null) and its exit status.
std::pair<int, std::string> shell(const std::string& command) {
  std::string out;
  FILE* pipe = popen((command + " 2>/dev/null").c_str(), "r");
  if (!pipe) return {-1, out};
  char buf[4096];
  std::size_t got;
  while ((got = fread(buf, 1, sizeof buf, pipe)) > 0) out.append(buf, got);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

TEST_F(ExportCli, LasReadBackByAnIndependentReaderHoldsTheMapsLabelsAndCrs) {
  test::ScratchDir dir;
  // The sample map has no coordinate reference: give its copy one, as a georeferenced input's map has.
  fs::copy(scratch_->path("map"), dir.path("map"), fs::copy_options::recursive);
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
  const auto r = runSieve("export " + scratch_->path("map") + " --to all -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1)
      << "one summary line, no library chatter: " << r.err;
  EXPECT_EQ(r.out, "");
  for (const char* f : {"map.las", "map.ply", "map.pcd", "map.bt", "map.ot", "export.json"})
    EXPECT_TRUE(fs::exists(dir.path(std::string("out/") + f))) << f;
  EXPECT_FALSE(fs::exists(dir.path("out.partial")));
  const PointCloud map = io::readCloud(scratch_->path("map/map.ply"));
  // PLY and PCD keep every field and point.
  const PointCloud pcd = io::readCloud(dir.path("out/map.pcd"));
  ASSERT_EQ(pcd.size(), map.size());
  EXPECT_EQ(pcd.classification, map.classification);
  EXPECT_EQ(pcd.segment, map.segment);
  EXPECT_EQ(readBytes(dir.path("out/map.ply")), readBytes(scratch_->path("map/map.ply")));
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
  ASSERT_EQ(runSieve("-q export " + scratch_->path("map") + " --to all -o " + dir.path("again")).status, 0);
  for (const char* f : {"map.las", "map.pcd", "map.bt", "map.ot", "export.json"})
    EXPECT_EQ(readBytes(dir.path(std::string("again/") + f)), readBytes(dir.path(std::string("out/") + f))) << f;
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
      runSieve("export " + scratch_->path("map") +
               " --to octomap --carve-free-space --octomap-resolution 0.4 --octomap-max-range 20 -o " +
               dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = readBytes(dir.path("out/export.json"));
  EXPECT_GT(jsonNumber(json, "free_leaves"), jsonNumber(json, "occupied_leaves"));
  octomap::OcTree tree(0.4);
  ASSERT_TRUE(tree.readBinary(dir.path("out/map.bt")));
  // Half way from the first sensor position to a far map point: free.
  const PointCloud map = io::readCloud(scratch_->path("map/map.ply"));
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
  refuse(scratch_->path("map") + " -o " + dir.path("mine"), "not an export folder");
  EXPECT_EQ(readBytes(dir.path("mine/notes.txt")), "keep me");
  // A usage error (CLI11 adds its "Run with --help" line).
  refuse(scratch_->path("map") + " --to raster -o " + dir.path("out"), "raster", false);
}

}  // namespace
}  // namespace sieve

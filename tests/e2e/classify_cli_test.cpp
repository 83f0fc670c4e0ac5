// End-to-end: `sieve classify`, `sieve templates build`, `sieve evaluate classify` and `sieve map`'s
// classification on the sample sequence mapped with its truth, bad input, and the report in a real browser.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <sstream>

#include "core/classes.h"
#include "io/cloud_io.h"
#include "io/segment_set.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::jsonNumber;
using test::readBytes;
using test::runSieve;
using test::writeBytes;

const std::string kSamples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";

std::size_t lines(const std::string& text) {
  return std::size_t(std::count(text.begin(), text.end(), '\n'));
}

// The sample HDL-32E sequence mapped once with its truth (segments/truth.csv) and no classes.
class ClassifyCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const std::string set = kSamples + "/hdl32e_urban";
    try {
      map_ = test::sharedRunOutput("-q map --bin-layout xyzir " + set + "/scans -o {OUT} --truth " + set +
                                   " --no-classify");
    } catch (const std::exception& e) {
      FAIL() << e.what();
    }
  }
  // A fresh copy of the mapped folder (classify writes into it).
  static std::string mapCopy(const test::ScratchDir& dir, const std::string& name) {
    fs::copy(map_, dir.path(name), fs::copy_options::recursive);
    return dir.path(name);
  }
  static std::string map_;
};
std::string ClassifyCli::map_;

// segment id -> class column of a table whose first columns are `segment,class` (segments.csv) or
// `file,class,segment` (labels.csv).
std::map<std::uint32_t, std::string> classesOf(const std::string& csv, bool labelsLayout) {
  std::map<std::uint32_t, std::string> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
    if (f.size() < 3) continue;
    out[std::uint32_t(std::stoul(labelsLayout ? f[2] : f[0]))] = f[1];
  }
  return out;
}

TEST_F(ClassifyCli, AMapFolderIsClassifiedInPlaceAndScoredAgainstItsTruth) {
  test::ScratchDir dir;
  const std::string map = mapCopy(dir, "map");
  const auto r = runSieve("classify " + map + " -o " + dir.path("out"));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* file : {"report.json", "report.csv", "report.html", "timings.json", "map/results.csv"})
    EXPECT_TRUE(fs::exists(dir.path(std::string("out/") + file))) << file;
  const auto segments = classesOf(readBytes(map + "/segments.csv"), false);
  ASSERT_GT(segments.size(), 100u);
  EXPECT_EQ(lines(readBytes(dir.path("out/map/results.csv"))), segments.size() + 1);
  // The three tables agree (labels.csv leaves an unknown segment's class empty), and map.ply's object points
  // carry their segment's class code (unknown: 1).
  auto expectedLabels = segments;
  for (auto& [id, c] : expectedLabels)
    if (c == "unknown") c.clear();
  EXPECT_EQ(classesOf(readBytes(map + "/segments/labels.csv"), true), expectedLabels);
  const PointCloud cloud = io::readCloud(map + "/map.ply");
  ASSERT_EQ(cloud.segment.size(), cloud.size());
  std::size_t checked = 0, mismatched = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto it = segments.find(cloud.segment[i]);
    if (cloud.segment[i] == 0 || it == segments.end()) continue;
    const std::uint8_t expected = it->second == "unknown" ? 1 : io::segmentSetClassCode(it->second);
    mismatched += cloud.classification[i] != expected;
    ++checked;
  }
  EXPECT_GT(checked, 10000u);
  EXPECT_EQ(mismatched, 0u);
  // Scored against segments/truth.csv with the shipped library: measured 66.2 % (the sample's many small wall
  // fragments; docs/classification.md).
  const std::string report = readBytes(dir.path("out/report.json"));
  EXPECT_GE(jsonNumber(report, "accuracy"), 0.6) << report.substr(0, 400);
  // Classifying again gives the same bytes (the truth is read from truth.csv, not from the classes written).
  const std::string ply = readBytes(map + "/map.ply");
  ASSERT_EQ(runSieve("-q classify " + map + " -o " + dir.path("again") + " --threads 1").status, 0);
  EXPECT_EQ(readBytes(dir.path("again/map/results.csv")), readBytes(dir.path("out/map/results.csv")));
  EXPECT_EQ(readBytes(dir.path("again/report.csv")), readBytes(dir.path("out/report.csv")));
  EXPECT_EQ(readBytes(map + "/map.ply"), ply);
}

TEST_F(ClassifyCli, LeaveOneOutScoresEveryMethod) {
  const auto r = runSieve("evaluate classify --json --method all --segments " + map_);
  ASSERT_EQ(r.status, 0) << r.err;
  auto accuracyOf = [&](const std::string& method, int k) {
    const auto at = r.out.find("{\"method\": \"" + method + "\", \"k\": " + std::to_string(k) + ",");
    return at == std::string::npos ? -1.0 : jsonNumber(r.out.substr(at), "accuracy");
  };
  // Measured on the 151 segments: icp 84.1 %, spin K = 1 83.4 %, pca K = 1 77.5 %.
  EXPECT_GE(accuracyOf("icp", 0), 0.78);
  EXPECT_GE(accuracyOf("spin", 1), 0.78);
  EXPECT_GE(accuracyOf("pca", 1), 0.72);
  EXPECT_GE(accuracyOf("spin", 11), 0.6);
  EXPECT_EQ(jsonNumber(r.out, "scored"), 151);
}

TEST_F(ClassifyCli, ALibraryBuiltFromAMapFindsItsOwnSegments) {
  test::ScratchDir dir;
  const auto b = runSieve("templates build --segments " + map_ + " -o " + dir.path("lib"));
  ASSERT_EQ(b.status, 0) << b.err;
  const auto library = io::readSegmentSet(dir.path("lib"));
  ASSERT_GT(library.size(), 50u);
  for (const auto& t : library) {
    EXPECT_GE(t.cloud.size(), 50u) << t.file;   // min-template-points
    EXPECT_LE(t.cloud.size(), 800u) << t.file;  // max-template-points
  }
  // Each segment large enough to be a template is matched to itself: its own class.
  const std::string map = mapCopy(dir, "map");
  ASSERT_EQ(
      runSieve("-q classify " + map + " --templates " + dir.path("lib") + " -o " + dir.path("out")).status,
      0);
  std::istringstream csv(readBytes(dir.path("out/report.csv")));
  std::string line;
  std::getline(csv, line);
  std::size_t large = 0, right = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
    ASSERT_GE(f.size(), 8u) << line;
    if (std::stoul(f[3]) < 400) continue;  // points (before thinning)
    ++large;
    right += f[4] == f[7];
  }
  EXPECT_GT(large, 20u);
  EXPECT_GE(double(right) / double(large), 0.95) << right << " of " << large;
}

TEST_F(ClassifyCli, MapClassifiesWithTheShippedTemplates) {
  test::ScratchDir dir;
  const std::string set = kSamples + "/hdl32e_urban";
  const auto r = runSieve("map --bin-layout xyzir " + set + "/scans -o " + dir.path("map"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find(" car, "), std::string::npos) << r.err;
  const auto classes = classesOf(readBytes(dir.path("map/segments.csv")), false);
  std::size_t known = 0;
  for (const auto& [id, c] : classes) known += c != "unknown" && !c.empty();
  EXPECT_GT(double(known) / double(classes.size()), 0.8);
}

// A segment set written by hand: one .xyz file per segment.
void writeSet(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& filesAndClasses,
              const std::vector<std::string>& bodies) {
  fs::create_directories(dir);
  std::string csv = "file,class,segment,ground_z\n";
  for (std::size_t k = 0; k < filesAndClasses.size(); ++k) {
    csv += filesAndClasses[k].first + "," + filesAndClasses[k].second + "," + std::to_string(k + 1) + ",0\n";
    if (k < bodies.size()) writeBytes(dir + "/" + filesAndClasses[k].first, bodies[k]);
  }
  writeBytes(dir + "/labels.csv", csv);
}

TEST_F(ClassifyCli, BadInputIsRefusedWithOneLineOrClassifiedUnknown) {
  test::ScratchDir dir;
  auto refuse = [&](const std::string& args, const std::string& says) {
    const auto r = runSieve(args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
    EXPECT_FALSE(fs::exists(dir.path("out"))) << args;
    EXPECT_FALSE(fs::exists(dir.path("out.partial"))) << args;
  };
  refuse("classify " + dir.path("missing") + " -o " + dir.path("out"), "missing");
  // A folder that is neither a segment set nor a map folder.
  fs::create_directories(dir.path("empty"));
  refuse("classify " + dir.path("empty") + " -o " + dir.path("out"), "empty");
  // labels.csv naming a file that is not there.
  writeSet(dir.path("lost"), {{"a.xyz", "car"}, {"gone.xyz", "car"}}, {"0 0 0\n1 0 0\n0 1 0\n"});
  refuse("classify " + dir.path("lost") + " -o " + dir.path("out"), "gone.xyz");
  // Template libraries: no templates, a class nobody knows.
  writeSet(dir.path("none"), {}, {});
  refuse("classify " + map_ + " --templates " + dir.path("none") + " -o " + dir.path("out"), "none");
  writeSet(dir.path("odd"), {{"b.xyz", "bicycle"}}, {"0 0 0\n1 0 0\n0 1 0\n"});
  refuse("classify " + map_ + " --templates " + dir.path("odd") + " -o " + dir.path("out"), "bicycle");
  refuse("templates build --segments " + dir.path("none") + " -o " + dir.path("out"), "none");
  // Empty and one-point segments have no shape: unknown, by every method.
  writeSet(dir.path("tiny"), {{"empty.xyz", ""}, {"one.xyz", ""}, {"nan.xyz", ""}},
           {"", "3 4 0.5\n", "nan nan nan\n"});
  for (const char* method : {"icp", "spin", "pca"}) {
    const auto r = runSieve(std::string("-q classify --method ") + method + " " + dir.path("tiny") + " -o " +
                            dir.path(std::string("tiny_") + method));
    ASSERT_EQ(r.status, 0) << method << ": " << r.err;
    const std::string results = readBytes(dir.path(std::string("tiny_") + method + "/tiny/results.csv"));
    EXPECT_EQ(std::count(results.begin(), results.end(), '\n'), 4) << results;
    std::size_t unknowns = 0;
    for (auto at = results.find(",unknown,"); at != std::string::npos; at = results.find(",unknown,", at + 1))
      ++unknowns;
    EXPECT_EQ(unknowns, 3u) << method << "\n" << results;
  }
}

// Real segments: KITTI 00 scan 0 cut by `sieve segment` (segments of at least 50 points, each labelled by its
// points' majority SemanticKITTI class), leave-one-out over the classes with 3 or more segments (car, pole,
// tree, wall: 54 segments); and the two real object boxes against the shipped library.
TEST_F(ClassifyCli, RealKittiSegmentsAndObjectBoxes) {
  SIEVE_REQUIRE_DATA("kitti00/000000.label");
  test::ScratchDir dir;
  const std::string kitti = test::dataDir() + "/kitti00/000000";
  ASSERT_EQ(runSieve("-q segment " + kitti + ".bin -o " + dir.path("scan.ply") + " --segments-dir " +
                     dir.path("set") + " --truth " + kitti + ".label --min-segment-points 50")
                .status,
            0);
  const auto r = runSieve("evaluate classify --json --method all --segments " + dir.path("set"));
  ASSERT_EQ(r.status, 0) << r.err;
  auto accuracyOf = [&](const std::string& method, int k) {
    const auto at = r.out.find("{\"method\": \"" + method + "\", \"k\": " + std::to_string(k) + ",");
    return at == std::string::npos ? -1.0 : jsonNumber(r.out.substr(at), "accuracy");
  };
  EXPECT_EQ(jsonNumber(r.out, "scored"), 54);
  // Measured: icp 51.9 %, spin K = 11 64.8 %, pca K = 1 53.7 % (docs/classification.md: far below [B]'s
  // 92.1 %; the scan's trees come in fragments that look like walls).
  EXPECT_GE(accuracyOf("icp", 0), 0.45);
  EXPECT_GE(accuracyOf("spin", 11), 0.58);
  EXPECT_GE(accuracyOf("pca", 1), 0.48);
  // The Waymo car box (x y z intensity elongation) and the KITTI pedestrian box, object-centred: the ground
  // under each is its lowest points'.
  ASSERT_TRUE(fs::exists(test::dataDir() + "/objects/0_Car_0.bin"));
  fs::create_directories(dir.path("boxes"));
  ASSERT_EQ(runSieve("-q convert --bin-layout xyzie " + test::dataDir() + "/objects/0_Car_0.bin " +
                     dir.path("boxes/car.ply"))
                .status,
            0);
  ASSERT_EQ(runSieve("-q convert " + test::dataDir() + "/objects/0_Pedestrian_0.bin " +
                     dir.path("boxes/pedestrian.ply"))
                .status,
            0);
  writeBytes(dir.path("boxes/labels.csv"),
             "file,class,segment,ground_z\ncar.ply,car,1,\npedestrian.ply,pedestrian,2,\n");
  ASSERT_EQ(runSieve("-q classify " + dir.path("boxes") + " -o " + dir.path("out")).status, 0);
  const std::string results = readBytes(dir.path("out/boxes/results.csv"));
  EXPECT_NE(results.find("car.ply,1,car,"), std::string::npos) << results;
  EXPECT_NE(results.find("pedestrian.ply,2,pedestrian,"), std::string::npos) << results;
}

// The report in headless Chromium: the page's own script counts the pictures that decoded.
TEST_F(ClassifyCli, TheReportShowsEveryPictureInABrowser) {
  const std::string browser = test::findBrowser();
  if (browser.empty()) GTEST_SKIP() << "no Chromium installed (Debian: apt-get install chromium)";
  test::ScratchDir dir;
  const std::string map = mapCopy(dir, "map");
  ASSERT_EQ(runSieve("-q classify " + map + " -o " + dir.path("out")).status, 0);
  const auto [status, rendered] =
      test::renderInBrowser(browser, dir.path("out/report.html"), dir.path("profile"));
  ASSERT_EQ(status, 0);
  const std::size_t segments = classesOf(readBytes(map + "/segments.csv"), false).size();
  const std::string expected =
      std::to_string(segments) + " of " + std::to_string(segments) + " pictures shown";
  EXPECT_NE(rendered.find(expected), std::string::npos) << rendered.substr(0, 2000);
  EXPECT_NE(rendered.find("Confusion matrices"), std::string::npos);
}

}  // namespace
}  // namespace sieve

// End-to-end: the real `sieve` binary on real and generated files. Exit codes, messages, outputs, config
// precedence and determinism as the README states them.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "io/cloud_io.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

using test::jsonNumber;
using test::RunResult;
using test::runSieve;

std::string lastLine(const std::string& text) {
  std::string t = text;
  while (!t.empty() && t.back() == '\n') t.pop_back();
  auto nl = t.rfind('\n');
  return nl == std::string::npos ? t : t.substr(nl + 1);
}

TEST(Cli, VersionHelpAndBadUsage) {
  auto v = runSieve("--version");
  EXPECT_EQ(v.status, 0);
  EXPECT_NE(v.out.find("sieve 0."), std::string::npos);
  auto h = runSieve("--help");
  EXPECT_EQ(h.status, 0);
  EXPECT_NE(h.out.find("info"), std::string::npos);
  EXPECT_NE(h.out.find("convert"), std::string::npos);
  EXPECT_EQ(runSieve("convert --help").status, 0);
  EXPECT_EQ(runSieve("info --no-such-flag x.bin").status, 2);
  EXPECT_EQ(runSieve("").status, 2);
  EXPECT_EQ(runSieve("frobnicate").status, 2);
}

TEST(Cli, InfoReportsEveryRealFile) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  const std::string d = test::dataDir();
  struct Expect {
    std::string file, points, extra;
  };
  const std::vector<Expect> cases = {
      {"kitti00/000000.bin", "124668", "\"sensor\": \"hdl64e\""},
      {"registration_pair/251370668.pcd", "69088", "\"sensor\": \"hdl32e\""},
      {"registration_pair/251371071.pcd", "", "\"sensor\": \"hdl32e\""},
      {"velodyne_vlp16/reference_1673400472138016708.pcd", "14831", "\"sensor\": \"vlp16\""},
      {"ouster128/000000.pcd", "240000", "\"width\": 1875, \"height\": 128"},
      {"als/Megaplot.las", "81590", "\"las_point_format\": 1"},
      {"tls/pine_plot.las", "114024", "\"sensor\": null"},
      {"objects/0_Pedestrian_0.bin", "377", "\"fields\""},
  };
  for (const auto& c : cases) {
    auto r = runSieve("info --json " + d + "/" + c.file);
    ASSERT_EQ(r.status, 0) << c.file << ": " << r.err;
    if (!c.points.empty()) {
      EXPECT_NE(r.out.find("\"points\": " + c.points + ","), std::string::npos) << r.out;
    }
    EXPECT_NE(r.out.find(c.extra), std::string::npos) << r.out;
  }
  auto nuscenes = runSieve("info --json --bin-layout xyzir " + d + "/nuscenes_hdl32e/nuscenes_lidar_top.bin");
  EXPECT_NE(nuscenes.out.find("\"rings\": 32, \"columns\": 1084"), std::string::npos) << nuscenes.out;
  // Waymo's 5-float box (x y z intensity elongation): 6,060 bytes fit 5 floats only, and the 5th is no ring.
  auto car = runSieve("info --json " + d + "/objects/0_Car_0.bin");
  EXPECT_EQ(car.status, 0) << car.err;
  EXPECT_NE(car.out.find("\"points\": 303,"), std::string::npos) << car.out;
  EXPECT_NE(car.out.find("elongation"), std::string::npos) << car.out;
}

TEST(Cli, ConvertChainThroughEveryFormatIsLossless) {
  test::ScratchDir dir;
  PointCloud cloud = test::makeTestCloud(2000, 21, false);
  // LAS stores coordinates at 1 mm: start from millimetre coordinates so every step is exact.
  for (auto& p : cloud.points) {
    p.x = float(std::round(p.x * 1000.0) / 1000.0);
    p.y = float(std::round(p.y * 1000.0) / 1000.0);
    p.z = float(std::round(p.z * 1000.0) / 1000.0);
  }
  io::writeCloud(cloud, dir.path("a.ply"));
  const std::vector<std::string> chain = {"a.ply", "b.pcd", "c.las", "d.xyz", "e.ply", "f.pcd"};
  for (std::size_t k = 1; k < chain.size(); ++k) {
    auto r = runSieve("convert " + dir.path(chain[k - 1]) + " " + dir.path(chain[k]) +
                      " --pcd-encoding binary_compressed");
    ASSERT_EQ(r.status, 0) << chain[k] << ": " << r.err;
  }
  PointCloud back = io::readCloud(dir.path("f.pcd"));
  ASSERT_EQ(back.size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_NEAR(back.points[i].x, cloud.points[i].x, 1e-6);
    EXPECT_NEAR(back.points[i].y, cloud.points[i].y, 1e-6);
  }
  for (const char* name :
       {"intensity", "ring", "time", "return", "classification", "segment", "reflectivity", "range_m"})
    test::expectSameAttribute(cloud, back, name);
}

TEST(Cli, ConvertIsDeterministic) {
  test::ScratchDir dir;
  io::writeCloud(test::makeTestCloud(500, 4), dir.path("in.ply"));
  for (const char* ext : {".las", ".pcd", ".ply", ".xyz", ".bin"}) {
    ASSERT_EQ(runSieve("convert " + dir.path("in.ply") + " " + dir.path(std::string("x1") + ext)).status, 0);
    ASSERT_EQ(runSieve("convert " + dir.path("in.ply") + " " + dir.path(std::string("x2") + ext)).status, 0);
    EXPECT_EQ(test::readBytes(dir.path(std::string("x1") + ext)),
              test::readBytes(dir.path(std::string("x2") + ext)))
        << ext;
  }
}

TEST(Cli, BadInputExitsTwoWithOneLineAndNoOutput) {
  test::ScratchDir dir;
  auto missing = runSieve("convert " + dir.path("missing.bin") + " " + dir.path("out.ply"));
  EXPECT_EQ(missing.status, 2);
  EXPECT_EQ(std::count(missing.err.begin(), missing.err.end(), '\n'), 1) << missing.err;
  EXPECT_NE(missing.err.find(dir.path("missing.bin")), std::string::npos);
  test::writeBytes(dir.path("bad.pcd"),
                   "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 10\nHEIGHT 1\n"
                   "POINTS 10\nDATA binary\n" +
                       std::string(50, '\1'));
  auto truncated = runSieve("convert " + dir.path("bad.pcd") + " " + dir.path("out.ply"));
  EXPECT_EQ(truncated.status, 2);
  EXPECT_NE(truncated.err.find("bad.pcd"), std::string::npos);
  EXPECT_EQ(dir.entries(), (std::vector<std::string>{"bad.pcd"}));  // no out.ply, no temp file
  io::writeCloud(test::makeTestCloud(10, 1), dir.path("ok.ply"));
  EXPECT_EQ(runSieve("convert " + dir.path("ok.ply") + " " + dir.path("out.unknown")).status, 2);
  EXPECT_EQ(runSieve("convert " + dir.path("ok.ply") + " " + dir.path("no/such/dir/out.ply")).status, 2);
  // A cloud of zero points is valid: zero-point output, exit 0.
  test::writeBytes(dir.path("zero.bin"), "");
  EXPECT_EQ(runSieve("convert " + dir.path("zero.bin") + " " + dir.path("zero.ply")).status, 0);
  EXPECT_EQ(io::readCloud(dir.path("zero.ply")).size(), 0u);
}

TEST(Cli, ConfigPrecedenceAndUnknownKeys) {
  test::ScratchDir dir;
  // 4 points of 5 floats = 80 bytes = 5 points of 4 floats: the layout in force shows in the count.
  PointCloud cloud = test::makeTestCloud(4, 2, false);
  io::writeKittiBin(cloud, dir.path("s.bin"), "xyzir");
  auto points = [](const RunResult& r) {
    auto at = r.out.find("\"points\": ");
    return at == std::string::npos ? -1 : std::stoi(r.out.substr(at + 10));
  };
  const std::string file = dir.path("s.bin");
  // The built-in default, auto, will not guess on 80 bytes: too few points to tell the layouts apart.
  const auto guess = runSieve("info --json " + file);
  EXPECT_EQ(guess.status, 2);
  EXPECT_NE(guess.err.find("give --bin-layout"), std::string::npos) << guess.err;
  // Sensor preset < config file < command line.
  test::writeBytes(dir.path("preset.toml"),
                   "[sensor]\nname = \"custom\"\nrings = 2\nelevation-deg = [-1.0, 1.0]\n[info]\nbin-layout "
                   "= \"xyzir\"\n");
  EXPECT_EQ(points(runSieve("--sensor " + dir.path("preset.toml") + " info --json " + file)), 4);
  test::writeBytes(dir.path("config.toml"), "[info]\nbin-layout = \"xyzi\"\n");
  EXPECT_EQ(points(runSieve("--sensor " + dir.path("preset.toml") + " --config " + dir.path("config.toml") +
                            " info --json " + file)),
            5);
  test::writeBytes(dir.path("top.toml"), "bin-layout = \"xyzir\"\n");
  EXPECT_EQ(points(runSieve("--config " + dir.path("top.toml") + " info --json " + file)), 4);
  EXPECT_EQ(points(runSieve("--config " + dir.path("top.toml") + " info --json --bin-layout xyzi " + file)),
            5);
  // Unknown keys are errors naming the key, in any table.
  test::writeBytes(dir.path("typo.toml"), "[info]\nbin-layuot = \"xyzir\"\n");
  auto typo = runSieve("--config " + dir.path("typo.toml") + " info " + file);
  EXPECT_EQ(typo.status, 2);
  EXPECT_NE(typo.err.find("unknown key 'bin-layuot'"), std::string::npos) << typo.err;
  test::writeBytes(dir.path("table.toml"), "[nosuchcommand]\nx = 1\n");
  EXPECT_EQ(runSieve("--config " + dir.path("table.toml") + " info " + file).status, 2);
  test::writeBytes(dir.path("value.toml"), "[info]\nbin-layout = \"xyzq\"\n");
  EXPECT_EQ(runSieve("--config " + dir.path("value.toml") + " info " + file).status, 2);
  EXPECT_EQ(runSieve("--config " + dir.path("missing.toml") + " info " + file).status, 2);
  EXPECT_EQ(runSieve("--sensor nosuchsensor info " + file).status, 2);
}

// A config file's values for a stage's parameters go through the library's parser (ParameterList::set):
// the value in the file segments as the same flag does, and a bad value is the library's one-line error.
TEST(Cli, AConfigFileSetsStageParametersAsTheLibraryDoes) {
  test::ScratchDir dir;
  const std::string scan = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/vlp16_park/scans/000000.bin";
  const std::string base = "-q --sensor vlp16 segment " + scan + " --ground-method column ";
  const auto byFlag = runSieve(base + "--min-segment-points 60 -o " + dir.path("flag.ply"));
  ASSERT_EQ(byFlag.status, 0) << byFlag.err;
  test::writeBytes(dir.path("good.toml"), "[segment]\nmin-segment-points = 60\n");
  const auto byFile =
      runSieve("--config " + dir.path("good.toml") + " " + base + "-o " + dir.path("file.ply"));
  ASSERT_EQ(byFile.status, 0) << byFile.err;
  const auto byDefault = runSieve(base + "-o " + dir.path("default.ply"));
  ASSERT_EQ(byDefault.status, 0) << byDefault.err;
  EXPECT_EQ(test::readBytes(dir.path("file.ply")), test::readBytes(dir.path("flag.ply")));
  EXPECT_NE(test::readBytes(dir.path("file.ply")),
            test::readBytes(dir.path("default.ply")));  // the value took effect
  // The command line still wins over the file.
  const auto both = runSieve("--config " + dir.path("good.toml") + " " + base +
                             "--min-segment-points 10 -o " + dir.path("both.ply"));
  ASSERT_EQ(both.status, 0) << both.err;
  EXPECT_EQ(test::readBytes(dir.path("both.ply")), test::readBytes(dir.path("default.ply")));
  const std::pair<const char*, const char*> bad[] = {
      {"min-segment-points = 0", "key 'min-segment-points': 0 is outside [1, 100000000]"},
      {"min-segment-points = 2.5", "key 'min-segment-points': '2.5' is not a whole number"},
      {"res = \"fine\"", "key 'res': 'fine' is not a number"},
      {"res = [0.1, 0.2]", "key 'res': takes one value, not a list"},
      {"fast = 3", "key 'fast': '3' is not true or false"},
  };
  for (const auto& [line, message] : bad) {
    test::writeBytes(dir.path("bad.toml"), std::string("[segment]\n") + line + "\n");
    const auto r = runSieve("--config " + dir.path("bad.toml") + " " + base + "-o " + dir.path("bad.ply"));
    EXPECT_EQ(r.status, 2) << line;
    EXPECT_EQ(r.err, "sieve: " + dir.path("bad.toml") + ": " + message + "\n") << line;
    EXPECT_FALSE(std::filesystem::exists(dir.path("bad.ply"))) << line;
  }
}

TEST(Cli, TimingIsTheLastLineOfStderr) {
  test::ScratchDir dir;
  io::writeCloud(test::makeTestCloud(100, 9), dir.path("t.ply"));
  auto r = runSieve("--timing info " + dir.path("t.ply"));
  ASSERT_EQ(r.status, 0) << r.err;
  std::string line = lastLine(r.err);
  EXPECT_EQ(line.rfind("{\"command\": \"info\", \"stages\": {\"read\": ", 0), 0u) << line;
  EXPECT_NE(line.find("\"points\": 100"), std::string::npos) << line;
  // Also after the subcommand.
  EXPECT_EQ(lastLine(runSieve("info " + dir.path("t.ply") + " --timing").err).rfind("{\"command\"", 0), 0u);
}

TEST(Cli, FoldersAreExpandedAndNonScanFilesSkipped) {
  test::ScratchDir dir;
  std::filesystem::create_directory(dir.path("scans"));
  io::writeCloud(test::makeTestCloud(10, 1), dir.path("scans/000001.ply"));
  io::writeCloud(test::makeTestCloud(20, 2), dir.path("scans/000000.ply"));
  test::writeBytes(dir.path("scans/notes.md"), "hello");
  auto r = runSieve("info --json " + dir.path("scans"));
  ASSERT_EQ(r.status, 0);
  EXPECT_LT(r.out.find("000000.ply"), r.out.find("000001.ply"));
  EXPECT_NE(r.err.find("notes.md: not a scan file, skipped"), std::string::npos) << r.err;
  EXPECT_EQ(runSieve("-q info " + dir.path("scans")).err, "");
  // A KITTI pose file (a .txt like an ASCII cloud) and a LAZ are skipped with a warning, not read or fatal.
  test::writeBytes(dir.path("scans/poses.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1.5 0 1 0 0 0 0 1 0\n");
  test::writeBytes(dir.path("scans/tile.laz"), "LASF");
  test::writeBytes(dir.path("scans/cloud.txt"), "1 2 3\n4 5 6\n");  // an ASCII cloud is read
  r = runSieve("info --json " + dir.path("scans"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("poses.txt: a pose file"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tile.laz: LAZ (compressed LAS) is not supported"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("cloud.txt"), std::string::npos);
  EXPECT_EQ(r.out.find("poses.txt"), std::string::npos);
}

// Issue 20: a failed run leaves nothing, and the input is named before the output is judged.
TEST(Cli, ManyScanRunsCheckTheInputFirstAndLeaveNothingOnFailure) {
  test::ScratchDir dir;
  std::string noise(5000, '\0');
  for (std::size_t i = 0; i < noise.size(); ++i) noise[i] = char((i * 2654435761u) >> 13);
  test::writeBytes(dir.path("random.pcap"), noise);
  auto r = runSieve("ground " + dir.path("random.pcap") + " -o " + dir.path("out"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("random.pcap: not a readable pcap"), std::string::npos) << r.err;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"random.pcap"});
  r = runSieve("convert " + dir.path("random.pcap") + " " + dir.path("x.ply"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("random.pcap: not a readable pcap"), std::string::npos) << r.err;
  // A real log with `-o X.ply` is refused, not turned into a folder named X.ply.
  const std::string log = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/vlp16_log/scans/log.pcap";
  r = runSieve("--sensor vlp16 ground " + log + " -o " + dir.path("X.ply"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("give an output folder, not a file"), std::string::npos) << r.err;
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"random.pcap"});
  // An existing folder holding something else is refused and left as it was; one of earlier outputs is
  // replaced as a whole.
  std::filesystem::create_directory(dir.path("mine"));
  test::writeBytes(dir.path("mine/notes.txt"), "keep me");
  r = runSieve("--sensor vlp16 ground " + log + " --frames 0:1 -o " + dir.path("mine"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("holds notes.txt"), std::string::npos) << r.err;
  EXPECT_EQ(test::readBytes(dir.path("mine/notes.txt")), "keep me");
  ASSERT_EQ(runSieve("-q --sensor vlp16 ground " + log + " --frames 0:2 -o " + dir.path("out")).status, 0);
  ASSERT_EQ(runSieve("-q --sensor vlp16 ground " + log + " --frames 0:1 -o " + dir.path("out")).status, 0);
  EXPECT_EQ(test::ScratchDir::entriesOf(dir.path("out")),
            (std::vector<std::string>{"000000.ply", "000001.ply"}));
  // The output may not be the input's own folder (it would be replaced).
  for (const std::string& self : {dir.path("out"), dir.path("out") + "/"}) {
    r = runSieve("convert " + dir.path("out") + " " + self + " --format ply");
    EXPECT_EQ(r.status, 2) << self;
    EXPECT_NE(r.err.find("holds the input"), std::string::npos) << r.err;
  }
  EXPECT_EQ(test::ScratchDir::entriesOf(dir.path("out")),
            (std::vector<std::string>{"000000.ply", "000001.ply"}));
}

// Issue 20: a LAS goes out with its scale, offset and coordinate reference (GeoKeys keep a legacy point
// format), and ASCII prints at the decimals of its scale.
TEST(Cli, LasScaleOffsetAndGeoKeysSurviveGroundAndConvert) {
  test::ScratchDir dir;
  PointCloud cloud = test::makeTestCloud(3000, 9, false);
  cloud.extras.clear();
  cloud.origin = {273000, 5000000, 100};
  cloud.metadata.hasQuantization = true;
  cloud.metadata.scale = {0.00025, 0.00025, 0.00025};
  cloud.metadata.offset = {273000, 5000000, 0};
  VariableLengthRecord geoKeys;
  geoKeys.userId = "LASF_Projection";
  geoKeys.recordId = 34735;
  geoKeys.data = {1, 0, 1, 0, 0, 0, 1, 0, 0x00, 0x0C, 0, 0, 1, 0, 0x7F, 0x7F};  // one key: ProjectedCSType
  cloud.metadata.vlrs.push_back(geoKeys);
  io::WriteOptions legacy;
  legacy.lasPointFormat = 1;
  io::writeCloud(cloud, dir.path("tile.las"), legacy);
  ASSERT_EQ(
      runSieve("-q ground --method column " + dir.path("tile.las") + " -o " + dir.path("out.las")).status, 0);
  const PointCloud out = io::readCloud(dir.path("out.las"));
  EXPECT_EQ(out.metadata.scale, cloud.metadata.scale);
  EXPECT_EQ(out.metadata.offset, cloud.metadata.offset);
  EXPECT_EQ(out.metadata.lasPointFormat, 1);
  ASSERT_EQ(out.metadata.vlrs.size(), 1u);
  EXPECT_EQ(out.metadata.vlrs[0].recordId, 34735);
  EXPECT_EQ(out.metadata.vlrs[0].data, geoKeys.data);
  ASSERT_EQ(runSieve("convert " + dir.path("tile.las") + " " + dir.path("t.xyz")).status, 0);
  const std::string text = test::readBytes(dir.path("t.xyz"));
  const std::string firstRow =
      text.substr(text.find('\n') + 1, text.find('\n', text.find('\n') + 1) - text.find('\n') - 1);
  const std::string x = firstRow.substr(0, firstRow.find(' '));
  EXPECT_EQ(x.size() - x.find('.') - 1, 5u) << firstRow;  // 0.00025 m needs 5 decimals
}

// Issue 20: SemanticKITTI labels read from a file go out as they came in (sidewalk, parking and terrain stay
// apart, trunk stays trunk, fence stays fence), beside our class.
TEST(Cli, SourceLabelsGoOutAsTheyCameIn) {
  test::ScratchDir dir;
  PointCloud cloud = test::makeTestCloud(500, 4, false);
  io::WriteOptions kitti;
  kitti.binLayout = "xyzi";
  io::writeCloud(cloud, dir.path("s.bin"), kitti);
  std::vector<std::uint32_t> labels(cloud.size());
  const std::uint32_t ids[] = {40, 44, 48, 49, 50, 51, 70, 71, 72, 80, 81, 252};
  for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = ids[i % 12] | (std::uint32_t(i % 7) << 16);
  io::writeSemanticKittiLabels(dir.path("s.label"), labels);
  ASSERT_EQ(runSieve("convert --bin-layout xyzi " + dir.path("s.bin") + " " + dir.path("s.ply") +
                     " --labels " + dir.path("s.label") + " --output-labels " + dir.path("out.label"))
                .status,
            0);
  EXPECT_EQ(io::readSemanticKittiLabels(dir.path("out.label")), labels);
  const PointCloud out = io::readCloud(dir.path("s.ply"));
  ASSERT_NE(out.findExtra("semantickitti_label"), nullptr);
  EXPECT_EQ(out.findExtra("semantickitti_label")->values[2], double(labels[2]));
}

// Issue 20: the presets are listed with what they are and the ground method they take, and the help of
// ground and segment names them.
TEST(Cli, PresetsAreListedAndTheHelpNamesThem) {
  const auto r = runSieve("presets");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* name :
       {"hdl32e ", "hdl64e ", "vlp16 ", "vlp32c ", "vls128 ", "ouster128 ", "tls ", "als "})
    EXPECT_NE(("\n" + r.out).find(std::string("\n") + name), std::string::npos) << name << "\n" << r.out;
  EXPECT_NE(r.out.find("Velodyne VLP-16 (spinning, 16 beams -15 to 15 deg): ground on the range image"),
            std::string::npos)
      << r.out;
  EXPECT_NE(
      r.out.find(
          "(airborne): ground by densification from the lowest point of each 8 m cell, segments by voxel "
          "columns of 0.5 m"),
      std::string::npos)
      << r.out;
  for (const char* command : {"ground", "segment"}) {
    const auto help = runSieve(std::string(command) + " --help");
    EXPECT_NE(help.out.find("sieve presets lists them"), std::string::npos) << command;
    EXPECT_EQ(help.out.find("([A])"), std::string::npos) << command;
  }
}

// Issue 20: a zero-point scan is valid (a zero-point output, exit 0); truth without classes is refused.
TEST(Cli, ZeroPointScansAreValidAndClasslessTruthIsRefused) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("empty.bin"), "");
  for (const char* method : {"range", "column"}) {
    const auto r = runSieve("ground --method " + std::string(method) + " " + dir.path("empty.bin") + " -o " +
                            dir.path(std::string(method) + ".ply"));
    EXPECT_EQ(r.status, 0) << method << ": " << r.err;
    EXPECT_EQ(io::readCloud(dir.path(std::string(method) + ".ply")).size(), 0u) << method;
  }
  const std::string scan = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl32e_urban/scans/000001.bin";
  ASSERT_EQ(runSieve("convert " + scan + " " + dir.path("unlabelled.las")).status, 0);
  ASSERT_EQ(runSieve("-q --sensor hdl32e ground " + scan + " -o " + dir.path("g.ply")).status, 0);
  const auto r =
      runSieve("evaluate ground --pred " + dir.path("g.ply") + " --truth " + dir.path("unlabelled.las"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unlabelled.las: truth has no classes"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sieve

namespace sieve::test {
namespace {

// configs/defaults.toml is `sieve defaults`, and as a config file it changes nothing.
TEST(Cli, DefaultsFileIsCurrentAndNeutral) {
  const std::string file = std::string(SIEVE_SOURCE_DIR) + "/configs/defaults.toml";
  const RunResult printed = runSieve("defaults");
  ASSERT_EQ(printed.status, 0) << printed.err;
  EXPECT_EQ(printed.out, readBytes(file)) << "regenerate it: sieve defaults > configs/defaults.toml";
  ScratchDir dir;
  const std::string scan = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl32e_urban/scans/000003.bin";
  // The HDL-32E's [sensor] table alone: a named or detected preset's [ground] and [segment] values sit below
  // a config file, so with the whole preset the defaults file would override them (as any config file does).
  const std::string preset = readBytes(std::string(SIEVE_SOURCE_DIR) + "/configs/hdl32e.toml");
  const std::string sensorOnly = dir.path("hdl32e-sensor.toml");
  writeBytes(sensorOnly, preset.substr(0, preset.find("\n[ground]")) + "\n");
  for (const std::string command : {"ground", "segment"}) {
    ASSERT_EQ(runSieve("-q --sensor " + sensorOnly + " " + command + " --bin-layout xyzir " + scan + " -o " +
                       dir.path(command + "1.ply"))
                  .status,
              0);
    const RunResult configured =
        runSieve("-q --sensor " + sensorOnly + " --config " + file + " " + command + " --bin-layout xyzir " +
                 scan + " -o " + dir.path(command + "2.ply"));
    ASSERT_EQ(configured.status, 0) << configured.err;
    EXPECT_EQ(readBytes(dir.path(command + "1.ply")), readBytes(dir.path(command + "2.ply"))) << command;
  }
  EXPECT_EQ(runSieve("-q --config " + file + " info " + scan + " --bin-layout xyzir").status, 0);
  // The simulator's flags too: self-hits is on by default, and the file says so (it had read false).
  const std::string simulate = "-q --sensor hdl32e simulate --frames 1 --scene-extent 30 -o ";
  ASSERT_EQ(runSieve(simulate + dir.path("sim1")).status, 0);
  ASSERT_EQ(runSieve("--config " + file + " " + simulate + dir.path("sim2")).status, 0);
  EXPECT_EQ(readBytes(dir.path("sim1/scans/000000.bin")), readBytes(dir.path("sim2/scans/000000.bin")));
}

}  // namespace
}  // namespace sieve::test

namespace sieve {
namespace {

// Issue 23: a scan or a map the memory limit cannot hold fails before the allocation, with one line naming
// it, exit 2, and nothing left behind; a limit it fits under changes nothing.
TEST(Cli, MaxMemoryRefusesWhatWouldNotFitAndLeavesNothing) {
  namespace fs = std::filesystem;
  test::ScratchDir dir;
  const std::string scan = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl64e_urban/scans/000000.bin";
  const auto segment = test::runSieve("--max-memory 40M segment " + scan + " -o " + dir.path("s.ply"));
  EXPECT_EQ(segment.status, 2);
  EXPECT_EQ(std::count(segment.err.begin(), segment.err.end(), '\n'), 1) << segment.err;
  EXPECT_NE(segment.err.find(scan + ": needs about"), std::string::npos) << segment.err;
  EXPECT_NE(segment.err.find("(--max-memory)"), std::string::npos) << segment.err;
  const auto map = test::runSieve("--max-memory 60M map " + std::string(SIEVE_SOURCE_DIR) +
                                  "/sample_scans/hdl32e_urban/scans --bin-layout xyzir --no-classify -o " +
                                  dir.path("map"));
  EXPECT_EQ(map.status, 2);
  EXPECT_NE(map.err.find("(--max-memory)"), std::string::npos) << map.err;
  EXPECT_EQ(test::runSieve("--max-memory 4x info " + scan).status, 2);
  EXPECT_TRUE(fs::is_empty(dir.path(""))) << "a refused run left something";
  const auto fits = test::runSieve("-q --max-memory 8G segment " + scan + " -o " + dir.path("s.ply"));
  EXPECT_EQ(fits.status, 0) << fits.err;
  ASSERT_EQ(test::runSieve("-q segment " + scan + " -o " + dir.path("t.ply")).status, 0);
  EXPECT_EQ(test::readBytes(dir.path("s.ply")), test::readBytes(dir.path("t.ply")));
}

}  // namespace
}  // namespace sieve

#include <gtest/gtest.h>

#include <filesystem>

#include "core/atomic_file.h"
#include "core/classes.h"
#include "core/config.h"
#include "core/errors.h"
#include "core/memory_limit.h"
#include "core/plane_fit.h"
#include "core/point_cloud.h"
#include "core/timing.h"
#include "support/test_support.h"

namespace sieve {
namespace {

TEST(PointCloud, CountsInvalidAndPadding) {
  PointCloud cloud;
  cloud.points = {{1, 2, 3}, {0, 0, 0}, {NAN, 0, 1}, {INFINITY, 0, 0}};
  auto counts = countPoints(cloud);
  EXPECT_EQ(counts.valid, 1u);
  EXPECT_EQ(counts.padding, 1u);
  EXPECT_EQ(counts.nonFinite, 2u);
}

TEST(PointCloud, FieldSetterMapsAliasesAndKeepsSecondClaimAsExtra) {
  PointCloud cloud;
  cloud.points.resize(2);
  FieldSetter a(cloud, "reflectance", ScalarType::Float32, 2);
  FieldSetter b(cloud, "intensity", ScalarType::UInt8, 2);
  a.set(1, 0.5);
  b.set(1, 200);
  EXPECT_EQ(cloud.intensity[1], 0.5f);
  ASSERT_NE(cloud.findExtra("intensity"), nullptr);
  EXPECT_EQ(cloud.findExtra("intensity")->values[1], 200.0);
  EXPECT_EQ(canonicalFieldName("channel"), "ring");
  EXPECT_EQ(canonicalFieldName("label"), "label");
}

TEST(PointCloud, InconsistentAttributeIsCaught) {
  PointCloud cloud;
  cloud.points.resize(3);
  cloud.intensity.resize(2);
  EXPECT_THROW(cloud.checkConsistent(), std::logic_error);
}

TEST(Classes, TableOfDesign) {
  EXPECT_EQ(asprsFromSemanticKitti(40), 2);
  EXPECT_EQ(asprsFromSemanticKitti(72), 2);
  EXPECT_EQ(asprsFromSemanticKitti(70), 5);
  EXPECT_EQ(asprsFromSemanticKitti(51), 6);
  EXPECT_EQ(asprsFromSemanticKitti(18), 64);
  EXPECT_EQ(asprsFromSemanticKitti(81), 65);
  EXPECT_EQ(asprsFromSemanticKitti(31), 66);
  EXPECT_EQ(asprsFromSemanticKitti(1), 7);
  EXPECT_EQ(asprsFromSemanticKitti(0), 0);
  EXPECT_EQ(className(64), "car");
  EXPECT_EQ(classCodeFromName("pole"), 65);
  EXPECT_FALSE(classCodeFromName("spaceship").has_value());
  for (std::uint8_t c : {2, 5, 6, 7, 64, 65, 66, 67})
    EXPECT_EQ(asprsFromSemanticKitti(semanticKittiFromAsprs(c)), c);
}

// Sums taken block by block, each in its own coordinates, and moved together (the slope-following join's
// blocks) fit the same plane as the points summed in one frame.
TEST(PlaneSums, ShiftedSumsFitTheSamePlane) {
  auto z = [](double x, double y) { return 2.0 + 0.3 * x - 0.2 * y + 0.01 * x * y; };  // a warped plane
  PlaneSums direct, blockA, blockB, moved;
  for (int x = 0; x < 6; ++x)
    for (int y = 0; y < 5; ++y) {
      const double wx = 3.0 + x, wy = -7.0 + y;  // coordinates relative to the query point
      direct.add(wx, wy, z(wx, wy));
      (x < 3 ? blockA : blockB).add(x < 3 ? double(x) : double(x - 3), double(y), z(wx, wy));
    }
  moved.addShifted(blockA, 3.0, -7.0);  // block A's origin lies at (3, -7) from the query point
  moved.addShifted(blockB, 6.0, -7.0);
  double a[3], b[3];
  ASSERT_TRUE(direct.solve(a[0], a[1], a[2]));
  ASSERT_TRUE(moved.solve(b[0], b[1], b[2]));
  EXPECT_EQ(moved.count, direct.count);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a[k], b[k], 1e-9);
}

TEST(AtomicFile, UncommittedWriteLeavesNothing) {
  test::ScratchDir dir;
  {
    AtomicFile file(dir.path("out.bin"));
    file.write("partial");
  }
  EXPECT_TRUE(dir.entries().empty());
  {
    AtomicFile file(dir.path("out.bin"));
    file.write("whole");
    file.commit();
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.bin"});
  EXPECT_EQ(test::readBytes(dir.path("out.bin")), "whole");
  EXPECT_THROW(AtomicFile(dir.path("no/such/folder/x.ply")), InputError);
}

TEST(Timing, JsonHasTheContractKeys) {
  RunTiming t;
  t.command = "ground";
  t.addStage("read", 0.5);
  t.addStage("read", 0.25);
  t.points = 10;
  t.frameMilliseconds = {3, 1, 2};
  t.totalSeconds = 1;
  EXPECT_EQ(
      t.toJson(),
      "{\"command\": \"ground\", \"stages\": {\"read\": 0.750000}, \"total_s\": 1.000000, \"points\": 10, "
      "\"frames\": 3, \"median_ms_per_frame\": 2.0000}");
}

TEST(Config, PresetsLoadWithConsistentBeams) {
  auto presets = loadAllSensorPresets();
  std::vector<std::string> names;
  for (const auto& p : presets) names.push_back(p.name);
  EXPECT_EQ(names, (std::vector<std::string>{"als", "hdl32e", "hdl64e", "ouster128", "tls", "vlp16", "vlp32c",
                                             "vls128"}));
  for (const auto& p : presets) {
    EXPECT_EQ(int(p.elevationDeg.size()), p.rings) << p.name;
    EXPECT_TRUE(std::is_sorted(p.elevationDeg.begin(), p.elevationDeg.end())) << p.name;
  }
  SensorModel hdl32 = loadSensorPreset("hdl32e");
  EXPECT_NEAR(hdl32.elevationDeg.front(), -30.67, 0.01);
  EXPECT_NEAR(hdl32.elevationDeg.back(), 10.67, 0.01);
  EXPECT_THROW(loadSensorPreset("no-such-sensor"), UsageError);
}

TEST(Config, BadPresetsNameTheProblem) {
  test::ScratchDir dir;
  test::writeBytes(dir.path("s.toml"), "[sensor]\nrings = 2\nelevation-deg = [1.0, 0.0]\n");
  EXPECT_THROW(loadSensorPreset(dir.path("s.toml")), InputError);
  test::writeBytes(dir.path("t.toml"), "[sensor]\nrings = 1\nelevation-deg = [0.0]\nbeam-count = 3\n");
  try {
    loadSensorPreset(dir.path("t.toml"));
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown key 'beam-count'"), std::string::npos) << e.what();
  }
  test::writeBytes(dir.path("u.toml"), "[sensor\nrings = 1\n");
  EXPECT_THROW(loadConfigFile(dir.path("u.toml")), InputError);
}

// Issue 23's fuzzing finding (toml_ubsan_simulation_columns.toml) and its kin: a number beyond int's range
// was converted to int (undefined behaviour); every number is range-checked, the error names the key.
TEST(Config, OutOfRangeNumbersNameTheKey) {
  test::ScratchDir dir;
  auto expectKey = [&](const std::string& body, const std::string& key) {
    test::writeBytes(dir.path("p.toml"), body);
    try {
      loadSensorPreset(dir.path("p.toml"));
      ADD_FAILURE() << "no error for " << body;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  };
  expectKey("[sensor]\nsimulation-columns=[3752376655]\n", "'simulation-columns'");
  expectKey("[sensor]\nrings = 1e10\n", "'rings'");
  expectKey("[sensor]\nrings = -3\n", "'rings'");
  expectKey("[sensor]\nrings = 2.5\n", "'rings'");
  expectKey("[sensor]\nmin-range = nan\n", "'min-range'");
  expectKey("[sensor]\nmax-range = inf\n", "'max-range'");
  expectKey("[sensor]\nrings = 1\nelevation-deg = [1e300]\n", "elevation-deg");
}

// Issue 23: --max-memory sizes, and the check that refuses an allocation the limit cannot hold.
TEST(MemoryLimit, SizesParseAndTheLimitRefusesWithTheFileNamed) {
  EXPECT_EQ(parseByteSize("512M"), 512ull << 20);
  EXPECT_EQ(parseByteSize("4g"), 4ull << 30);
  EXPECT_EQ(parseByteSize("1.5GB"), 3ull << 29);
  EXPECT_EQ(parseByteSize("2048"), 2048u);
  EXPECT_EQ(parseByteSize("0"), 0u);
  for (const char* bad : {"", "4x", "-1G", "G", "1e30", "nan"})
    EXPECT_THROW(parseByteSize(bad), UsageError) << bad;
  EXPECT_EQ(formatBytes(3ull << 29), "1.5 GB");
  EXPECT_EQ(formatBytes(900), "900 bytes");
  EXPECT_GT(residentMemory(), 0u);
  EXPECT_EQ(memoryLimit(), physicalMemory());  // 0: the machine's memory
  EXPECT_NO_THROW(reserveMemory(1 << 20, "scan.bin", "a small buffer"));
  setMemoryLimit(residentMemory() + (64ull << 20));
  EXPECT_NO_THROW(reserveMemory(1 << 20, "scan.bin", "a small buffer"));
  try {
    reserveMemory(1ull << 40, "scan.bin", "segmenting its points");
    ADD_FAILURE() << "a terabyte passed the limit";
  } catch (const InputError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind("scan.bin: needs about 1.0 TB for segmenting its points", 0), 0u) << message;
    EXPECT_NE(message.find("(--max-memory)"), std::string::npos) << message;
  }
  setMemoryLimit(0);
}

}  // namespace
}  // namespace sieve

// End-to-end: `sieve map` and the map evaluations on the sample sequences, the real registration pair and bad
// input, through the real binary.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <filesystem>

#include "core/angles.h"
#include "core/rigid_transform.h"
#include "io/poses.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;
using test::jsonNumber;
using test::runSieve;

const std::string kSamples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";

std::size_t lines(const std::string& text) {
  return std::size_t(std::count(text.begin(), text.end(), '\n'));
}

// The number after "key": inside the object that follows "within": in a JSON text.
double jsonNumberIn(const std::string& json, const std::string& within, const std::string& key) {
  const auto at = json.find("\"" + within + "\"");
  return at == std::string::npos ? -1 : jsonNumber(json.substr(at), key);
}

TEST(MapCli, SampleSequenceMapsWithItsTruthScoredTheSameWayTwice) {
  test::ScratchDir dir;
  const std::string set = kSamples + "/hdl32e_urban";
  const auto r = runSieve("map --bin-layout xyzir " + set + "/scans -o " + dir.path("map") + " --truth " +
                          set + " --timing");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* file : {"poses.txt", "frames.csv", "map.ply", "segments.csv", "segments/labels.csv",
                           "summary.json", "timings.json"})
    EXPECT_TRUE(fs::exists(dir.path(std::string("map/") + file))) << file;
  EXPECT_FALSE(fs::exists(dir.path("map.partial")));
  EXPECT_EQ(lines(test::readBytes(dir.path("map/poses.txt"))), 20u);
  EXPECT_EQ(lines(test::readBytes(dir.path("map/frames.csv"))), 21u);
  const std::string summary = test::readBytes(dir.path("map/summary.json"));
  EXPECT_EQ(jsonNumber(summary, "frames_ok"), 20);
  EXPECT_EQ(summary.find("\"sensor\": \"hdl32e\"") != std::string::npos, true);
  // Measured: ATE 3 mm; map ground F1 0.992 against a mean of 0.989 per scan.
  EXPECT_LT(jsonNumber(summary, "ate_rmse_m"), 0.02);
  const double mapF1 = jsonNumberIn(summary, "map_ground", "f1");
  EXPECT_GE(mapF1, jsonNumber(summary, "mean_frame_ground_f1"));
  EXPECT_GT(jsonNumber(summary, "map_segments"), 50);
  // sieve evaluate reads the folder back to the same figures.
  const auto ground = runSieve("evaluate ground --json --pred " + dir.path("map") + " --truth " + set);
  ASSERT_EQ(ground.status, 0) << ground.err;
  EXPECT_NEAR(jsonNumber(ground.out, "f1"), mapF1, 1e-6);
  const auto poses = runSieve("evaluate poses --json --pred " + dir.path("map") + " --truth " + set);
  ASSERT_EQ(poses.status, 0) << poses.err;
  EXPECT_NEAR(jsonNumber(poses.out, "ate_rmse_m"), jsonNumber(summary, "ate_rmse_m"), 1e-5);
  // The segments map against the all-points map of the same scans ([B]: 7 % sharper on its data; here within
  // 0.1 % of each other, docs/mapping.md).
  ASSERT_EQ(runSieve("-q map --bin-layout xyzir " + set + "/scans -o " + dir.path("all") + " --register all")
                .status,
            0);
  const auto sharp = runSieve("evaluate sharpness --json " + dir.path("map") + " " + dir.path("all"));
  ASSERT_EQ(sharp.status, 0) << sharp.err;
  const auto first = sharp.out.find("occupied_cells"), second = sharp.out.find("occupied_cells", first + 1);
  EXPECT_LT(jsonNumber(sharp.out.substr(first - 1), "occupied_cells"),
            1.01 * jsonNumber(sharp.out.substr(second - 1), "occupied_cells"));
  // Only timings.json differs between identical runs.
  ASSERT_EQ(runSieve("-q map --bin-layout xyzir " + set + "/scans -o " + dir.path("again") + " --truth " +
                     set + " --threads 1")
                .status,
            0);
  for (const char* file : {"poses.txt", "frames.csv", "map.ply", "segments.csv", "summary.json"})
    EXPECT_EQ(test::readBytes(dir.path(std::string("map/") + file)),
              test::readBytes(dir.path(std::string("again/") + file)))
        << file;
  // --timing: the JSON line with the map's stages.
  EXPECT_NE(r.err.find("\"register\""), std::string::npos) << r.err;
}

TEST(MapCli, VelodyneLogMapsFrameByFrame) {
  test::ScratchDir dir;
  const std::string set = kSamples + "/vlp16_log";
  const auto r = runSieve("-q map " + set + "/scans/log.pcap -o " + dir.path("map") + " --truth " + set);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string summary = test::readBytes(dir.path("map/summary.json"));
  EXPECT_EQ(jsonNumber(summary, "frames"), 10);
  EXPECT_NE(summary.find("\"deskewed\": true"), std::string::npos);  // a log's points carry their times
  EXPECT_LT(jsonNumber(summary, "ate_rmse_m"), 0.06);                // measured 0.026 m
  EXPECT_GT(jsonNumberIn(summary, "map_ground", "f1"), 0.97);        // measured 0.986
  const std::string frames = test::readBytes(dir.path("map/frames.csv"));
  EXPECT_NE(frames.find(",000009,"), std::string::npos);  // frames named by their log index
}

// The real pair of ../shared/data: two consecutive HDL-32E scans and the authors' alignment (good to about 2
// cm; the peers land 7-26 mm and 0.24-0.32 deg from it).
TEST(MapCli, RealRegistrationPairLandsNearTheReference) {
  SIEVE_REQUIRE_DATA("registration_pair/relative.txt");
  test::ScratchDir dir;
  const std::string pair = test::dataDir() + "/registration_pair";
  test::writeBytes(dir.path("pair.lst"), pair + "/251370668.pcd\n" + pair + "/251371071.pcd\n");
  const auto r = runSieve("-q map " + dir.path("pair.lst") + " -o " + dir.path("map"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto poses = io::readPoses(dir.path("map/poses.txt"));
  ASSERT_EQ(poses.poses.size(), 2u);
  const RigidTransform reference = RigidTransform::fromMatrix(io::readPoses(pair + "/relative.txt").poses[0]);
  const RigidTransform error = reference.inverse() * RigidTransform::fromMatrix(poses.poses[1]);
  // Measured 38 mm, 0.41 deg (docs/mapping.md: relative.txt looks like PCL GICP's own answer on these scans).
  EXPECT_LT(error.distance(), 0.045);
  EXPECT_LT(error.angleRad() * kRadToDeg, 0.45);
}

TEST(MapCli, BadInputFailsWithOneLineAndLeavesNothing) {
  test::ScratchDir dir;
  const std::string scans = kSamples + "/hdl32e_urban/scans";
  auto refuse = [&](const std::string& args, const std::string& says) {
    const auto r = runSieve("map " + args);
    EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
    EXPECT_NE(r.err.find(says), std::string::npos) << args << "\n" << r.err;
    EXPECT_EQ(lines(r.err), 1u) << r.err;
  };
  refuse(dir.path("missing") + " -o " + dir.path("m1"), "missing");
  EXPECT_FALSE(fs::exists(dir.path("m1")));
  EXPECT_FALSE(fs::exists(dir.path("m1.partial")));
  // An output that is someone's folder is never replaced.
  fs::create_directories(dir.path("mine"));
  test::writeBytes(dir.path("mine/notes.txt"), "keep me");
  refuse("--bin-layout xyzir " + scans + " -o " + dir.path("mine"), "not a map folder");
  EXPECT_EQ(test::readBytes(dir.path("mine/notes.txt")), "keep me");
  // Too few poses for the scans.
  test::writeBytes(dir.path("two.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 0.5 0 1 0 0 0 0 1 0\n");
  refuse("--bin-layout xyzir " + scans + " -o " + dir.path("m2") + " --initial-poses " + dir.path("two.txt"),
         "no pose for scan 2");
  EXPECT_FALSE(fs::exists(dir.path("m2")));
  EXPECT_FALSE(fs::exists(dir.path("m2.partial")));
  refuse("--bin-layout xyzir " + scans + " -o " + dir.path("m3") + " --initial-poses " + dir.path("two.txt") +
             " --fixed-poses " + dir.path("two.txt"),
         "not both");
}

// A scan of another sensor (a KITTI HDL-64E .bin among HDL-32E xyzir scans) cannot be read with the run's
// layout: it is skipped, warned and counted, and the map is built from the others.
TEST(MapCli, AScanOfAnotherSensorIsSkippedAndCounted) {
  test::ScratchDir dir;
  fs::create_directories(dir.path("mixed"));
  for (const char* name : {"/000000.bin", "/000001.bin"})
    fs::copy_file(kSamples + "/hdl32e_urban/scans" + name, dir.path("mixed") + name);
  fs::copy_file(kSamples + "/hdl64e_urban/scans/000000.bin", dir.path("mixed/000002.bin"));
  const auto r = runSieve("map --bin-layout xyzir " + dir.path("mixed") + " -o " + dir.path("map"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("000002.bin: skipped"), std::string::npos) << r.err;
  const std::string summary = test::readBytes(dir.path("map/summary.json"));
  EXPECT_EQ(jsonNumber(summary, "frames_skipped"), 1);
  EXPECT_EQ(jsonNumber(summary, "frames_ok"), 2);
}

TEST(MapCli, NonScanFilesAndUnreadableScansAreSkippedAndCounted) {
  test::ScratchDir dir;
  fs::create_directories(dir.path("scans"));
  for (int k = 0; k < 4; ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "/%06d.bin", k);
    fs::copy_file(kSamples + "/hdl32e_urban/scans" + name, dir.path("scans") + name);
  }
  test::writeBytes(dir.path("scans/README.md"), "not a scan");
  test::writeBytes(dir.path("scans/000004.bin"), "truncated");  // 9 bytes: not a whole number of points
  const auto r = runSieve("map --bin-layout xyzir " + dir.path("scans") + " -o " + dir.path("map"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("README.md: not a scan file, skipped"), std::string::npos) << r.err;
  const std::string summary = test::readBytes(dir.path("map/summary.json"));
  EXPECT_EQ(jsonNumber(summary, "files_not_scans"), 1);
  EXPECT_EQ(jsonNumber(summary, "frames_skipped"), 1);
  EXPECT_EQ(jsonNumber(summary, "frames_ok"), 4);
  EXPECT_EQ(lines(test::readBytes(dir.path("map/poses.txt"))), 5u);  // the skipped scan keeps its line
}

// Issue 23: the whole pipeline twice, with one thread and with two (simulate, map with classification,
// export of every target) writes byte-identical files, all but timings.json and scene.toml's record of the
// thread count. Both runs write to the same path (outputs name their inputs), moved aside after each.
TEST(PipelineDeterminism, OneAndTwoThreadsWriteTheSameFiles) {
  test::ScratchDir dir;
  const std::string root = dir.path("run");
  auto run = [&](const std::string& threads) {
    ASSERT_EQ(test::runSieve("-q --sensor vlp16 simulate --scene park --frames 4 --seed 77 --threads " +
                             threads + " -o " + root + "/sim")
                  .status,
              0);
    ASSERT_EQ(
        test::runSieve("-q map " + root + "/sim/scans --threads " + threads + " -o " + root + "/map").status,
        0);
    ASSERT_EQ(test::runSieve("-q export " + root + "/map --to all -o " + root + "/export").status, 0);
    std::filesystem::rename(root, dir.path("t" + threads));
  };
  run("1");
  run("2");
  auto withoutThreads = [](std::string text) {
    const auto at = text.find("\nthreads = ");
    return at == std::string::npos ? text : text.substr(0, at);
  };
  std::size_t compared = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir.path("t1"))) {
    if (!entry.is_regular_file() || entry.path().filename() == "timings.json") continue;
    const auto relative = std::filesystem::relative(entry.path(), dir.path("t1"));
    const auto other = std::filesystem::path(dir.path("t2")) / relative;
    ASSERT_TRUE(std::filesystem::exists(other)) << relative;
    EXPECT_EQ(withoutThreads(test::readBytes(entry.path().string())),
              withoutThreads(test::readBytes(other.string())))
        << relative;
    ++compared;
  }
  EXPECT_GT(compared, 20u);
}

// Issue 23: a map build killed by SIGINT, SIGTERM and SIGKILL at three points of the VLP-16 log (10 deskewed
// scans) resumes each time from its checkpoint and ends with the same bytes as an uninterrupted run, all but
// timings.json. A resume under other options is refused and keeps the checkpoint.
TEST(MapResume, KilledThreeTimesTheLogResumesToTheSameBytes) {
  test::ScratchDir dir;
  const std::string args = "-q map " + kSamples + "/vlp16_log/scans/log.pcap --no-classify";
  ASSERT_EQ(runSieve(args + " -o " + dir.path("reference")).status, 0);
  const std::string out = dir.path("map"), checkpoint = out + ".partial/checkpoint";
  const std::string countRecords = "ls " + checkpoint + " 2>/dev/null | grep -c '[.]frame$'";
  // Starts the run, waits until `records` scans are checkpointed, sends `signal`; prints the exit status and
  // the records left.
  auto killAt = [&](const std::string& signal, int records, const std::string& resume) {
    const std::string script = std::string(SIEVE_BINARY) + " " + args + " -o " + out + " " + resume +
                               " 2>/dev/null & pid=$!; i=0; while [ $i -lt 50000 ] && [ $(" + countRecords +
                               ") -lt " + std::to_string(records) +
                               " ]; do sleep 0.002; i=$((i+1)); done; kill -" + signal +
                               " $pid; wait $pid; echo $?; " + countRecords;
    const auto [status, text] = test::shell(script);
    int exit = -1, left = -1;
    std::sscanf(text.c_str(), "%d %d", &exit, &left);
    return std::make_pair(exit, left);
  };
  const auto first = killAt("INT", 2, "");
  EXPECT_EQ(first.first, 130);
  const auto second = killAt("TERM", 5, "--resume");
  EXPECT_EQ(second.first, 143);
  const auto third = killAt("KILL", 8, "--resume");
  EXPECT_EQ(third.first, 137);
  for (const auto& [exit, left] : {first, second, third}) {
    EXPECT_GE(left, first.second);
    EXPECT_LT(left, 10) << "the run ended before it was killed";
  }
  EXPECT_GE(third.second, 8);
  EXPECT_FALSE(fs::exists(out));  // an interrupted build never looks complete
  const auto refused = runSieve(args + " -o " + out + " --resume --map-res 0.3");
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.err.find("the checkpoint is of another run"), std::string::npos) << refused.err;
  EXPECT_EQ(test::shell(countRecords).second, std::to_string(third.second) + "\n");
  const auto resumed =
      runSieve("map " + kSamples + "/vlp16_log/scans/log.pcap --no-classify -o " + out + " --resume");
  ASSERT_EQ(resumed.status, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("resuming: " + std::to_string(third.second) + " scans replayed"),
            std::string::npos)
      << resumed.err;
  EXPECT_FALSE(fs::exists(out + ".partial"));
  std::size_t compared = 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir.path("reference"))) {
    if (!entry.is_regular_file() || entry.path().filename() == "timings.json") continue;
    const auto relative = fs::relative(entry.path(), dir.path("reference"));
    ASSERT_TRUE(fs::exists(fs::path(out) / relative)) << relative;
    EXPECT_EQ(test::readBytes(entry.path().string()), test::readBytes((fs::path(out) / relative).string()))
        << relative;
    ++compared;
  }
  EXPECT_GE(compared, 6u);
}

}  // namespace
}  // namespace sieve

// End-to-end: `sieve simulate` writes the documented layout, scene.toml regenerates the same bytes, and
// `sieve evaluate` scores real predictions with the numbers a hand count gives.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cstdio>

#include "core/classes.h"
#include "io/cloud_io.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

using test::jsonNumber;
using test::RunResult;
using test::runSieve;

TEST(Simulate, WritesScansLabelsPosesAndARegeneratingSceneFile) {
  test::ScratchDir dir;
  auto r =
      runSieve("--sensor hdl32e simulate --scene urban --frames 3 --speed 5 --seed 4 --scene-extent 50 -o " +
               dir.path("a"));
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f :
       {"a/scans/000000.bin", "a/scans/000002.bin", "a/labels/000002.label", "a/poses.txt", "a/scene.toml"})
    EXPECT_TRUE(std::filesystem::exists(dir.path(f))) << f;
  PointCloud cloud = io::readKittiBin(dir.path("a/scans/000001.bin"), "xyzir");
  auto labels = io::readSemanticKittiLabels(dir.path("a/labels/000001.label"), (long long)cloud.size());
  EXPECT_GT(cloud.size(), 50000u);
  EXPECT_EQ(*std::max_element(cloud.ring.begin(), cloud.ring.end()), 31);
  // Regenerate from scene.toml alone: identical bytes.
  auto again =
      runSieve("--sensor hdl32e --config " + dir.path("a/scene.toml") + " simulate -o " + dir.path("b"));
  ASSERT_EQ(again.status, 0) << again.err;
  // The values a config file set (through the library's parser) are the ones scene.toml records.
  for (const char* f : {"scans/000002.bin", "labels/000000.label", "poses.txt", "scene.toml"})
    EXPECT_EQ(test::readBytes(dir.path(std::string("a/") + f)),
              test::readBytes(dir.path(std::string("b/") + f)))
        << f;
  // KITTI-like HDL-64E: 4-float .bin in KITTI order that `info` recognises.
  ASSERT_EQ(runSieve("--sensor hdl64e simulate --frames 1 --scene-extent 50 -o " + dir.path("k")).status, 0);
  auto info = runSieve("info --json " + dir.path("k/scans/000000.bin"));
  EXPECT_NE(info.out.find("\"ring_source\": \"KITTI point order\""), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("\"sensor\": \"hdl64e\""), std::string::npos) << info.out;
}

TEST(Simulate, BadOptionsExitTwo) {
  test::ScratchDir dir;
  EXPECT_EQ(runSieve("simulate -o " + dir.path("x")).status, 2);  // no sensor
  EXPECT_EQ(runSieve("--sensor hdl32e simulate --point-order organised -o " + dir.path("x")).status,
            2);  // organised .bin
  EXPECT_EQ(runSieve("--sensor hdl32e simulate --scene moon -o " + dir.path("x")).status, 2);
  EXPECT_EQ(runSieve("--sensor hdl32e simulate --frames 0 -o " + dir.path("x")).status, 2);
}

TEST(Evaluate, GroundSegmentsAndPosesOnASimulatedFrame) {
  test::ScratchDir dir;
  ASSERT_EQ(runSieve("--sensor vlp16 simulate --scene park --frames 2 --scene-extent 50 -o " + dir.path("s"))
                .status,
            0);
  const std::string scan = dir.path("s/scans/000001.bin"), truth = dir.path("s/labels/000001.label");
  // A perfect prediction scores 1 everywhere.
  ASSERT_EQ(
      runSieve("convert --bin-layout xyzir " + scan + " " + dir.path("perfect.ply") + " --labels " + truth)
          .status,
      0);
  auto perfect = runSieve("evaluate ground --json --pred " + dir.path("perfect.ply") + " --truth " + truth);
  ASSERT_EQ(perfect.status, 0) << perfect.err;
  EXPECT_NE(perfect.out.find("\"protocol\": \"exact\""),
            std::string::npos);  // simulated truth: exact by default
  EXPECT_DOUBLE_EQ(jsonNumber(perfect.out, "f1"), 1.0);
  auto segments =
      runSieve("evaluate segments --json --pred " + dir.path("perfect.ply") + " --truth " + truth);
  EXPECT_DOUBLE_EQ(jsonNumber(segments.out, "mean_ari"), 1.0) << segments.out;
  // A prediction that calls everything ground: recall 1, precision = the ground share of scored points.
  PointCloud cloud = io::readCloud(dir.path("perfect.ply"));
  std::size_t ground = 0, scored = 0;
  for (auto c : cloud.classification) {
    scored += c != 0;
    ground += c == 2;
  }
  std::fill(cloud.classification.begin(), cloud.classification.end(), std::uint8_t(2));
  io::writeCloud(cloud, dir.path("all.ply"));
  auto all = runSieve("evaluate ground --json --pred " + dir.path("all.ply") + " --truth " + truth);
  EXPECT_DOUBLE_EQ(jsonNumber(all.out, "recall"), 1.0);
  EXPECT_NEAR(jsonNumber(all.out, "precision"), double(ground) / double(scored), 1e-6);
  EXPECT_NEAR(jsonNumber(all.out, "kappa"), 0.0, 1e-6);
  // Folders pair by name; a prediction without truth is skipped with a warning.
  std::filesystem::create_directory(dir.path("pred"));
  std::filesystem::copy_file(dir.path("perfect.ply"), dir.path("pred/000001.ply"));
  std::filesystem::copy_file(dir.path("all.ply"), dir.path("pred/000009.ply"));
  auto folder = runSieve("evaluate ground --pred " + dir.path("pred") + " --truth " + dir.path("s/labels"));
  EXPECT_EQ(folder.status, 0);
  EXPECT_NE(folder.err.find("000009.ply: no truth file"), std::string::npos) << folder.err;
  // `sieve segment` on a folder writes its segment tables beside the clouds: they are not predictions.
  ASSERT_EQ(runSieve("--sensor vlp16 segment --bin-layout xyzir " + dir.path("s/scans") + " -o " +
                     dir.path("segmented"))
                .status,
            0);
  auto tables =
      runSieve("evaluate segments --pred " + dir.path("segmented") + " --truth " + dir.path("s/labels"));
  EXPECT_EQ(tables.status, 0) << tables.err;
  EXPECT_EQ(tables.err.find("no truth file"), std::string::npos) << tables.err;
  EXPECT_NE(tables.out.find("2 frame(s)"), std::string::npos) << tables.out;
  // Ground truth poses against themselves: zero error; against a wrong count: exit 2.
  auto poses = runSieve("evaluate poses --json --pred " + dir.path("s/poses.txt") + " --truth " +
                        dir.path("s/poses.txt"));
  EXPECT_DOUBLE_EQ(jsonNumber(poses.out, "ate_rmse_m"), 0.0) << poses.out;
  test::writeBytes(dir.path("one.txt"), "1 0 0 0 0 1 0 0 0 0 1 0\n");
  EXPECT_EQ(
      runSieve("evaluate poses --pred " + dir.path("one.txt") + " --truth " + dir.path("s/poses.txt")).status,
      2);
  EXPECT_EQ(runSieve("evaluate ground --pred " + scan + " --truth " + truth + " --bin-layout xyzir").status,
            2);  // no such option
  EXPECT_EQ(runSieve("evaluate ground --pred " + dir.path("missing.ply") + " --truth " + truth).status, 2);
}

}  // namespace
}  // namespace sieve

// End-to-end: `sieve ground` on simulated scans: the PLY output contract, scores, folders, determinism, and
// the clear error for clouds without rings.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "ground/column_ground.h"
#include "ground/scan_segmenter.h"
#include "io/cloud_io.h"
#include "run_sieve.h"
#include "support/test_support.h"

namespace sieve {
namespace {

using test::jsonNumber;
using test::RunResult;
using test::runSieve;

// Issue 20: without --sensor an airborne tile and a terrestrial station take their presets, say which and
// why, and give exactly what --sensor would.
TEST(GroundCli, AirborneAndTerrestrialCloudsTakeTheirPresetsWithoutSensor) {
  test::ScratchDir dir;
  ASSERT_EQ(runSieve("-q --sensor als simulate --scene forest-hills --seed 71 -o " + dir.path("als")).status,
            0);
  struct Case {
    std::string cloud, preset, why;
  };
  std::vector<Case> cases = {{dir.path("als/scans/000000.bin"), "als", "nadir geometry"},
                             {std::string(SIEVE_SOURCE_DIR) + "/sample_scans/tls_park/scans/000000.bin",
                              "tls", "no beams and no airborne geometry"}};
  if (std::filesystem::exists(test::dataDir() + "/als/Megaplot.las"))
    cases.push_back({test::dataDir() + "/als/Megaplot.las", "als", "the LAS scan angles"});
  for (const Case& c : cases) {
    const auto detected = runSieve("ground " + c.cloud + " -o " + dir.path("detected.ply"));
    ASSERT_EQ(detected.status, 0) << c.cloud << ": " << detected.err;
    EXPECT_NE(detected.err.find("taking the " + c.preset + " preset (" + c.why), std::string::npos)
        << detected.err;
    ASSERT_EQ(
        runSieve("-q --sensor " + c.preset + " ground " + c.cloud + " -o " + dir.path("given.ply")).status,
        0);
    EXPECT_EQ(test::readBytes(dir.path("detected.ply")), test::readBytes(dir.path("given.ply"))) << c.cloud;
  }
}

// Issue 20: a camera-view crop of a KITTI frame (velodyne_reduced, as SECOND and OpenPCDet make it: x > 2.9
// m, the camera's ~81 x 29 deg view, the lowest beams gone) organises into a partial range image with
// --sensor hdl64e instead of being refused.
TEST(GroundCli, CameraViewCropOfAKittiFrameIsGroundedOnItsPartialImage) {
  SIEVE_REQUIRE_DATA("kitti00/000000.bin");
  test::ScratchDir dir;
  const PointCloud frame = io::readCloud(dataFile);
  const auto labels =
      io::readSemanticKittiLabels(test::dataDir() + "/kitti00/000000.label", (long long)frame.size());
  PointCloud crop;
  std::vector<std::uint32_t> cropLabels;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    const Point3f& p = frame.points[i];
    if (p.x > 2.9f && std::abs(p.y) < 0.86f * p.x && std::abs(p.z + 0.08f) < 0.26f * p.x) {
      crop.points.push_back(p);
      crop.intensity.push_back(frame.intensity[i]);
      cropLabels.push_back(labels[i]);
    }
  }
  io::WriteOptions kitti;
  kitti.binLayout = "xyzi";
  io::writeCloud(crop, dir.path("reduced.bin"), kitti);
  io::writeSemanticKittiLabels(dir.path("reduced.label"), cropLabels);
  const auto r = runSieve("--sensor hdl64e ground --bin-layout xyzi " + dir.path("reduced.bin") + " -o " +
                          dir.path("g.ply"));
  ASSERT_EQ(r.status, 0) << r.err;
  const auto score = runSieve("evaluate ground --json --pred " + dir.path("g.ply") + " --truth " +
                              dir.path("reduced.label"));
  EXPECT_GT(jsonNumber(score.out, "f1"), 0.97) << score.out;  // measured 0.988 (the whole frame 0.994)
}

TEST(GroundCli, OutputContractScoresAndDeterminism) {
  test::ScratchDir dir;
  ASSERT_EQ(runSieve("--sensor hdl32e simulate --scene urban --frames 2 --seed 8 --scene-extent 60 -o " +
                     dir.path("s"))
                .status,
            0);
  const std::string scan = dir.path("s/scans/000001.bin");
  // No --sensor: detected from the ring field.
  auto r = runSieve("--timing ground --bin-layout xyzir " + scan + " -o " + dir.path("g.ply"));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("\"frames\": 1, \"median_ms_per_frame\": "), std::string::npos) << r.err;
  const std::string bytes = test::readBytes(dir.path("g.ply"));
  const std::string header = bytes.substr(0, bytes.find("end_header\n") + 11);
  EXPECT_NE(header.find("format binary_little_endian 1.0\n"), std::string::npos);
  EXPECT_NE(header.find("property float x\nproperty float y\nproperty float z\nproperty float intensity\n"
                        "property uchar classification\nproperty uint segment\nend_header\n"),
            std::string::npos)
      << header;
  PointCloud input = io::readKittiBin(scan, "xyzir");
  PointCloud output = io::readCloud(dir.path("g.ply"));
  ASSERT_EQ(output.size(), input.size());  // one vertex per input point, in input order
  EXPECT_EQ(output.points[123].x, input.points[123].x);
  auto score = runSieve("evaluate ground --json --pred " + dir.path("g.ply") + " --truth " +
                        dir.path("s/labels/000001.label"));
  EXPECT_GT(jsonNumber(score.out, "f1"), 0.95) << score.out;
  std::size_t segmented = 0;
  for (auto s : output.segment) segmented += s != 0;
  EXPECT_GT(segmented, output.size() / 5);  // objects get range-image segment ids
  // Same input, same bytes.
  ASSERT_EQ(runSieve("ground --bin-layout xyzir " + scan + " -o " + dir.path("g2.ply")).status, 0);
  EXPECT_EQ(test::readBytes(dir.path("g2.ply")), bytes);
  // Folders in, folder out; naive is the baseline and scores lower.
  ASSERT_EQ(
      runSieve("ground --method naive --bin-layout xyzir " + dir.path("s/scans") + " -o " + dir.path("naive"))
          .status,
      0);
  auto naive =
      runSieve("evaluate ground --json --pred " + dir.path("naive") + " --truth " + dir.path("s/labels"));
  EXPECT_LT(jsonNumber(naive.out, "f1"), jsonNumber(score.out, "f1")) << naive.out;
}

// The airborne preset through the command line on the real tile: configs/als.toml is the library's airborne
// parameter set that the ground tests measure (test::airborneColumnParams), point for point.
TEST(GroundCli, AirbornePresetOnTheRealTile) {
  SIEVE_REQUIRE_DATA("als/Megaplot.las");
  test::ScratchDir dir;
  const auto run = runSieve("--sensor als ground " + dataFile + " -o " + dir.path("g.ply"));
  ASSERT_EQ(run.status, 0) << run.err;
  const PointCloud tile = io::readCloud(dataFile), output = io::readCloud(dir.path("g.ply"));
  ColumnGroundResult library;
  segmentByColumns(tile, test::airborneColumnParams(), library);
  ASSERT_EQ(output.size(), tile.size());
  ASSERT_EQ(output.classification.size(), tile.size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < tile.size(); ++i)
    differ += (output.classification[i] == 2) != (library.classification[i] == 2);
  EXPECT_EQ(differ, 0u);
  const auto score = runSieve("evaluate ground --json --pred " + dir.path("g.ply") + " --truth " + dataFile);
  EXPECT_LT(jsonNumber(score.out, "total_error"), 0.021) << score.out;  // measured 0.0185
}

// The terrestrial preset's [ground]: the voxel columns (a station has no rings) with the slope-following
// join.
TEST(GroundCli, TerrestrialPresetGroundOnTheStationSample) {
  test::ScratchDir dir;
  const std::string set = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/tls_park";
  const auto named = runSieve("--sensor tls ground " + set + "/scans -o " + dir.path("named"));
  ASSERT_EQ(named.status, 0) << named.err;
  ASSERT_EQ(
      runSieve("ground --method column --join-slope-radius 3 " + set + "/scans -o " + dir.path("spelled"))
          .status,
      0);
  EXPECT_EQ(test::readBytes(dir.path("named/000000.ply")), test::readBytes(dir.path("spelled/000000.ply")));
  const auto score =
      runSieve("evaluate ground --json --pred " + dir.path("named") + " --truth " + set + "/labels");
  EXPECT_GT(jsonNumber(score.out, "f1"), 0.997) << score.out;  // measured 0.9974 (0.9956 without the join)
}

// `sieve COMMAND -o OUT` (it must succeed), then the F1 of `sieve evaluate ground` against the truth.
double groundF1(const test::ScratchDir& dir, const std::string& command, const std::string& out,
                const std::string& truth) {
  const auto run = runSieve(command + " -o " + dir.path(out));
  EXPECT_EQ(run.status, 0) << run.err;
  return jsonNumber(runSieve("evaluate ground --json --pred " + dir.path(out) + " --truth " + truth).out,
                    "f1");
}

// A sensor detected from the data brings its preset's [ground] values as if it had been named; the command
// line still wins over them. The HDL-64E sample: its preset sets grazing-face-slope 45 (F1 0.9969; 0.9968
// without).
TEST(GroundCli, DetectedSensorBringsItsPresetGroundValues) {
  test::ScratchDir dir;
  const std::string set = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl64e_urban";
  const std::string scan = set + "/scans/000000.bin", truth = set + "/labels/000000.label";
  auto f1 = [&](const std::string& options, const std::string& out) {
    return groundF1(dir, options + " " + scan, out, truth);
  };
  const double named = f1("--sensor hdl64e ground", "named.ply");
  EXPECT_GT(named, 0.99);
  f1("ground", "detected.ply");
  EXPECT_EQ(test::readBytes(dir.path("detected.ply")), test::readBytes(dir.path("named.ply")));
  f1("ground --grazing-face-slope 0", "override.ply");
  EXPECT_NE(test::readBytes(dir.path("override.ply")), test::readBytes(dir.path("named.ply")));
}

// A VLP-32C's lowest beams lie 9 deg apart, so its first rings on flat ground are farther apart than the
// range-adaptive limit and growth from the seed ring stops there. Three ways across, each alone, on an urban
// scene not used to choose them (seed 34): the plane seeds and the far seeds (both on by default) and the
// longer up edges of the preset's ring-spacing-factor 1.2, with the steep banks off throughout (they join a
// little across the gap too). Measured F1 (session 8, with the occluder test): none 0.937; plane seeds 0.974,
// far seeds 0.974, long edges 0.982; the preset (all three, and the banks) 0.982.
TEST(GroundCli, Vlp32cWideLowBeamsAreCrossed) {
  test::ScratchDir dir;
  ASSERT_EQ(
      runSieve("--sensor vlp32c simulate --scene urban --frames 1 --seed 34 -o " + dir.path("s")).status, 0);
  auto f1 = [&](const std::string& options) {
    return groundF1(
        dir, "--sensor vlp32c ground --bin-layout xyzir " + options + " " + dir.path("s/scans/000000.bin"),
        "g.ply", dir.path("s/labels/000000.label"));
  };
  const double preset = f1(""),
               none = f1(
                   "--bank-max-slope 0 --ring-spacing-factor 0 --plane-seed-tolerance 0 --far-seed-slope 0"),
               planeSeeds = f1("--bank-max-slope 0 --ring-spacing-factor 0 --far-seed-slope 0"),
               farSeeds = f1("--bank-max-slope 0 --ring-spacing-factor 0 --plane-seed-tolerance 0"),
               longEdges = f1("--bank-max-slope 0 --plane-seed-tolerance 0 --far-seed-slope 0");
  EXPECT_GT(preset, 0.97);
  EXPECT_GT(planeSeeds, none + 0.03) << none;
  EXPECT_GT(farSeeds, none + 0.03) << none;
  EXPECT_GT(longEdges, none + 0.03) << none;
}

// A cloud without rings takes the terrestrial preset by itself; asked for the range image by name, it is
// refused with the way out, and nothing is written.
TEST(GroundCli, CloudWithoutRingsTakesTheColumnMethodOrSaysSo) {
  test::ScratchDir dir;
  ASSERT_EQ(runSieve("--sensor tls simulate --scene park --tls-azimuth-step 2 --tls-elevation-step 1 "
                     "--scene-extent 40 -o " +
                     dir.path("t"))
                .status,
            0);
  auto r = runSieve("ground " + dir.path("t/scans/000000.bin") + " -o " + dir.path("g.ply"));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("taking the tls preset"), std::string::npos) << r.err;
  r = runSieve("ground --method range " + dir.path("t/scans/000000.bin") + " -o " + dir.path("h.ply"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--method column"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path("h.ply")));
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

using test::runSieve;

// `sieve segment --bin-layout xyzir OPTIONS SCAN -o OUT` (it must succeed), then one figure of `sieve
// evaluate segments` against the truth ("ari" or "mean_iou").
double segmentScore(const test::ScratchDir& dir, const std::string& options, const std::string& scan,
                    const std::string& truth, const std::string& out, const std::string& figure) {
  const auto run = runSieve("segment --bin-layout xyzir " + options + " " + scan + " -o " + dir.path(out));
  EXPECT_EQ(run.status, 0) << run.err;
  return jsonNumber(runSieve("evaluate segments --json --pred " + dir.path(out) + " --truth " + truth).out,
                    figure);
}

// `sieve segment` on a spinning sensor's frame: the detected preset (hdl32e) brings its ring links (and
// link-radius 2), as --sensor hdl32e would. Sample frame 000003: mean instance IoU measured 0.603 without
// ring links, 0.806 with them.
TEST(SegmentCli, DetectedSpinningSensorBringsItsRingLinks) {
  test::ScratchDir dir;
  const std::string set = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/hdl32e_urban";
  const std::string scan = set + "/scans/000003.bin", truth = set + "/labels/000003.label";
  auto iou = [&](const std::string& options, const std::string& out) {
    return segmentScore(dir, options, scan, truth, out, "mean_iou");
  };
  const double detected = iou("", "a.ply"), off = iou("--ring-link-distance 0", "c.ply");
  EXPECT_GT(detected, off + 0.1) << off;
  ASSERT_EQ(
      runSieve("--sensor hdl32e segment --bin-layout xyzir " + scan + " -o " + dir.path("d.ply")).status, 0);
  EXPECT_EQ(test::readBytes(dir.path("d.ply")), test::readBytes(dir.path("a.ply")));
}

// A spinning sensor's segments stand on the range image's ground (--ground-method auto): the same labels as
// `sieve ground`, and better segments than on the voxel columns' ground where that misses sparse rings (the
// VLP-16 park sample: ARI measured 0.736 on the voxel-column ground, 0.980 on the range image's). A station
// has no rings: auto is column there, and range is an error.
TEST(SegmentCli, SpinningSensorsSegmentOnTheRangeImageGround) {
  test::ScratchDir dir;
  const std::string set = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/vlp16_park";
  const std::string scan = set + "/scans/000000.bin", truth = set + "/labels/000000.label";
  auto ari = [&](const std::string& options, const std::string& out) {
    return segmentScore(dir, options, scan, truth, out, "ari");
  };
  const double range = ari("", "auto.ply"), column = ari("--ground-method column", "column.ply");
  EXPECT_GT(range, 0.95);
  EXPECT_GT(range, column + 0.15) << column;
  ASSERT_EQ(runSieve("ground --bin-layout xyzir " + scan + " -o " + dir.path("ground.ply")).status, 0);
  const PointCloud segmented = io::readCloud(dir.path("auto.ply")),
                   grounded = io::readCloud(dir.path("ground.ply"));
  EXPECT_EQ(segmented.classification, grounded.classification);
  // --no-ground clusters every point, whatever the sensor.
  ASSERT_EQ(runSieve("segment --no-ground --bin-layout xyzir " + scan + " -o " + dir.path("n1.ply")).status,
            0);
  ASSERT_EQ(runSieve("segment --no-ground --ground-method column --bin-layout xyzir " + scan + " -o " +
                     dir.path("n2.ply"))
                .status,
            0);
  EXPECT_EQ(test::readBytes(dir.path("n1.ply")), test::readBytes(dir.path("n2.ply")));
  EXPECT_EQ(runSieve("segment --no-ground --ground-method range --bin-layout xyzir " + scan + " -o " +
                     dir.path("n3.ply"))
                .status,
            2);
  const std::string station = std::string(SIEVE_SOURCE_DIR) + "/sample_scans/tls_park/scans/000000.bin";
  ASSERT_EQ(runSieve("segment " + station + " -o " + dir.path("s1.ply")).status, 0);
  ASSERT_EQ(runSieve("segment --ground-method column " + station + " -o " + dir.path("s2.ply")).status, 0);
  EXPECT_EQ(test::readBytes(dir.path("s1.ply")), test::readBytes(dir.path("s2.ply")));
  const auto r = runSieve("segment --ground-method range " + station + " -o " + dir.path("s3.ply"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--ground-method column"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir.path("s3.ply")));
}

TEST(SegmentCli, TablesAndASegmentSetWithTruthClasses) {
  test::ScratchDir dir;
  ASSERT_EQ(runSieve("--sensor hdl32e simulate --scene urban --frames 1 --seed 9 --scene-extent 60 -o " +
                     dir.path("s"))
                .status,
            0);
  const std::string scan = dir.path("s/scans/000000.bin"), truth = dir.path("s/labels/000000.label");
  auto r = runSieve("segment --bin-layout xyzir " + scan + " -o " + dir.path("seg.ply") + " --segments-dir " +
                    dir.path("set") + " --truth " + truth);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string csv = test::readBytes(dir.path("seg.segments.csv"));
  EXPECT_EQ(csv.rfind("segment,points,centroid_x", 0), 0u);
  const std::size_t rows = std::size_t(std::count(csv.begin(), csv.end(), '\n')) - 1;
  EXPECT_GT(rows, 20u);
  EXPECT_NE(test::readBytes(dir.path("seg.segments.json")).find("\"eigenvalues\""), std::string::npos);
  const std::string labels = test::readBytes(dir.path("set/labels.csv"));
  EXPECT_EQ(labels.rfind("file,class,segment,ground_z\n", 0), 0u);
  EXPECT_EQ(std::size_t(std::count(labels.begin(), labels.end(), '\n')) - 1, rows);  // one file per segment
  EXPECT_NE(labels.find(",car,"), std::string::npos);
  EXPECT_NE(labels.find(",wall,"), std::string::npos);
  // A segment file holds exactly the points of that segment in the labelled cloud.
  PointCloud cloud = io::readCloud(dir.path("seg.ply"));
  PointCloud first = io::readCloud(dir.path("set/segment_000001.ply"));
  EXPECT_EQ(std::size_t(std::count(cloud.segment.begin(), cloud.segment.end(), 1u)), first.size());
  auto score = runSieve("evaluate ground --json --pred " + dir.path("seg.ply") + " --truth " + truth);
  EXPECT_GT(test::jsonNumber(score.out, "f1"), 0.96) << score.out;
  EXPECT_EQ(runSieve("segment --res 0 --bin-layout xyzir " + scan + " -o " + dir.path("bad.ply")).status, 2);
}

}  // namespace
}  // namespace sieve

namespace sieve {
namespace {

using test::runSieve;

// The tls preset separates trees (--separate-trees): a simulated conifer stand (`--scene forest`, a seed the
// parameters were not chosen on), segmented by `sieve --sensor tls segment` and scored by `sieve evaluate
// segments` against the simulator's instances, beats the same run with the separation turned off by the
// command line. Measured, mean instance IoU (every instance of 30 points or more, slivers of far trees
// included): seed 44 joined 0.515, separated 0.645.
TEST(SegmentCli, TerrestrialPresetSeparatesTheTreesOfAStand) {
  test::ScratchDir dir;
  ASSERT_EQ(
      runSieve("-q --sensor tls simulate --scene forest --seed 44 --scene-extent 25 --tls-azimuth-step 0.3 "
               "--tls-elevation-step 0.15 -o " +
               dir.path("stand"))
          .status,
      0);
  const std::string scan = dir.path("stand/scans/000000.bin"), truth = dir.path("stand/labels/000000.label");
  auto iou = [&](const std::string& options, const std::string& out) {
    const auto run = runSieve("-q --sensor tls segment " + options + " " + scan + " -o " + dir.path(out));
    EXPECT_EQ(run.status, 0) << run.err;
    return jsonNumber(runSieve("evaluate segments --json --pred " + dir.path(out) + " --truth " + truth).out,
                      "mean_iou");
  };
  const double separated = iou("", "separated.ply"), joined = iou("--separate-trees=false", "joined.ply");
  std::printf("forest stand seed 44: mean instance IoU joined %.3f, separated %.3f\n", joined, separated);
  EXPECT_GT(separated, joined + 0.05);
}

// The command line and the library's configuration call give the same segmentation under each preset: the
// preset's [segment] and range-ground [ground] values reach a library caller as they reach `sieve segment`.
TEST(SegmentCli, EachPresetSegmentsAsTheLibraryConfiguresIt) {
  const std::string samples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";
  struct Case {
    std::string preset, scan, options;
  };
  const Case cases[] = {{"hdl64e", samples + "/hdl64e_urban/scans/000000.bin", ""},
                        {"hdl32e", samples + "/hdl32e_urban/scans/000003.bin", "--bin-layout xyzir"},
                        {"vlp16", samples + "/vlp16_park/scans/000000.bin", "--bin-layout xyzir"},
                        {"tls", samples + "/tls_park/scans/000000.bin", ""}};
  test::ScratchDir dir;
  for (const Case& c : cases) {
    const auto run = runSieve("-q --sensor " + c.preset + " segment " + c.options + " " + c.scan + " -o " +
                              dir.path("s.ply"));
    ASSERT_EQ(run.status, 0) << c.preset << ": " << run.err;
    io::ReadOptions read;
    if (!c.options.empty()) read.binLayout = "xyzir";
    const PointCloud cloud = io::readCloud(c.scan, read), output = io::readCloud(dir.path("s.ply"));
    const SensorModel preset = loadSensorPreset(c.preset);
    ScanSegmenter segmenter(scanSegmentationParamsFor(&preset), preset);
    ColumnGroundResult library;
    segmenter.segment(cloud, c.scan, library);
    ASSERT_EQ(output.size(), cloud.size()) << c.preset;
    EXPECT_EQ(output.classification, library.classification) << c.preset;
    EXPECT_EQ(output.segment, library.segment) << c.preset;
    EXPECT_GT(library.segments.size(), 10u) << c.preset;
  }
}

}  // namespace
}  // namespace sieve

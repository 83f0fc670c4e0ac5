// sieve map's library call on simulated sequences and surveys with exact truth: registration error, the map's
// re-extracted ground against the merged truth, fallbacks, skips and determinism. The sanitizer tree runs
// shorter sequences (SIEVE_SHORT_QUALITY_TESTS) with the same floors.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

#include "core/angles.h"
#include "core/config.h"
#include "core/errors.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "io/scan_source.h"
#include "mapping/map_checkpoint.h"
#include "mapping/map_folder.h"
#include "mapping/map_pipeline.h"
#include "sim/simulate.h"
#include "support/test_support.h"

namespace sieve {
namespace {

namespace fs = std::filesystem;

#ifdef SIEVE_SHORT_QUALITY_TESTS
constexpr int kFrames = 8;
#else
constexpr int kFrames = 30;
#endif

struct Sequence {
  std::string scene = "urban";
  double speed = 10;
  int frames = kFrames;
  std::uint64_t seed = 31;
  std::string format = "ply";  // with per-point times
  int movingCars = 0, movingPeople = 0;
};

std::string simulate(const test::ScratchDir& dir, const Sequence& s, const std::string& name = "seq") {
  sim::SimulationOptions o;
  o.sensor = loadSensorPreset("hdl32e");
  o.scene.kind = s.scene;
  o.scene.speed = s.speed;
  o.scene.seed = s.seed;
  o.scene.extent = 80;
  o.scene.movingCars = s.movingCars;
  o.scene.movingPeople = s.movingPeople;
  o.frames = s.frames;
  o.format = s.format;
  const std::string out = dir.path(name);
  sim::runSimulation(o, out);
  return out;
}

// A terrestrial survey of the park: `stations` stations from perturbed poses (initial_poses.txt), at the
// given angular steps (deg), with the tls preset's range and noise.
std::string simulateSurvey(const test::ScratchDir& dir, std::uint64_t seed, int stations,
                           double azimuthStepDeg, double elevationStepDeg) {
  sim::SimulationOptions o;
  sim::useSensor(o, loadSensorPreset("tls"));
  o.scene.kind = "park";
  o.scene.seed = seed;
  o.stations = stations;
  o.terrestrial.azimuthStepDeg = azimuthStepDeg;
  o.terrestrial.elevationStepDeg = elevationStepDeg;
  o.format = "ply";
  const std::string out = dir.path("survey");
  sim::runSimulation(o, out);
  return out;
}

std::vector<std::string> scanFiles(const std::string& folder) {
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(fs::path(folder) / "scans")) files.push_back(e.path().string());
  std::sort(files.begin(), files.end());
  return files;
}

MapResult map(const std::vector<std::string>& files, const MapParams& params, const std::string& truthDir,
              const std::optional<PosePrior>& prior = std::nullopt, const std::string& sensor = "hdl32e") {
  const io::ReadOptions read;
  io::ScanSource source(files, read);
  MapTruth truth;
  truth.labelsDir = truthDir + "/labels";
  truth.poses = io::readPoses(truthDir + "/poses.txt");
  return buildMap(source, params, loadSensorPreset(sensor), prior, truth);
}

// The hdl32e preset's per-scan segmentation, as sieve map takes it (its [segment] table and its [ground]
// table's range-ground values), through the library's configuration call.
MapParams hdl32eParams() {
  MapParams p;
  const SensorModel hdl32e = loadSensorPreset("hdl32e");
  p.segmentation = scanSegmentationParamsFor(&hdl32e);
  p.threads = 2;
  return p;
}

double relativeError(const MapResult& r, double length) {
  for (const auto& e : r.truth->poseErrors.relative)
    if (e.segmentLength == length) return e.translationPercent;
  return -1;
}

std::size_t countStatus(const MapResult& r, FrameStatus status) {
  std::size_t n = 0;
  for (const auto& f : r.frames) n += f.registration.status == status;
  return n;
}

TEST(MapPipeline, UrbanDriveAtTenMetresPerSecondRegistersOnItsLargeSegments) {
  test::ScratchDir dir;
  const std::string seq = simulate(dir, {});
  const MapResult r = map(scanFiles(seq), hdl32eParams(), seq);
  ASSERT_TRUE(r.truth && r.truth->poses && r.truth->ground);
  EXPECT_EQ(r.survey, "sequence");
  EXPECT_EQ(r.pointSet, "segments");
  EXPECT_TRUE(r.deskewed);
  EXPECT_EQ(countStatus(r, FrameStatus::Ok), r.frames.size());
  // Measured: ATE 4 mm, 0.07-0.1 % over 10 m at 30 frames (docs/mapping.md).
  EXPECT_LT(r.truth->poseErrors.ateRmse, 0.03);
  if (kFrames >= 20) {
    EXPECT_LT(relativeError(r, 10.0), 0.4);
  }
  EXPECT_LT(relativeError(r, 1.0), 0.8);
  // The map's ground, re-extracted on the merged points, at least as good as the scans' own.
  EXPECT_GE(r.truth->mapGround.f1(), r.truth->meanFrameGroundF1 - 0.001);
  EXPECT_GT(r.truth->mapGround.f1(), 0.98);
  EXPECT_GT(r.mapSegments.stats.segments, 20u);
  EXPECT_EQ(r.map.size(), r.map.findExtra("frame")->values.size());
}

TEST(MapPipeline, ParkWithFewLargeSegmentsFallsBackToAllPoints) {
  test::ScratchDir dir;
  Sequence s;
  s.scene = "park";
  s.speed = 5;
  const std::string seq = simulate(dir, s);
  const MapResult r = map(scanFiles(seq), hdl32eParams(), seq);
  // Trees and bushes are rarely 2 m in extent within one scan: most scans fall back, visibly.
  EXPECT_GT(countStatus(r, FrameStatus::AllPoints), r.frames.size() / 2);
  bool noted = false;
  for (const auto& f : r.frames)
    noted |= f.registration.note.find("fewer than min-registration-points") != std::string::npos;
  EXPECT_TRUE(noted);
  EXPECT_LT(r.truth->poseErrors.ateRmse, 0.06);  // measured 0.02 m over 50 frames
  EXPECT_GT(r.truth->mapGround.f1(), 0.98);
}

TEST(MapPipeline, MovingCarsAndPeopleStayInTheMapAndRegistrationHolds) {
  test::ScratchDir dir;
  Sequence s;
  s.movingCars = 6;
  s.movingPeople = 8;
  s.seed = 21;
  const std::string seq = simulate(dir, s);
  const MapResult r = map(scanFiles(seq), hdl32eParams(), seq);
  EXPECT_GT(r.truth->movingPointsRead, 1000u);
  EXPECT_GT(r.truth->movingPointsKept, 0u);
  EXPECT_LT(r.truth->movingPointsKept, r.truth->movingPointsRead);  // thinned, as the rest
  EXPECT_LT(r.truth->poseErrors.ateRmse, 0.03);
}

// A four-station survey whose given poses are up to 1 m and 5 degrees off: every station within 2 cm and
// 0.05 deg of the truth (each registered to the stations before it).
TEST(MapPipeline, StationsFromPerturbedPosesLandWithinTwoCentimetres) {
  test::ScratchDir dir;
  const std::string out = simulateSurvey(dir, 4, 4, 0.4, 0.25);
  PosePrior prior;
  prior.poses = io::readPoses(out + "/initial_poses.txt");
  MapParams params;
  params.segmentation.groundMethod = "column";
  params.segmentation.columns.joinSlopeRadius = 3;  // the tls preset's
  const MapResult r = map(scanFiles(out), params, out, prior, "tls");
  EXPECT_EQ(r.survey, "stations");
  EXPECT_EQ(r.pointSet, "all");
  const auto truth = io::readPoses(out + "/poses.txt");
  ASSERT_EQ(r.frames.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    const RigidTransform error =
        RigidTransform::fromMatrix(truth.poses[k]).inverse() * r.frames[k].registration.pose;
    EXPECT_LT(error.distance(), 0.02) << "station " << k;
    EXPECT_LT(error.angleRad() * kRadToDeg, 0.05) << "station " << k;
    EXPECT_EQ(r.frames[k].registration.status, FrameStatus::Ok) << r.frames[k].registration.note;
  }
  EXPECT_GT(r.truth->mapGround.f1(), 0.98);
}

// A station given a pose 400 m away from the others overlaps nothing: it keeps its given pose, visibly.
TEST(MapPipeline, AStationThatOverlapsNothingKeepsItsGivenPoseAndSaysWhy) {
  test::ScratchDir dir;
  sim::SimulationOptions o;
  o.sensor = loadSensorPreset("tls");
  o.scene.kind = "park";
  o.scene.seed = 6;
  o.stations = 2;
  o.terrestrial.azimuthStepDeg = 0.8;
  o.terrestrial.elevationStepDeg = 0.5;
  o.terrestrial.maxRange = 60;
  o.format = "ply";
  const std::string out = dir.path("survey");
  sim::runSimulation(o, out);
  PosePrior prior;
  prior.poses = io::readPoses(out + "/poses.txt");
  prior.poses.poses[1](0, 3) += 400;
  MapParams params;
  params.segmentation.groundMethod = "column";
  const MapResult r = map(scanFiles(out), params, out, prior, "tls");
  ASSERT_EQ(r.frames.size(), 2u);
  EXPECT_EQ(r.frames[1].registration.status, FrameStatus::Prior);
  EXPECT_NE(r.frames[1].registration.note.find("overlap"), std::string::npos)
      << r.frames[1].registration.note;
  EXPECT_LT((r.frames[1].registration.pose.matrix() - prior.poses.poses[1]).cwiseAbs().maxCoeff(), 1e-9);
}

// A georeferenced station (LAS with an OGC WKT record, UTM coordinates) keeps its coordinate reference in
// crs.wkt and its coordinates to the millimetre through the map's double origin.
TEST(MapPipeline, GeoreferencedStationsKeepTheirCoordinateReference) {
  test::ScratchDir dir;
  sim::SimulationOptions o;
  o.sensor = loadSensorPreset("tls");
  o.scene.kind = "park";
  o.scene.seed = 8;
  o.terrestrial.azimuthStepDeg = 1.0;
  o.terrestrial.elevationStepDeg = 0.6;
  o.terrestrial.maxRange = 50;
  o.format = "ply";
  sim::runSimulation(o, dir.path("station"));
  PointCloud cloud = io::readCloud(dir.path("station/scans/000000.ply"));
  cloud.origin = {512345, 5201234, 250};  // the station placed in UTM
  const std::string wkt = "PROJCS[\"WGS 84 / UTM zone 32N\"]";
  VariableLengthRecord record;
  record.userId = "LASF_Projection";
  record.recordId = 2112;
  record.data.assign(wkt.begin(), wkt.end());
  record.data.push_back(0);
  cloud.metadata.vlrs.push_back(record);
  io::writeCloud(cloud, dir.path("station.las"));
  const io::ReadOptions read;
  io::ScanSource source({dir.path("station.las")}, read);
  MapParams params;
  params.segmentation.groundMethod = "column";
  const MapResult r = buildMap(source, params, loadSensorPreset("tls"), std::nullopt, std::nullopt);
  writeMapFolder(dir.path("map"), r, params, MapRunInfo{{"station.las"}, 0, "", "", ""});
  EXPECT_EQ(test::readBytes(dir.path("map/crs.wkt")), wkt + "\n");
  const PointCloud map = io::readCloud(dir.path("map/map.ply"));
  EXPECT_GT(map.origin[0], 500000);
  ASSERT_GT(map.size(), 1000u);
  // The first map point at its absolute place (LAS keeps millimetres; the map's float32 relative to its
  // origin keeps them too).
  const auto& f = map.findExtra("point")->values;
  const Point3f p = cloud.points[std::size_t(f[0])];
  EXPECT_NEAR(map.origin[0] + map.points[0].x, cloud.origin[0] + p.x, 0.002);
  EXPECT_NEAR(map.origin[1] + map.points[0].y, cloud.origin[1] + p.y, 0.002);
}

// Without a named sensor, a sequence takes the preset its first usable scan fits: an unreadable scan before
// it is passed over, as the build skips it; a terrestrial station fits the tls preset.
TEST(MapPipeline, DetectsThePresetOfTheFirstUsableScan) {
  test::ScratchDir dir;
  const std::string broken = dir.path("000000.bin");
  test::writeBytes(broken, std::string(17, 'x'));  // not a whole number of KITTI points
  const std::string samples = std::string(SIEVE_SOURCE_DIR) + "/sample_scans";
  const io::ReadOptions read;
  const auto kitti = detectSensorOfScans({broken, samples + "/hdl64e_urban/scans/000000.bin"}, read);
  ASSERT_TRUE(kitti.has_value());
  EXPECT_EQ(kitti->name, "hdl64e");
  const auto station = detectSensorOfScans({samples + "/tls_park/scans/000000.bin"}, read);
  ASSERT_TRUE(station.has_value());
  EXPECT_EQ(station->name, "tls");
  EXPECT_FALSE(detectSensorOfScans({broken}, read).has_value());
}

TEST(MapPipeline, EmptyAndDuplicatedScansAreSkippedAndKeepTheirLines) {
  test::ScratchDir dir;
  Sequence s;
  s.frames = 6;
  s.format = "bin";
  const std::string seq = simulate(dir, s);
  auto files = scanFiles(seq);
  // Scan 3 replaced by a copy of scan 2, scan 4 emptied.
  fs::copy_file(files[2], files[3], fs::copy_options::overwrite_existing);
  test::writeBytes(files[4], "");
  io::ReadOptions read;
  read.binLayout = "xyzir";
  io::ScanSource source(files, read);
  MapParams params = hdl32eParams();
  params.scanRateHz = 10;
  const MapResult r = buildMap(source, params, loadSensorPreset("hdl32e"), std::nullopt, std::nullopt);
  ASSERT_EQ(r.frames.size(), 6u);
  EXPECT_EQ(r.frames[3].registration.status, FrameStatus::Skipped);
  EXPECT_NE(r.frames[3].registration.note.find("duplicated"), std::string::npos);
  EXPECT_EQ(r.frames[4].registration.status, FrameStatus::Skipped);
  EXPECT_NE(r.frames[4].registration.note.find("no valid points"), std::string::npos);
  EXPECT_EQ(r.frames[5].registration.status, FrameStatus::Ok);
  // The skipped scans keep the guess, between their neighbours along the drive.
  const double x2 = r.frames[2].registration.pose.translation.x(),
               x3 = r.frames[3].registration.pose.translation.x(),
               x5 = r.frames[5].registration.pose.translation.x();
  EXPECT_GT(x3, x2);
  EXPECT_GT(x5, x3);
  for (const auto& f : r.frames) {
    if (f.registration.status == FrameStatus::Skipped) {
      EXPECT_EQ(f.mapPoints, 0u);
    }
  }
}

TEST(MapPipeline, FixedPosesMergeWithoutRegistering) {
  test::ScratchDir dir;
  Sequence s;
  s.frames = 5;
  const std::string seq = simulate(dir, s);
  PosePrior prior;
  prior.fixed = true;
  prior.poses = io::readPoses(seq + "/poses.txt");
  const MapResult r = map(scanFiles(seq), hdl32eParams(), seq, prior);
  for (std::size_t k = 0; k < r.frames.size(); ++k) {
    EXPECT_EQ(r.frames[k].registration.iterations, 0);
    EXPECT_LT((r.frames[k].registration.pose.matrix() - prior.poses.poses[k]).cwiseAbs().maxCoeff(), 1e-9);
  }
  EXPECT_LT(r.truth->poseErrors.ateRmse, 1e-6);
}

// The same scans give byte-identical map folders, whatever the thread count (timings.json aside).
TEST(MapPipeline, OneAndTwoThreadsWriteTheSameMapFolder) {
  test::ScratchDir dir;
  Sequence s;
  s.frames = 6;
  const std::string seq = simulate(dir, s);
  auto build = [&](int threads, const std::string& out) {
    MapParams params = hdl32eParams();
    params.threads = threads;
    const io::ReadOptions read;
    io::ScanSource source(scanFiles(seq), read);
    const MapResult r = buildMap(source, params, loadSensorPreset("hdl32e"), std::nullopt, std::nullopt);
    writeMapFolder(dir.path(out), r, params, MapRunInfo{{seq}, 0, "", "", ""});
  };
  build(1, "one");
  build(2, "two");
  for (const char* file : {"poses.txt", "frames.csv", "map.ply", "segments.csv", "summary.json",
                           "segments/labels.csv", "segments/segment_000001.ply"})
    EXPECT_EQ(test::readBytes(dir.path(std::string("one/") + file)),
              test::readBytes(dir.path(std::string("two/") + file)))
        << file;
  EXPECT_FALSE(fs::exists(dir.path("one.partial")));
  EXPECT_TRUE(isMapFolder(dir.path("two")));
}

// Issue 23: a build resumed from the checkpoint a kill leaves after any scan (its first k records) gives the
// same map, bit for bit, as the build that was not interrupted: a deskewed sequence and a station survey.
void expectSameMap(const MapResult& a, const MapResult& b, const std::string& what) {
  ASSERT_EQ(a.frames.size(), b.frames.size()) << what;
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    EXPECT_EQ(a.frames[k].registration.pose.matrix(), b.frames[k].registration.pose.matrix()) << what << k;
    EXPECT_EQ(a.frames[k].registration.status, b.frames[k].registration.status) << what << k;
    EXPECT_EQ(a.frames[k].mapPoints, b.frames[k].mapPoints) << what << k;
  }
  ASSERT_EQ(a.map.size(), b.map.size()) << what;
  EXPECT_EQ(0, std::memcmp(a.map.points.data(), b.map.points.data(), a.map.size() * sizeof(Point3f))) << what;
  EXPECT_EQ(a.map.classification, b.map.classification) << what;
  EXPECT_EQ(a.map.segment, b.map.segment) << what;
}

void checkResumesFromEveryKillPoint(const std::vector<std::string>& files, const MapParams& params,
                                    const std::optional<PosePrior>& prior, const std::string& sensor,
                                    const test::ScratchDir& dir) {
  const io::ReadOptions read;
  auto build = [&](const std::string& folder, bool resume) {
    io::ScanSource source(files, read);
    return buildMap(source, params, loadSensorPreset(sensor), prior, std::nullopt, {},
                    MapCheckpointOptions{folder, resume, "test"});
  };
  const std::string whole = dir.path("whole/checkpoint");
  const MapResult reference = build(whole, false);
  EXPECT_EQ(reference.framesReplayed, 0u);
  for (std::size_t kept = 1; kept < files.size(); ++kept) {
    const std::string folder = dir.path("kill" + std::to_string(kept) + "/checkpoint");
    fs::create_directories(folder);
    for (const auto& entry : fs::directory_iterator(whole)) {
      const std::string name = entry.path().filename().string();
      if (name == "run.key" || std::stoul(name) < kept) fs::copy(entry.path(), fs::path(folder) / name);
    }
    const MapResult resumed = build(folder, true);
    EXPECT_EQ(resumed.framesReplayed, kept);
    expectSameMap(reference, resumed, "kept " + std::to_string(kept) + " frame ");
  }
  // A resume under other parameters is refused; a damaged record names itself.
  MapParams other = params;
  other.accumulation.pointSpacing *= 2;
  io::ScanSource source(files, read);
  EXPECT_THROW(buildMap(source, other, loadSensorPreset(sensor), prior, std::nullopt, {},
                        MapCheckpointOptions{whole, true, "test"}),
               UsageError);
  const std::string record = whole + "/000000.frame";
  fs::resize_file(record, fs::file_size(record) - 3);
  try {
    build(whole, true);
    ADD_FAILURE() << "a damaged record was replayed";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000000.frame"), std::string::npos) << e.what();
  }
}

TEST(MapCheckpoint, ADeskewedSequenceResumesFromEveryScanToTheSameMap) {
  test::ScratchDir dir;
  Sequence s;
  s.frames = 5;
  s.movingCars = 2;
  const std::string seq = simulate(dir, s);
  checkResumesFromEveryKillPoint(scanFiles(seq), hdl32eParams(), std::nullopt, "hdl32e", dir);
}

TEST(MapCheckpoint, AStationSurveyResumesFromEveryStationToTheSameMap) {
  test::ScratchDir dir;
  const std::string out = simulateSurvey(dir, 5, 3, 1.2, 0.8);  // coarse stations keep the test short
  PosePrior prior;
  prior.poses = io::readPoses(out + "/initial_poses.txt");
  MapParams params;
  params.segmentation.groundMethod = "column";
  checkResumesFromEveryKillPoint(scanFiles(out), params, prior, "tls", dir);
}

// Fuzz finding (make fuzz, target checkpoint): a record of a scan with no point memcpy'd from a null
// vector (undefined behaviour, UBSan). The fuzzer's file, and a record of no point saved and loaded back.
TEST(FuzzFindings, ACheckpointRecordOfNoPointLoads) {
  test::ScratchDir dir;
  const std::string folder = dir.path("checkpoint");
  const std::string hex =
      "5349455645434b50010000000000000000000000af93ffffffffe7080202020200000000000000000000000000000000"
      "000000000000000000000000000000000000000000000200000002020202023f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f"
      "3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f3f0201020202020202020201020101020202"
      "020202020102020202020202020102010202020202020201020102010201020202020202010202020202010201020202"
      "020202414102000001020102000202020201020202020102";
  std::string bytes;
  for (std::size_t k = 0; k + 1 < hex.size(); k += 2) bytes += char(std::stoi(hex.substr(k, 2), nullptr, 16));
  {
    MapCheckpoint fresh(MapCheckpointOptions{folder, false, "k"}, "m");
    fresh.save(0, 1, 0, false, false, ColumnGroundResult{}, FrameRegistration{});
  }
  MapCheckpoint resumed(MapCheckpointOptions{folder, true, "k"}, "m");
  ASSERT_EQ(resumed.recorded(), 1u);
  FrameCheckpoint record;
  resumed.load(0, record);
  EXPECT_EQ(record.pointsHash, 1u);
  EXPECT_TRUE(record.segmentation.classification.empty());
  // The fuzzer's record: a scan of no point whose later fields are damaged, refused
  // naming the record, and without undefined behaviour on the way (the sanitizer build).
  test::writeBytes(folder + "/000000.frame", bytes);
  try {
    resumed.load(0, record);
    ADD_FAILURE() << "the fuzzer's damaged record loaded";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000000.frame"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace sieve

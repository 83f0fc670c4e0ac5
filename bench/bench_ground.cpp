// Ground segmentation per frame, one thread, buffers reused across frames (issue 4): Sieve's range-image
// method and its naive baseline, side by side with PCL's RANSAC plane (pcl::SACSegmentation) and PCL's
// progressive morphological filter on the same points.
#include <benchmark/benchmark.h>

#include <malloc.h>
#include <cstdlib>
#include <filesystem>

#include "core/config.h"
#include "ground/range_ground.h"
#include "io/cloud_io.h"

#ifdef SIEVE_WITH_PCL
#include <pcl/ModelCoefficients.h>
#include <pcl/point_types.h>
#include <pcl/segmentation/progressive_morphological_filter.h>
#include <pcl/segmentation/sac_segmentation.h>
#endif

namespace {

namespace fs = std::filesystem;

struct Frame {
  sieve::PointCloud cloud;
  sieve::SensorModel sensor;
};

const Frame& kittiFrame() {
  static Frame f = [] {
    Frame frame;
    const char* env = std::getenv("SIEVE_DATA_DIR");
    const fs::path path = fs::path(env ? env : SIEVE_DEFAULT_DATA_DIR) / "kitti00/000000.bin";
    if (fs::exists(path)) frame.cloud = sieve::io::readCloud(path.string());
    frame.sensor = sieve::loadSensorPreset("hdl64e");
    return frame;
  }();
  return f;
}

const Frame& hdl32Frame() {
  static Frame f = [] {
    Frame frame;
    const fs::path path = fs::path(SIEVE_SOURCE_DIR) / "sample_scans/hdl32e_urban/scans/000005.bin";
    if (fs::exists(path)) frame.cloud = sieve::io::readKittiBin(path.string(), "xyzir");
    frame.sensor = sieve::loadSensorPreset("hdl32e");
    return frame;
  }();
  return f;
}

void sieveGround(benchmark::State& state, const Frame& frame, bool naive) {
  if (frame.cloud.empty()) {
    state.SkipWithError("frame not found");
    return;
  }
  sieve::RangeGroundParams params;
  // The preset's face test, as `sieve --sensor NAME ground` runs it (on for hdl64e).
  const auto ground = frame.sensor.methodTables.find("ground");
  if (ground != frame.sensor.methodTables.end()) {
    const auto face = ground->second.find("grazing-face-slope");
    if (face != ground->second.end() && !face->second.items.empty())
      params.grazingFaceSlopeDeg = std::stod(face->second.items[0]);
  }
  sieve::RangeGroundSegmenter segmenter(naive ? sieve::naiveBaseline(params) : params);
  std::vector<std::uint8_t> classification;
  std::vector<std::uint32_t> segment;
  sieve::ScanOrganisation organisation;
  for (auto _ : state) {
    sieve::organiseScan(frame.cloud, frame.sensor, "bench", organisation);
    segmenter.segment(frame.cloud, organisation, frame.sensor, classification, segment);
    benchmark::DoNotOptimize(classification.data());
  }
  state.counters["points"] = double(frame.cloud.size());
  state.counters["Hz"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SieveRangeKitti(benchmark::State& s) {
  sieveGround(s, kittiFrame(), false);
}
void BM_SieveNaiveKitti(benchmark::State& s) {
  sieveGround(s, kittiFrame(), true);
}
void BM_SieveRangeHdl32e(benchmark::State& s) {
  sieveGround(s, hdl32Frame(), false);
}
void BM_SieveNaiveHdl32e(benchmark::State& s) {
  sieveGround(s, hdl32Frame(), true);
}
BENCHMARK(BM_SieveRangeKitti)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveNaiveKitti)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveRangeHdl32e)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveNaiveHdl32e)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_PCL
pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const sieve::PointCloud& cloud) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : cloud.points)
    if (sieve::isValidPoint(p)) out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

void pclRansac(benchmark::State& state, const Frame& frame) {
  if (frame.cloud.empty()) {
    state.SkipWithError("frame not found");
    return;
  }
  auto cloud = toPcl(frame.cloud);
  for (auto _ : state) {
    pcl::SACSegmentation<pcl::PointXYZ> sac;
    sac.setModelType(pcl::SACMODEL_PLANE);
    sac.setMethodType(pcl::SAC_RANSAC);
    sac.setDistanceThreshold(0.15);  // data/README.md: the measured RANSAC peer
    sac.setMaxIterations(100);
    sac.setInputCloud(cloud);
    pcl::PointIndices inliers;
    pcl::ModelCoefficients coefficients;
    sac.segment(inliers, coefficients);
    benchmark::DoNotOptimize(inliers.indices.data());
  }
  state.counters["Hz"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void pclMorphological(benchmark::State& state, const Frame& frame) {
  if (frame.cloud.empty()) {
    state.SkipWithError("frame not found");
    return;
  }
  auto cloud = toPcl(frame.cloud);
  for (auto _ : state) {
    pcl::ProgressiveMorphologicalFilter<pcl::PointXYZ> pmf;
    pmf.setInputCloud(cloud);
    // PCL's tutorial settings but a 1 m cell and an 8-cell window: the 0.5 m / 16 defaults take ~60 s per
    // KITTI frame here.
    pmf.setMaxWindowSize(8);
    pmf.setSlope(1.0f);
    pmf.setInitialDistance(0.3f);
    pmf.setMaxDistance(2.0f);
    pmf.setCellSize(1.0f);
    pcl::Indices ground;
    pmf.extract(ground);
    benchmark::DoNotOptimize(ground.data());
  }
  state.counters["Hz"] = benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_Peer_PclRansacKitti(benchmark::State& s) {
  pclRansac(s, kittiFrame());
}
void BM_Peer_PclRansacHdl32e(benchmark::State& s) {
  pclRansac(s, hdl32Frame());
}
void BM_Peer_PclMorphologicalKitti(benchmark::State& s) {
  pclMorphological(s, kittiFrame());
}
void BM_Peer_PclMorphologicalHdl32e(benchmark::State& s) {
  pclMorphological(s, hdl32Frame());
}
BENCHMARK(BM_Peer_PclRansacKitti)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclRansacHdl32e)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclMorphologicalKitti)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_Peer_PclMorphologicalHdl32e)->Unit(benchmark::kMillisecond)->Iterations(1);
#endif

}  // namespace

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // as the CLI: no fresh page faults per frame
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

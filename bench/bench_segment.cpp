// Voxel-column ground and 3D segments ([B], issue 5), one thread, buffers warm: a simulated 1.7 M-point
// terrestrial station (target <= 0.15 s; CSF takes 0.45 s on 1.7 M TLS points here) in exact and --fast mode,
// and the KITTI frame (target <= 5 ms). Side by side: pcl::EuclideanClusterExtraction on the same non-ground
// points of the KITTI frame as Sieve's voxel clustering of them (--no-ground; target >= 20x faster), at 0.3 m
// tolerance, where the two agree best (ARI 0.94, tests/ground/pcl_cluster_test.cpp). Memory (target: peak
// <= 3x the input points as read): the heap a cold call allocates at its peak, result included, over the
// bytes of the cloud's points and attributes (counters peak_MB, input_MB, peak_per_input).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <new>

#include "core/classes.h"
#include "ground/column_ground.h"
#include "ground/range_ground.h"
#include "ground/ring_links.h"
#include "ground/scan_segmenter.h"
#include "io/cloud_io.h"
#include "peers/cloth_simulation_filter.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"

#ifdef SIEVE_WITH_PCL
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#endif

// Heap accounting for the memory counters: every operator new of this binary goes through malloc and is
// counted by its usable size.
namespace heap {
std::atomic<std::size_t> current{0}, peak{0};
void add(void* p) {
  const std::size_t now = current += malloc_usable_size(p);
  std::size_t seen = peak.load();
  while (now > seen && !peak.compare_exchange_weak(seen, now)) {
  }
}
void* allocate(std::size_t bytes) {
  void* p = std::malloc(std::max<std::size_t>(bytes, 1));
  if (!p) throw std::bad_alloc();
  add(p);
  return p;
}
void release(void* p) {
  if (!p) return;
  current -= malloc_usable_size(p);
  std::free(p);
}
}  // namespace heap

void* operator new(std::size_t bytes) {
  return heap::allocate(bytes);
}
void* operator new[](std::size_t bytes) {
  return heap::allocate(bytes);
}
void operator delete(void* p) noexcept {
  heap::release(p);
}
void operator delete[](void* p) noexcept {
  heap::release(p);
}
void operator delete(void* p, std::size_t) noexcept {
  heap::release(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  heap::release(p);
}

namespace {

namespace fs = std::filesystem;

// Bytes of a cloud's points and per-point attributes: the memory of the input as read.
double cloudBytes(const sieve::PointCloud& c) {
  std::size_t bytes = c.points.size() * sizeof(sieve::Point3f) + c.intensity.size() * sizeof(float) +
                      c.ring.size() * sizeof(std::uint16_t) + c.time.size() * sizeof(double) +
                      c.returnNumber.size() + c.classification.size() +
                      c.segment.size() * sizeof(std::uint32_t);
  return double(bytes);
}

// The park station of docs/ground.md's Table 1 at the scanner's 0.2 deg azimuth step (1.03 M points), or at
// 0.12 deg (1.7 M points, the size).
sieve::PointCloud simulateStation(double azimuthStepDeg) {
  sieve::sim::SceneOptions so;
  so.kind = "park";
  so.seed = 4;
  so.speed = 0;
  so.mountingHeight = 1.5;
  const sieve::sim::Scene scene = sieve::sim::generateScene(so);
  const sieve::sim::RayCaster caster(scene);
  sieve::sim::TerrestrialOptions options;
  options.azimuthStepDeg = azimuthStepDeg;
  return sieve::sim::simulateTerrestrialScan(scene, caster, options, 4).cloud;
}

const sieve::PointCloud& tableOneStation() {
  static const sieve::PointCloud cloud = simulateStation(0.2);
  return cloud;
}

const sieve::PointCloud& terrestrialStation() {
  static const sieve::PointCloud cloud = simulateStation(0.12);
  return cloud;
}

// A file of the shared data folder ($SIEVE_DATA_DIR or the build's default), empty when absent.
sieve::PointCloud readDataCloud(const char* relative) {
  const char* env = std::getenv("SIEVE_DATA_DIR");
  const fs::path path = fs::path(env ? env : SIEVE_DEFAULT_DATA_DIR) / relative;
  return fs::exists(path) ? sieve::io::readCloud(path.string()) : sieve::PointCloud();
}

const sieve::PointCloud& kittiFrame() {
  static const sieve::PointCloud cloud = readDataCloud("kitti00/000000.bin");
  return cloud;
}

// The KITTI frame's non-ground points by Sieve's own ground (the input of both clusterings).
const sieve::PointCloud& kittiNonGround() {
  static const sieve::PointCloud cloud = [] {
    sieve::PointCloud out;
    const auto& frame = kittiFrame();
    if (frame.empty()) return out;
    sieve::ColumnGroundResult result;
    sieve::segmentByColumns(frame, {}, result);
    for (std::size_t i = 0; i < frame.size(); ++i)
      if (result.classification[i] == sieve::code(sieve::PointClass::Unclassified))
        out.points.push_back(frame.points[i]);
    return out;
  }();
  return cloud;
}

void columns(benchmark::State& state, const sieve::PointCloud& cloud, bool fast, bool noGround = false,
             const sieve::ScanLinkParams& scanLinks = {}) {
  if (cloud.empty()) {
    state.SkipWithError("input not found");
    return;
  }
  sieve::ColumnGroundParams params;
  params.fast = fast;
  params.noGround = noGround;
  params.scanLinks = scanLinks;
  sieve::ColumnGroundResult result;
  for (auto _ : state) {
    sieve::segmentByColumns(cloud, params, result);
    benchmark::DoNotOptimize(result.segment.data());
  }
  state.counters["points"] = double(cloud.size());
  state.counters["segments"] = double(result.stats.segments);
  // One cold call (fresh result) for the peak heap it needs.
  const std::size_t before = heap::current.load();
  heap::peak = before;
  {
    sieve::ColumnGroundResult cold;
    sieve::segmentByColumns(cloud, params, cold);
  }
  const double peak = double(heap::peak.load() - before);
  state.counters["peak_MB"] = peak / 1e6;
  state.counters["input_MB"] = cloudBytes(cloud) / 1e6;
  state.counters["peak_per_input"] = peak / cloudBytes(cloud);
}

void BM_SieveColumnsTls1700k(benchmark::State& s) {
  columns(s, terrestrialStation(), false);
}
// The tls preset's scan links (configs/tls.toml's [segment] table; the station is at the origin).
void BM_SieveColumnsTls1700kScanLinks(benchmark::State& s) {
  const sieve::SensorModel tls = sieve::loadSensorPreset("tls");
  columns(s, terrestrialStation(), false, false, sieve::scanSegmentationParamsFor(&tls).columns.scanLinks);
}
void BM_SieveColumnsTls1700kFast(benchmark::State& s) {
  columns(s, terrestrialStation(), true);
}
void BM_SieveColumnsTableOneStation1030k(benchmark::State& s) {
  columns(s, tableOneStation(), false);
}
void BM_SieveColumnsTableOneStation1030kFast(benchmark::State& s) {
  columns(s, tableOneStation(), true);
}
void BM_SieveColumnsKitti(benchmark::State& s) {
  columns(s, kittiFrame(), false);
}
void BM_SieveColumnsKittiFast(benchmark::State& s) {  // [B]'s fast mode: no nearest-first joining
  columns(s, kittiFrame(), true);
}
// The hdl64e preset's `sieve segment` values (its [segment] table and its [ground] table's range-ground
// values, the grazing face test among them), through the library's configuration call.
sieve::ScanSegmentationParams hdl64eSegmentation(bool onRangeGround) {
  const sieve::SensorModel hdl64e = sieve::loadSensorPreset("hdl64e");
  sieve::ScanSegmentationParams p = sieve::scanSegmentationParamsFor(&hdl64e);
  p.groundMethod = onRangeGround ? "range" : "column";
  return p;
}

// `sieve segment` on a KITTI frame with the hdl64e preset (the library call both `segment` and `map` make),
// on the range image's ground (ground-method auto: the range ground with the preset's grazing face test, ring
// links on its image, then the voxel segments of the other points) or on the voxel columns' (column: the ring
// links' own range image, then Algorithm 1 and 2).
void segmentKitti(benchmark::State& state, bool onRangeGround) {
  const auto& cloud = kittiFrame();
  if (cloud.empty()) {
    state.SkipWithError("input not found");
    return;
  }
  sieve::ScanSegmenter segmenter(hdl64eSegmentation(onRangeGround), sieve::loadSensorPreset("hdl64e"));
  sieve::ColumnGroundResult result;
  for (auto _ : state) {
    segmenter.segment(cloud, "bench", result);
    benchmark::DoNotOptimize(result.segment.data());
  }
  state.counters["points"] = double(cloud.size());
  state.counters["segments"] = double(result.stats.segments);
}
void BM_SieveColumnsKittiRingLinks(benchmark::State& s) {
  segmentKitti(s, false);
}
void BM_SieveSegmentKittiRangeGround(benchmark::State& s) {
  segmentKitti(s, true);
}
void BM_SieveVoxelClustersKittiNonGround(benchmark::State& s) {
  columns(s, kittiNonGround(), false, true);  // --no-ground: Algorithm 2 alone, as the peer
}
// The peer of data/README.md's speed row (CSF with a 0.5 m cloth on 1.7 M terrestrial points: 450 ms for the
// reference implementation): bench/peers' CSF, written from the paper, on the same station.
void BM_Peer_ClothSimulationTls1700k(benchmark::State& state) {
  const auto& cloud = terrestrialStation();
  sieve::peers::ClothParams params;
  params.clothResolution = 0.5;
  int iterations = 0;
  for (auto _ : state) {
    const auto result = sieve::peers::clothSimulationFilter(cloud, params);
    iterations = result.iterations;
    benchmark::DoNotOptimize(result.ground.data());
  }
  state.counters["points"] = double(cloud.size());
  state.counters["cloth_iterations"] = iterations;
}
// Airborne ground on data/als/Megaplot.las side by side: the als preset (densification), its voxel columns
// alone (densify-seed-cell 0), and the cloth filter peer at the settings tuned on this tile (cloth 2 m,
// rigidness 2, 0.1 m; data/README.md's reference CSF: 59 ms tuned). Counter: total error against the ASPRS
// classes.
const sieve::PointCloud& megaplot() {
  static const sieve::PointCloud cloud = readDataCloud("als/Megaplot.las");
  return cloud;
}
double totalError(const sieve::PointCloud& cloud, const std::vector<bool>& ground) {
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) wrong += ground[i] != (cloud.classification[i] == 2);
  return double(wrong) / double(std::max<std::size_t>(1, cloud.size()));
}
// The als preset's column parameters as `sieve segment` takes them; without densification, [B]'s flat columns
// with the preset's surface test.
sieve::ColumnGroundParams airborneParams(bool densify) {
  const sieve::SensorModel als = sieve::loadSensorPreset("als");
  sieve::ColumnGroundParams p = sieve::scanSegmentationParamsFor(&als).columns;
  if (!densify) p.densify.seedCell = 0;
  return p;
}
void airborneGround(benchmark::State& state, bool densify) {
  const auto& cloud = megaplot();
  if (cloud.empty()) {
    state.SkipWithError("input not found");
    return;
  }
  sieve::ColumnGroundResult result;
  for (auto _ : state) {
    sieve::segmentByColumns(cloud, airborneParams(densify), result);
    benchmark::DoNotOptimize(result.classification.data());
  }
  std::vector<bool> ground(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) ground[i] = result.classification[i] == 2;
  state.counters["points"] = double(cloud.size());
  state.counters["total_error_pct"] = 100 * totalError(cloud, ground);
}
void BM_SieveAirborneMegaplotDensified(benchmark::State& s) {
  airborneGround(s, true);
}
void BM_SieveAirborneMegaplotColumnsAlone(benchmark::State& s) {
  airborneGround(s, false);
}
void BM_Peer_ClothTunedMegaplot(benchmark::State& state) {
  const auto& cloud = megaplot();
  if (cloud.empty()) {
    state.SkipWithError("input not found");
    return;
  }
  sieve::peers::ClothParams params;
  params.clothResolution = 2.0;
  params.rigidness = 2;
  params.classThreshold = 0.1;
  sieve::peers::ClothResult result;
  for (auto _ : state) {
    result = sieve::peers::clothSimulationFilter(cloud, params);
    benchmark::DoNotOptimize(result.ground.data());
  }
  std::vector<bool> ground(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) ground[i] = result.ground[i] != 0;
  state.counters["points"] = double(cloud.size());
  state.counters["total_error_pct"] = 100 * totalError(cloud, ground);
}
BENCHMARK(BM_SieveAirborneMegaplotDensified)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveAirborneMegaplotColumnsAlone)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_ClothTunedMegaplot)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsTls1700k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsTls1700kScanLinks)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsTls1700kFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_ClothSimulationTls1700k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsTableOneStation1030k)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsTableOneStation1030kFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsKitti)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsKittiFast)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveColumnsKittiRingLinks)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveSegmentKittiRangeGround)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveVoxelClustersKittiNonGround)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_PCL
void BM_Peer_PclEuclideanClustersKittiNonGround(benchmark::State& state) {
  const auto& points = kittiNonGround();
  if (points.empty()) {
    state.SkipWithError("input not found");
    return;
  }
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : points.points) cloud->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  std::vector<pcl::PointIndices> clusters;
  for (auto _ : state) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    tree->setInputCloud(cloud);
    pcl::EuclideanClusterExtraction<pcl::PointXYZ> extraction;
    extraction.setClusterTolerance(0.3);
    extraction.setMinClusterSize(10);
    extraction.setMaxClusterSize(10000000);
    extraction.setSearchMethod(tree);
    extraction.setInputCloud(cloud);
    clusters.clear();
    extraction.extract(clusters);
    benchmark::DoNotOptimize(clusters.data());
  }
  state.counters["points"] = double(cloud->size());
  state.counters["segments"] = double(clusters.size());
}
BENCHMARK(BM_Peer_PclEuclideanClustersKittiNonGround)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // as the CLI: no fresh page faults per run
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

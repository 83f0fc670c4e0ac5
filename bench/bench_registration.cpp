// Registration of one scan against the scan before it, one thread, side by side with PCL's ICP and GICP on
// the same frames (target: <= 15 ms per KITTI-sized frame, >= 2x faster than
// pcl::GeneralizedIterativeClosestPoint at equal or lower error). Frames: the real registration pair
// (HDL-32E, error against relative.txt) and two consecutive simulated HDL-64E scans in KITTI order at 10 m/s
// (124 k points, error against the exact truth). Sieve's time is ScanRegistration::registerScan as sieve map
// calls it once the scan is segmented: the choice of registration points, their surfaces, ICP and the local
// map's update (counters: error_mm, error_deg).
#include <benchmark/benchmark.h>
#include <malloc.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "core/angles.h"
#include "core/config.h"
#include "ground/scan_segmenter.h"
#include "io/cloud_io.h"
#include "io/poses.h"
#include "registration/scan_registration.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"

#if __has_include(<nanoflann.hpp>)
#include <nanoflann.hpp>
#define SIEVE_WITH_NANOFLANN
#endif

#ifdef SIEVE_WITH_PCL
#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>
#endif

namespace {

namespace fs = std::filesystem;

std::string dataDir() {
  if (const char* env = std::getenv("SIEVE_DATA_DIR")) return env;
  return SIEVE_DEFAULT_DATA_DIR;
}

// Two scans, the first one's frame as the map, and the true motion from the second into the first.
struct Pair {
  std::string name;
  sieve::PointCloud target, source;
  sieve::RigidTransform truth;  // source sensor -> target sensor
  sieve::SensorModel sensor;
  sieve::ScanSegmentationParams segmentation;
  sieve::ColumnGroundResult targetSegments, sourceSegments;
  bool ok = false;
};

// What `sieve segment` and `sieve map` take under the sensor's preset ([segment], and [ground]'s range-ground
// values), through the library's configuration call.
sieve::ScanSegmentationParams presetSegmentation(const sieve::SensorModel& sensor) {
  return sieve::scanSegmentationParamsFor(&sensor);
}

void segment(Pair& p) {
  sieve::ScanSegmenter segmenter(p.segmentation, p.sensor);
  segmenter.segment(p.target, "target", p.targetSegments);
  segmenter.segment(p.source, "source", p.sourceSegments);
  p.ok = true;
}

const Pair& realPair() {
  static Pair pair = [] {
    Pair p;
    p.name = "registration_pair";
    const std::string dir = dataDir() + "/registration_pair";
    if (!fs::exists(dir + "/relative.txt")) return p;
    p.target = sieve::io::readCloud(dir + "/251370668.pcd");
    p.source = sieve::io::readCloud(dir + "/251371071.pcd");
    p.truth = sieve::RigidTransform::fromMatrix(sieve::io::readPoses(dir + "/relative.txt").poses[0]);
    p.sensor = sieve::loadSensorPreset("hdl32e");
    p.segmentation = presetSegmentation(p.sensor);
    segment(p);
    return p;
  }();
  return pair;
}

const Pair& kittiSizedPair() {
  static Pair pair = [] {
    Pair p;
    p.name = "hdl64e_sim";
    p.sensor = sieve::loadSensorPreset("hdl64e");
    sieve::sim::SceneOptions so;
    so.kind = "urban";
    so.seed = 3;
    so.speed = 10;
    so.duration = 0.4;
    const sieve::sim::Scene scene = sieve::sim::generateScene(so);
    const sieve::sim::RayCaster caster(scene);
    sieve::sim::SpinningOptions o;
    o.sensor = p.sensor;
    o.columns = sieve::sim::columnsForRate(p.sensor, 10);
    o.order = "kitti";
    const auto a = sieve::sim::simulateSpinningScan(scene, caster, o, 1, 3);
    const auto b = sieve::sim::simulateSpinningScan(scene, caster, o, 2, 3);
    p.target = a.cloud;
    p.source = b.cloud;
    p.target.time.clear();  // KITTI .bin files carry no times
    p.source.time.clear();
    p.truth = sieve::RigidTransform::fromMatrix(a.referencePose).inverse() *
              sieve::RigidTransform::fromMatrix(b.referencePose);
    p.segmentation = presetSegmentation(p.sensor);
    segment(p);
    return p;
  }();
  return pair;
}

void setError(benchmark::State& state, const sieve::RigidTransform& estimate,
              const sieve::RigidTransform& truth) {
  const sieve::RigidTransform error = truth.inverse() * estimate;
  state.counters["error_mm"] = 1000 * error.distance();
  state.counters["error_deg"] = error.angleRad() * sieve::kRadToDeg;
}

void sieveRegistration(benchmark::State& state, const Pair& p, const std::string& pointSet) {
  if (!p.ok) {
    state.SkipWithError("input not found");
    return;
  }
  sieve::RegistrationParams params;
  params.pointSet = pointSet;
  sieve::ScanRegistration prepared(params);
  const sieve::RegistrationInput target{&p.target.points,
                                        &p.targetSegments.classification,
                                        &p.targetSegments.segment,
                                        &p.targetSegments.segments,
                                        nullptr,
                                        0.1};
  const sieve::RegistrationInput source{&p.source.points,
                                        &p.sourceSegments.classification,
                                        &p.sourceSegments.segment,
                                        &p.sourceSegments.segments,
                                        nullptr,
                                        0.1};
  prepared.addScan(target, sieve::RigidTransform{}, sieve::FrameStatus::Ok);
  sieve::FrameRegistration result;
  for (auto _ : state) {
    state.PauseTiming();
    sieve::ScanRegistration registration = prepared;  // the map of the scan before, fresh each time
    state.ResumeTiming();
    result = registration.registerScan(source, sieve::RigidTransform{});
    benchmark::DoNotOptimize(result.pose.translation.data());
  }
  setError(state, result.pose, p.truth);
  state.counters["points"] = double(p.source.size());
  state.counters["registration_points"] = double(result.points);
  state.counters["iterations"] = result.iterations;
}

// A KITTI-sized drive: ten simulated HDL-64E scans in KITTI order at 10 m/s, each registered to the local map
// of the scans before as sieve map does (the steady state: the guess from the constant velocity, the
// correspondence distance from the guesses' errors so far). The time is that of nine registrations.
struct Drive {
  std::vector<sieve::PointCloud> scans;
  std::vector<sieve::ColumnGroundResult> segments;
  std::vector<sieve::RigidTransform> truth;
};

const Drive& kittiSizedDrive() {
  static Drive drive = [] {
    Drive d;
    const sieve::SensorModel sensor = sieve::loadSensorPreset("hdl64e");
    sieve::sim::SceneOptions so;
    so.kind = "urban";
    so.seed = 5;
    so.speed = 10;
    so.duration = 1.2;
    const sieve::sim::Scene scene = sieve::sim::generateScene(so);
    const sieve::sim::RayCaster caster(scene);
    sieve::sim::SpinningOptions o;
    o.sensor = sensor;
    o.columns = sieve::sim::columnsForRate(sensor, 10);
    o.order = "kitti";
    const auto segmentation = presetSegmentation(sensor);
    sieve::ScanSegmenter segmenter(segmentation, sensor);
    for (int k = 0; k < 10; ++k) {
      auto scan = sieve::sim::simulateSpinningScan(scene, caster, o, k, 5);
      scan.cloud.time.clear();
      d.truth.push_back(sieve::RigidTransform::fromMatrix(scan.referencePose));
      d.segments.emplace_back();
      segmenter.segment(scan.cloud, "sim", d.segments.back());
      d.scans.push_back(std::move(scan.cloud));
    }
    return d;
  }();
  return drive;
}

void BM_SieveRegistrationKittiSizedDrive(benchmark::State& state) {
  const Drive& d = kittiSizedDrive();
  double last = 0;
  for (auto _ : state) {
    sieve::ScanRegistration registration{sieve::RegistrationParams{}};
    for (std::size_t k = 0; k < d.scans.size(); ++k) {
      const sieve::RegistrationInput input{&d.scans[k].points,
                                           &d.segments[k].classification,
                                           &d.segments[k].segment,
                                           &d.segments[k].segments,
                                           nullptr,
                                           0.1};
      if (k == 0) {
        registration.addScan(input, sieve::RigidTransform{}, sieve::FrameStatus::Ok);
        continue;
      }
      const auto result = registration.registerScan(input, registration.predict(nullptr));
      if (k + 1 == d.scans.size()) {
        const sieve::RigidTransform truth = d.truth[0].inverse() * d.truth[k];
        const sieve::RigidTransform error = truth.inverse() * result.pose;
        last = 1000 * error.distance();
      }
    }
  }
  // Time per iteration is that of nine registrations: divide by scans_registered.
  state.counters["scans_registered"] = double(d.scans.size() - 1);
  state.counters["final_error_mm"] = last;
}
BENCHMARK(BM_SieveRegistrationKittiSizedDrive)->Unit(benchmark::kMillisecond);

// The neighbour structure of the local map, measured on what registration asks of it: the dense samples of
// five KITTI-sized scans placed by their true poses (the map), and the next scan's registration points (the
// queries), one nearest neighbour each within 1 m. The voxel hash is updated in place scan by scan; a k-d
// tree (nanoflann, FLANN) is rebuilt over the whole map for each scan.
struct NeighbourProblem {
  std::vector<sieve::SurfacePoint> map;
  std::vector<Eigen::Vector3f> queries;
};

const NeighbourProblem& neighbourProblem() {
  static NeighbourProblem problem = [] {
    NeighbourProblem n;
    const Drive& d = kittiSizedDrive();
    auto place = [&](std::size_t k, double voxel, std::vector<Eigen::Vector3f>& out) {
      std::vector<std::uint32_t> all, kept;
      for (std::uint32_t i = 0; i < d.scans[k].size(); ++i) all.push_back(i);
      sieve::thinToVoxels(d.scans[k].points, all, voxel, kept);
      const sieve::RigidTransform pose = d.truth[0].inverse() * d.truth[k];
      for (auto i : kept) {
        const auto& p = d.scans[k].points[i];
        out.push_back((pose * Eigen::Vector3d(p.x, p.y, p.z)).cast<float>());
      }
    };
    std::vector<Eigen::Vector3f> map;
    for (std::size_t k = 0; k < 5; ++k) place(k, 0.2, map);
    for (const auto& p : map) {
      sieve::SurfacePoint s;
      s.position = {p.x(), p.y(), p.z()};
      n.map.push_back(s);
    }
    place(5, 0.5, n.queries);
    return n;
  }();
  return problem;
}

void BM_NeighboursVoxelHash(benchmark::State& state) {
  const NeighbourProblem& n = neighbourProblem();
  sieve::LocalMap map(sieve::LocalMapParams{1.0, 255, 0.0, 1e9});
  map.add(n.map, sieve::RigidTransform{});
  std::size_t found = 0;
  for (auto _ : state) {
    found = 0;
    for (const auto& q : n.queries) found += map.nearest(q, 1.0f) != nullptr;
    benchmark::DoNotOptimize(found);
  }
  state.counters["map_points"] = double(n.map.size());
  state.counters["queries"] = double(n.queries.size());
  state.counters["found"] = double(found);
}
BENCHMARK(BM_NeighboursVoxelHash)->Unit(benchmark::kMillisecond);

void BM_NeighboursVoxelHashWithUpdate(benchmark::State& state) {  // one scan's insertion of its samples too
  const NeighbourProblem& n = neighbourProblem();
  const std::vector<sieve::SurfacePoint> scan(n.map.begin(),
                                              n.map.begin() + std::ptrdiff_t(n.map.size() / 5));
  std::size_t found = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sieve::LocalMap map(sieve::LocalMapParams{1.0, 255, 0.0, 1e9});
    map.add(std::vector<sieve::SurfacePoint>(n.map.begin() + std::ptrdiff_t(n.map.size() / 5), n.map.end()),
            sieve::RigidTransform{});
    state.ResumeTiming();
    map.add(scan, sieve::RigidTransform{});
    found = 0;
    for (const auto& q : n.queries) found += map.nearest(q, 1.0f) != nullptr;
    benchmark::DoNotOptimize(found);
  }
  state.counters["found"] = double(found);
}
BENCHMARK(BM_NeighboursVoxelHashWithUpdate)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_NANOFLANN
struct NanoflannCloud {
  const std::vector<sieve::SurfacePoint>* points;
  std::size_t kdtree_get_point_count() const { return points->size(); }
  float kdtree_get_pt(std::size_t i, std::size_t dim) const {
    const auto& p = (*points)[i].position;
    return dim == 0 ? p.x : dim == 1 ? p.y : p.z;
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

void BM_Peer_NeighboursNanoflannRebuilt(benchmark::State& state) {
  const NeighbourProblem& n = neighbourProblem();
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, NanoflannCloud>,
                                                   NanoflannCloud, 3>;
  NanoflannCloud cloud{&n.map};
  std::size_t found = 0;
  for (auto _ : state) {
    Tree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
    tree.buildIndex();
    found = 0;
    for (const auto& q : n.queries) {
      std::size_t index;
      float d2;
      nanoflann::KNNResultSet<float> result(1);
      result.init(&index, &d2);
      tree.findNeighbors(result, q.data(), nanoflann::SearchParams());
      found += d2 <= 1.0f;
    }
    benchmark::DoNotOptimize(found);
  }
  state.counters["found"] = double(found);
}
BENCHMARK(BM_Peer_NeighboursNanoflannRebuilt)->Unit(benchmark::kMillisecond);
#endif

void BM_SieveRegistrationPair(benchmark::State& s) {
  sieveRegistration(s, realPair(), "segments");
}
void BM_SieveRegistrationPairAllPoints(benchmark::State& s) {
  sieveRegistration(s, realPair(), "all");
}
void BM_SieveRegistrationKittiSized(benchmark::State& s) {
  sieveRegistration(s, kittiSizedPair(), "segments");
}
void BM_SieveRegistrationKittiSizedAllPoints(benchmark::State& s) {
  sieveRegistration(s, kittiSizedPair(), "all");
}
BENCHMARK(BM_SieveRegistrationPair)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveRegistrationPairAllPoints)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveRegistrationKittiSized)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SieveRegistrationKittiSizedAllPoints)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_PCL
pcl::PointCloud<pcl::PointXYZ>::Ptr toPcl(const sieve::PointCloud& c) {
  pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : c.points)
    if (sieve::isValidPoint(p)) out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
  return out;
}

// PCL's registrations with their defaults on the valid points (as data/README.md measured them), and on the
// points thinned to a 0.25 m voxel grid, each from the identity.
template <class Registration>
void pclRegistration(benchmark::State& state, const Pair& p, double leaf) {
  if (!p.ok) {
    state.SkipWithError("input not found");
    return;
  }
  auto target = toPcl(p.target), source = toPcl(p.source);
  if (leaf > 0) {
    pcl::VoxelGrid<pcl::PointXYZ> grid;
    grid.setLeafSize(float(leaf), float(leaf), float(leaf));
    pcl::PointCloud<pcl::PointXYZ>::Ptr t(new pcl::PointCloud<pcl::PointXYZ>),
        s(new pcl::PointCloud<pcl::PointXYZ>);
    grid.setInputCloud(target);
    grid.filter(*t);
    grid.setInputCloud(source);
    grid.filter(*s);
    target = t;
    source = s;
  }
  Eigen::Matrix4f estimate = Eigen::Matrix4f::Identity();
  for (auto _ : state) {
    Registration registration;
    registration.setInputSource(source);
    registration.setInputTarget(target);
    pcl::PointCloud<pcl::PointXYZ> aligned;
    registration.align(aligned);
    estimate = registration.getFinalTransformation();
    benchmark::DoNotOptimize(aligned.data());
  }
  setError(state, sieve::RigidTransform::fromMatrix(estimate.cast<double>()), p.truth);
  state.counters["points"] = double(source->size());
}

void BM_Peer_NeighboursFlannRebuilt(benchmark::State& state) {
  const NeighbourProblem& n = neighbourProblem();
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : n.map) cloud->push_back(pcl::PointXYZ(p.position.x, p.position.y, p.position.z));
  std::size_t found = 0;
  std::vector<int> index(1);
  std::vector<float> d2(1);
  for (auto _ : state) {
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(cloud);
    found = 0;
    for (const auto& q : n.queries)
      if (tree.nearestKSearch(pcl::PointXYZ(q.x(), q.y(), q.z()), 1, index, d2) > 0) found += d2[0] <= 1.0f;
    benchmark::DoNotOptimize(found);
  }
  state.counters["found"] = double(found);
}
BENCHMARK(BM_Peer_NeighboursFlannRebuilt)->Unit(benchmark::kMillisecond);

using Gicp = pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>;
using Icp = pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ>;
void BM_Peer_PclGicpPair(benchmark::State& s) {
  pclRegistration<Gicp>(s, realPair(), 0);
}
void BM_Peer_PclIcpPair(benchmark::State& s) {
  pclRegistration<Icp>(s, realPair(), 0);
}
void BM_Peer_PclGicpKittiSized(benchmark::State& s) {
  pclRegistration<Gicp>(s, kittiSizedPair(), 0);
}
void BM_Peer_PclGicpKittiSizedVoxel025(benchmark::State& s) {
  pclRegistration<Gicp>(s, kittiSizedPair(), 0.25);
}
void BM_Peer_PclIcpKittiSized(benchmark::State& s) {
  pclRegistration<Icp>(s, kittiSizedPair(), 0);
}
BENCHMARK(BM_Peer_PclGicpPair)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclIcpPair)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclGicpKittiSized)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclGicpKittiSizedVoxel025)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclIcpKittiSized)->Unit(benchmark::kMillisecond);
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

// Reading and writing a KITTI-sized frame (124,668 points) in each format; PCL's PCD reader and writer side
// by side on the same file when PCL is there.
#include <benchmark/benchmark.h>

#include <malloc.h>
#include <cstdlib>
#include <filesystem>
#include <random>

#include "io/cloud_io.h"

#ifdef SIEVE_WITH_PCL
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#endif

namespace {

namespace fs = std::filesystem;

const sieve::PointCloud& frame() {
  static sieve::PointCloud cloud = [] {
    const char* env = std::getenv("SIEVE_DATA_DIR");
    fs::path kitti = fs::path(env ? env : SIEVE_DEFAULT_DATA_DIR) / "kitti00/000000.bin";
    if (fs::exists(kitti)) return sieve::io::readCloud(kitti.string());
    sieve::PointCloud c;  // without the real frame: the same size, random points
    std::mt19937 rng(1);
    std::uniform_real_distribution<float> u(-50, 50);
    for (int i = 0; i < 124668; ++i) {
      c.points.push_back({u(rng), u(rng), u(rng) * 0.05f});
      c.intensity.push_back(u(rng));
    }
    return c;
  }();
  return cloud;
}

std::string scratch(const std::string& name) {
  return (fs::temp_directory_path() / ("sieve-bench-" + name)).string();
}

void writeFormat(benchmark::State& state, const std::string& name, sieve::io::WriteOptions options) {
  const std::string path = scratch(name);
  sieve::io::writeCloud(frame(), path, options);  // untimed warm-up, as for reads
  for (auto _ : state) sieve::io::writeCloud(frame(), path, options);
  state.SetItemsProcessed(state.iterations() * int64_t(frame().size()));
}

void readFormat(benchmark::State& state, const std::string& name, sieve::io::WriteOptions options) {
  const std::string path = scratch(name);
  sieve::io::writeCloud(frame(), path, options);
  benchmark::DoNotOptimize(sieve::io::readCloud(path));  // untimed warm-up
  for (auto _ : state) benchmark::DoNotOptimize(sieve::io::readCloud(path));
  state.SetItemsProcessed(state.iterations() * int64_t(frame().size()));
}

sieve::io::WriteOptions pcd(const char* encoding) {
  sieve::io::WriteOptions o;
  o.pcdEncoding = encoding;
  return o;
}

void BM_ReadBin(benchmark::State& s) {
  readFormat(s, "frame.bin", {});
}
void BM_ReadPcdBinary(benchmark::State& s) {
  readFormat(s, "frame.pcd", pcd("binary"));
}
void BM_ReadPcdCompressed(benchmark::State& s) {
  readFormat(s, "framec.pcd", pcd("binary_compressed"));
}
void BM_ReadPly(benchmark::State& s) {
  readFormat(s, "frame.ply", {});
}
void BM_ReadLas(benchmark::State& s) {
  readFormat(s, "frame.las", {});
}
void BM_WritePcdBinary(benchmark::State& s) {
  writeFormat(s, "wframe.pcd", pcd("binary"));
}
void BM_WritePcdCompressed(benchmark::State& s) {
  writeFormat(s, "wframec.pcd", pcd("binary_compressed"));
}
void BM_WriteLas(benchmark::State& s) {
  writeFormat(s, "wframe.las", {});
}
BENCHMARK(BM_ReadBin)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPcdBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPcdCompressed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadPly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadLas)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WritePcdBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WritePcdCompressed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_WriteLas)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_PCL
void pclRead(benchmark::State& state, const char* encoding, const std::string& name) {
  const std::string path = scratch(name);
  sieve::io::writeCloud(frame(), path, pcd(encoding));
  {
    pcl::PointCloud<pcl::PointXYZI> warm;
    pcl::io::loadPCDFile(path, warm);
  }
  for (auto _ : state) {
    pcl::PointCloud<pcl::PointXYZI> cloud;
    pcl::io::loadPCDFile(path, cloud);
    benchmark::DoNotOptimize(cloud.size());
  }
  state.SetItemsProcessed(state.iterations() * int64_t(frame().size()));
}
void BM_Peer_PclReadPcdBinary(benchmark::State& s) {
  pclRead(s, "binary", "pframe.pcd");
}
void BM_Peer_PclReadPcdCompressed(benchmark::State& s) {
  pclRead(s, "binary_compressed", "pframec.pcd");
}
void BM_Peer_PclWritePcdCompressed(benchmark::State& state) {
  pcl::PointCloud<pcl::PointXYZI> cloud;
  for (std::size_t i = 0; i < frame().size(); ++i) {
    pcl::PointXYZI p;
    p.x = frame().points[i].x;
    p.y = frame().points[i].y;
    p.z = frame().points[i].z;
    p.intensity = frame().intensity[i];
    cloud.push_back(p);
  }
  const std::string path = scratch("pwframec.pcd");
  for (auto _ : state) pcl::io::savePCDFileBinaryCompressed(path, cloud);
  state.SetItemsProcessed(state.iterations() * int64_t(frame().size()));
}
BENCHMARK(BM_Peer_PclReadPcdBinary)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclReadPcdCompressed)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Peer_PclWritePcdCompressed)->Unit(benchmark::kMillisecond);
#endif

}  // namespace

int main(int argc, char** argv) {
  // As the sieve CLI does (apps/sieve/main.cpp): keep freed buffers instead of faulting them in anew.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// Simulator speed: one frame of each spinning sensor on the urban scene, one thread (issue 3's target is a
// 50-frame HDL-32E sequence in under 10 s on this 2-core machine; bench/run_benchmarks.sh times that too).
#include <benchmark/benchmark.h>

#include "core/config.h"
#include "sim/lidar_sim.h"
#include "sim/ray_caster.h"
#include "sim/scene.h"

namespace {

const sieve::sim::Scene& urban() {
  static sieve::sim::Scene scene = [] {
    sieve::sim::SceneOptions o;
    o.kind = "urban";
    o.duration = 5.0;
    return sieve::sim::generateScene(o);
  }();
  return scene;
}

void simulateFrame(benchmark::State& state, const char* sensorName) {
  const auto& scene = urban();
  sieve::sim::RayCaster caster(scene);
  sieve::sim::SpinningOptions options;
  options.sensor = sieve::loadSensorPreset(sensorName);
  options.columns = sieve::sim::columnsForRate(options.sensor, 10);
  options.order = options.sensor.pointOrder == "kitti" ? "kitti" : "firing";
  std::size_t points = 0;
  int frame = 0;
  for (auto _ : state) {
    auto scan = sieve::sim::simulateSpinningScan(scene, caster, options, frame++ % 40, 1);
    points = scan.cloud.size();
    benchmark::DoNotOptimize(scan.cloud.points.data());
  }
  state.counters["points"] = double(points);
  state.counters["rays/s"] = benchmark::Counter(
      double(options.columns) * options.sensor.rings * state.iterations(), benchmark::Counter::kIsRate);
}

void BM_SimulateHdl32eFrame(benchmark::State& s) {
  simulateFrame(s, "hdl32e");
}
void BM_SimulateHdl64eFrame(benchmark::State& s) {
  simulateFrame(s, "hdl64e");
}
void BM_SimulateVlp16Frame(benchmark::State& s) {
  simulateFrame(s, "vlp16");
}
BENCHMARK(BM_SimulateHdl32eFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimulateHdl64eFrame)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SimulateVlp16Frame)->Unit(benchmark::kMillisecond);

void BM_GenerateUrbanScene(benchmark::State& state) {
  sieve::sim::SceneOptions o;
  o.kind = "urban";
  o.duration = 5.0;
  for (auto _ : state) benchmark::DoNotOptimize(sieve::sim::generateScene(o).primitives.size());
}
BENCHMARK(BM_GenerateUrbanScene)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();

// Classification speed (issue 19's targets): leave-one-out over 40 segments with template ICP (<= 2 s), the
// spin images of one segment (<= 20 ms; BM_Peer_* is PCL's SpinImageEstimation on the same points and normal
// radius), and a map's segments against the shipped library (<= 1 s for a 50-scan map).
// The segments: the segment set or map folder in $SIEVE_BENCH_SEGMENTS (bench/classify_speed.sh maps a
// 50-scan simulated drive with its truth and runs this on it).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "core/angles.h"
#include "classify/classifier.h"
#include "classify/segment_classification.h"

#ifdef SIEVE_WITH_PCL
#include <pcl/features/normal_3d.h>
#include <pcl/features/spin_image.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#endif

namespace {

using namespace sieve;

const std::vector<ClassObject>& mapSegments() {
  static const std::vector<ClassObject> set = [] {
    const char* dir = std::getenv("SIEVE_BENCH_SEGMENTS");
    if (!dir) throw std::runtime_error("set SIEVE_BENCH_SEGMENTS to a map folder (bench/classify_speed.sh)");
    const LabelledSetPath where = resolveLabelledSet(dir);
    return loadSegmentSet(where.dir, ClassifyParams{}, true, where.labels);
  }();
  return set;
}

// 40 labelled segments spread over the set's size order, as [B]'s 38.
std::vector<ClassObject> fortySegments() {
  std::vector<ClassObject> labelled;
  for (const auto& o : mapSegments())
    if (!o.label.empty()) labelled.push_back(o);
  std::stable_sort(labelled.begin(), labelled.end(), [](const ClassObject& a, const ClassObject& b) {
    return a.cloud.points.size() < b.cloud.points.size();
  });
  std::vector<ClassObject> out;
  for (std::size_t k = 0; k < 40 && k < labelled.size(); ++k)
    out.push_back(labelled[k * (labelled.size() - 1) / 39]);
  return out;
}

// The set's segment of median size.
const ClassObject& medianSegment() {
  static const ClassObject median = [] {
    std::vector<ClassObject> all = mapSegments();
    std::sort(all.begin(), all.end(), [](const ClassObject& a, const ClassObject& b) {
      return a.cloud.points.size() < b.cloud.points.size();
    });
    return all[all.size() / 2];
  }();
  return median;
}

void BM_LeaveOneOutTemplateIcp40Segments(benchmark::State& state) {
  const auto set = fortySegments();
  ClassifyParams params;
  params.threads = int(state.range(0));
  double accuracy = 0;
  for (auto _ : state) accuracy = leaveOneOut(set, ClassifyMethod::TemplateIcp, params).accuracy;
  state.counters["segments"] = double(set.size());
  state.counters["accuracy"] = accuracy;
}
BENCHMARK(BM_LeaveOneOutTemplateIcp40Segments)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SpinImagesOneSegment(benchmark::State& state) {
  const ClassObject& o = medianSegment();
  const SpinImageParams params;
  std::size_t images = 0;
  for (auto _ : state) images = computeSpinImages(o.cloud, params).count();
  state.counters["points"] = double(o.cloud.points.size());
  state.counters["images"] = double(images);
}
BENCHMARK(BM_SpinImagesOneSegment)->Unit(benchmark::kMillisecond);

#ifdef SIEVE_WITH_PCL
// PCL's spin images of the same segment: normals over the same radius, an image at every point (PCL has no
// voxel vertices), the same width, bin size and support angle.
void BM_Peer_PclSpinImageEstimation(benchmark::State& state) {
  const ClassObject& o = medianSegment();
  const SpinImageParams params;
  pcl::PointCloud<pcl::PointXYZ>::Ptr cloud(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : o.cloud.points) cloud->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  std::size_t images = 0;
  for (auto _ : state) {
    pcl::search::KdTree<pcl::PointXYZ>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZ>);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> normals;
    pcl::PointCloud<pcl::Normal>::Ptr normalCloud(new pcl::PointCloud<pcl::Normal>);
    normals.setInputCloud(cloud);
    normals.setSearchMethod(tree);
    normals.setRadiusSearch(params.normalRadius);
    normals.compute(*normalCloud);
    pcl::SpinImageEstimation<pcl::PointXYZ, pcl::Normal, pcl::Histogram<153>> spin(
        unsigned(params.imageWidth), std::cos(params.supportAngleDeg * kPi / 180.0), 1);
    spin.setInputCloud(cloud);
    spin.setInputNormals(normalCloud);
    spin.setSearchMethod(tree);
    spin.setRadiusSearch(params.voxel * params.imageWidth);
    pcl::PointCloud<pcl::Histogram<153>> out;
    spin.compute(out);
    images = out.size();
  }
  state.counters["points"] = double(cloud->size());
  state.counters["images"] = double(images);
}
BENCHMARK(BM_Peer_PclSpinImageEstimation)->Unit(benchmark::kMillisecond);
#endif

void BM_ClassifyMapSegmentsAgainstShippedTemplates(benchmark::State& state) {
  ClassifyParams params;
  params.threads = int(state.range(0));
  static const std::vector<ClassObject> templates =
      loadTemplates(defaultTemplateDir(), ClassifyParams{}, false);
  const auto& set = mapSegments();
  std::size_t known = 0;
  for (auto _ : state) {
    const auto predictions = classifyObjects(set, templates, ClassifyMethod::TemplateIcp, params);
    known = std::size_t(std::count_if(predictions.begin(), predictions.end(),
                                      [](const Prediction& p) { return p.predicted != "unknown"; }));
  }
  state.counters["segments"] = double(set.size());
  state.counters["templates"] = double(templates.size());
  state.counters["classified"] = double(known);
}
BENCHMARK(BM_ClassifyMapSegmentsAgainstShippedTemplates)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();

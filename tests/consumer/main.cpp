// A program outside the Sieve tree that uses the installed library: writes and reads back a cloud, and takes
// a preset's tuned segmentation through the configuration call, as `sieve segment --sensor als` does.
#include <sieve/ground/scan_segmenter.h>
#include <sieve/io/cloud_io.h>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  sieve::PointCloud cloud;
  cloud.points = {{1, 2, 3}, {4, 5, 6}};
  cloud.classification = {2, 64};
  sieve::io::writeCloud(cloud, argv[1]);
  sieve::PointCloud back = sieve::io::readCloud(argv[1]);
  const sieve::SensorModel als = sieve::loadSensorPreset("als");
  const sieve::ScanSegmentationParams params = sieve::scanSegmentationParamsFor(&als);
  std::printf("%zu points, class %d; als preset: %g m voxels, %g m densification cells\n", back.size(),
              int(back.classification[1]), params.columns.resolution, params.columns.densify.seedCell);
  return back.size() == 2 && back.classification[1] == 64 && params.columns.resolution == 0.5 &&
                 params.columns.densify.seedCell == 8
             ? 0
             : 1;
}

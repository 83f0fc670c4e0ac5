// A program outside the Sieve tree that uses the installed library: writes and reads back a cloud.
#include <sieve/io/cloud_io.h>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc < 2) return 2;
  sieve::PointCloud cloud;
  cloud.points = {{1, 2, 3}, {4, 5, 6}};
  cloud.classification = {2, 64};
  sieve::io::writeCloud(cloud, argv[1]);
  sieve::PointCloud back = sieve::io::readCloud(argv[1]);
  std::printf("%zu points, class %d\n", back.size(), int(back.classification[1]));
  return back.size() == 2 && back.classification[1] == 64 ? 0 : 1;
}

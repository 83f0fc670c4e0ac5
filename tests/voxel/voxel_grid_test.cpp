// The voxel grid against a plain reference: a map from each point's floor(p / res) key to its points, on a
// compact cloud (the sort's entries pack key and run into one word) and on one spanning the whole key range
// at 1 mm (key and run apart).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <tuple>

#include "voxel/voxel_grid.h"

namespace sieve {
namespace {

void expectMatchesReference(const PointCloud& cloud, double resolution) {
  VoxelGrid grid;
  grid.build(cloud, resolution);
  struct Expected {
    std::uint32_t count = 0;
    double sumZ = 0;
    std::vector<std::size_t> points;
  };
  std::map<std::tuple<std::int64_t, std::int64_t, std::int64_t>, Expected> reference;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Point3f& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    auto& e = reference[{std::int64_t(std::floor(double(p.x) / resolution)),
                         std::int64_t(std::floor(double(p.y) / resolution)),
                         std::int64_t(std::floor(double(p.z) / resolution))}];
    ++e.count;
    e.sumZ += p.z;
    e.points.push_back(i);
  }
  ASSERT_EQ(grid.voxels().size(), reference.size());
  std::size_t v = 0;
  for (const auto& [key, expected] : reference) {  // the map's order is the grid's: (x, y, z)
    const Voxel& voxel = grid.voxels()[v];
    EXPECT_EQ(voxel.key.x, std::get<0>(key));
    EXPECT_EQ(voxel.key.y, std::get<1>(key));
    EXPECT_EQ(voxel.key.z, std::get<2>(key));
    EXPECT_EQ(voxel.count, expected.count);
    EXPECT_NEAR(voxel.meanZ, expected.sumZ / expected.count,
                1e-3 * resolution + 1e-6 * std::abs(voxel.meanZ));
    for (const std::size_t i : expected.points) EXPECT_EQ(grid.voxelOfPoint()[i], std::int32_t(v));
    ++v;
  }
}

// Points in clusters (runs of several points in one voxel, and voxels visited by several runs), with
// invalid points between them.
PointCloud clusteredCloud(double spread, double jitter, unsigned seed) {
  std::mt19937 random(seed);
  std::uniform_real_distribution<double> centre(-spread, spread), offset(-jitter, jitter);
  PointCloud cloud;
  for (int cluster = 0; cluster < 400; ++cluster) {
    const double cx = centre(random), cy = centre(random), cz = centre(random);
    for (int k = 0; k < 6; ++k)
      cloud.points.push_back(
          {float(cx + offset(random)), float(cy + offset(random)), float(cz + offset(random))});
    if (cluster % 7 == 0) cloud.points.push_back({NAN, 0, 0});
    if (cluster % 11 == 0) cloud.points.push_back({0, 0, 0});  // padding
  }
  // Revisit the first clusters' voxels in later runs.
  for (std::size_t i = 0; i < 300; i += 3) cloud.points.push_back(cloud.points[i]);
  return cloud;
}

TEST(VoxelGrid, MatchesReferenceOnACompactCloud) {
  expectMatchesReference(clusteredCloud(30.0, 0.3, 5), 0.2);
}

TEST(VoxelGrid, MatchesReferenceAcrossTheWholeKeyRange) {
  // +-1000 m at 1 mm: 21 bits of key on every axis, so key and run no longer share one word.
  PointCloud cloud = clusteredCloud(1000.0, 0.002, 6);
  cloud.points.push_back({-1048.0f, -1048.0f, -1048.0f});
  cloud.points.push_back({1048.0f, 1048.0f, 1048.0f});
  expectMatchesReference(cloud, 0.001);
}

}  // namespace
}  // namespace sieve

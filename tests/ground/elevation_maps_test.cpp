// [B] Table 1's baselines and its RMSE on hand-made cases and a simulated station.
#include <gtest/gtest.h>

#include <cmath>

#include "core/errors.h"
#include "ground/elevation_maps.h"

namespace sieve {
namespace {

TEST(ElevationMaps, RmseOfEachModelByHand) {
  // One 1 m cell holding z = 0 and z = 2 at voxel-cell centres (x, y = 0.5): mean 1, min 0.
  PointCloud cloud;
  cloud.points = {{0.5f, 0.5f, 0.5f}, {0.5f, 0.5f, 2.5f}};
  const TerrainRmse r = terrainRmse(cloud, 1.0);
  EXPECT_EQ(r.points, 2u);
  EXPECT_NEAR(r.meanMap, 1.0, 1e-9);               // both 1 m from the mean
  EXPECT_NEAR(r.minMaxMap, std::sqrt(2.0), 1e-9);  // 0 and 2 m above the minimum
  EXPECT_NEAR(r.voxelModel, 0.0, 1e-9);            // both at their voxel centres
  cloud.points = {{0.0f, 0.0f, 0.0f}};
  cloud.points[0] = {0.25f, 0.25f, 0.25f};
  EXPECT_NEAR(terrainRmse(cloud, 1.0).voxelModel, std::sqrt(3 * 0.0625), 1e-7);
  EXPECT_THROW(terrainRmse(cloud, 0.0), UsageError);
}

TEST(ElevationMaps, GroundByMeanAndMinMaxMaps) {
  // A flat floor with a 1 m box on part of it.
  PointCloud cloud;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j) {
      const float x = 0.05f + 0.1f * i, y = 0.05f + 0.1f * j;
      cloud.points.push_back({x, y, 0.0f});
      if (i >= 20 && j >= 20) cloud.points.push_back({x, y, 1.0f});
    }
  ElevationMapParams params;
  params.resolution = 0.5;
  std::vector<std::uint8_t> mean, minmax;
  groundByElevationMap(cloud, ElevationMapKind::Mean, params, mean);
  groundByElevationMap(cloud, ElevationMapKind::MinMax, params, minmax);
  for (std::size_t k = 0; k < cloud.size(); ++k) {
    const auto& p = cloud.points[k];
    const bool underBox = p.x > 2.0f && p.y > 2.0f;
    // Open floor is ground in both; the box top never is; the floor under the box is lost by both maps
    // (their cells are occupied), which the voxel-column method keeps (ColumnGround tests).
    if (!underBox) {
      EXPECT_EQ(mean[k], 2) << k;
      EXPECT_EQ(minmax[k], 2) << k;
    } else {
      EXPECT_NE(mean[k], 2) << k;
      EXPECT_NE(minmax[k], 2) << k;
    }
  }
}

}  // namespace
}  // namespace sieve

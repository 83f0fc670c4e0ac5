// The 2.5D baselines of [B] Table 1: the mean elevation map ([17]) and the min-max elevation map ([19]), as
// ground classifiers, and the RMSE of Table 1 for them and for the voxel model.
#pragma once

#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve {

enum class ElevationMapKind { Mean, MinMax };

struct ElevationMapParams {
  double resolution = 0.2;  // m, res: cell edge
  double minMaxThreshold =
      0.3;                   // m, minmax-threshold: a cell whose max - min height exceeds this is occupied
  double sdThreshold = 0.1;  // m, sd-threshold: a mean-map cell is flat below this height std dev
  double groundBand = 0.15;  // m, ground-band: ground points lie within this of the cell's surface
};

// classification: 2 ground, 1 not, 7 invalid. Mean map: points of flat cells within ground-band of the cell
// mean. Min-max map: points of unoccupied cells within ground-band of the cell minimum.
void groundByElevationMap(const PointCloud& cloud, ElevationMapKind kind, const ElevationMapParams& params,
                          std::vector<std::uint8_t>& classification);

// [B] Table 1's accuracy: for surface models the RMSE of (measured height - the model's surface height in the
// return's cell), for the voxel model the RMSE of the distance from each return to its voxel's centre.
struct TerrainRmse {
  double meanMap = 0, minMaxMap = 0, voxelModel = 0;  // m
  std::size_t points = 0;
};
TerrainRmse terrainRmse(const PointCloud& cloud, double resolution);

}  // namespace sieve

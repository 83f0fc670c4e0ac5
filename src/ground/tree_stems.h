// The tree separation's stage over the voxel grid (tree_separation.h), called by the voxel-column
// segmentation between its voxel links and the numbering of its segments. Internal: not installed.
#pragma once

#include <cstdint>
#include <vector>

#include "../voxel/voxel_grid.h"
#include "tree_separation.h"

namespace sieve {

// voxels: sorted by key (VoxelGrid); objectPoints: per voxel its object points (0 = not an object voxel);
// heightAboveGround: per voxel, m, its centre above the ground under it (NaN: unknown); linkRadius: the
// voxel adjacency of the segments (voxels on each axis); parent: the segments' union-find over voxels,
// rewritten so that each split segment's voxels point at one root per stem (the lowest voxel index of the
// stem's share, as unions keep it). Voxels of a split segment that no stem reaches through adjacent voxels
// (joined by scan links only) form one more segment.
TreeSeparationStats separateTreesAtStems(const std::vector<Voxel>& voxels,
                                         const std::vector<std::uint32_t>& objectPoints,
                                         const std::vector<float>& heightAboveGround, double resolution,
                                         int linkRadius, const TreeSeparationParams& params,
                                         std::vector<std::uint32_t>& parent);

}  // namespace sieve

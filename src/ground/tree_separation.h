// Trees told apart where their crowns touch (docs/ground.md, "Separating trees"): in a forest the crowns of
// neighbours join every tree of a plot into one voxel segment. Stems are found in a slice above the ground
// and each voxel of a segment holding several stems goes to the stem nearest along the segment itself
// (shortest paths through its voxels: the comparative shortest-path idea of Tao et al., "Segmenting tree
// crowns from terrestrial and mobile LiDAR data by exploring ecological theories", ISPRS J. 2015; Burt et
// al. 2019, treeseg, also grows trees from their stems).
#pragma once

#include <cstddef>
#include "../core/parameters.h"

namespace sieve {

struct TreeSeparationParams {
  bool separate = false;      // separate-trees: split segments holding several stems (terrestrial plots)
  double sliceLow = 1.0;      // m, stem-slice-low: bottom of the stem slice above the ground
  double sliceHigh = 2.0;     // m, stem-slice-high: its top (breast height, 1.3 m, lies between)
  double stemMaxWidth = 1.0;  // m, stem-max-width: widest a stem's slice may be on x and on y
  int stemMinPoints = 10;     // stem-min-points: fewest points of a stem's slice
  // m, crown-min-width: a stem splits its segment only when its share above the slice (1 m up and more) is
  // this wide across its narrower horizontal axis (twice the standard deviation), as a crown is: a pole's
  // wire or a rope between posts is not
  double crownMinWidth = 0.6;
  // m, crown-reach (0 = off): a segment with no stem floating wholly above the slice (a piece of crown voxel
  // adjacency left apart) joins the tree of the crowned stem nearest to it within this, centroid to stem
  double crownReach = 2.0;
};

// Adds the tree separation's parameters to `list` (its prefix and heading), one per field above.
void listTreeSeparationParameters(ParameterList& list, TreeSeparationParams& params);

struct TreeSeparationStats {
  std::size_t stems = 0;              // stems with crowns in the segments split
  std::size_t segmentsSplit = 0;      // segments split at their stems
  std::size_t unreachedVoxels = 0;    // voxels of split segments no stem reaches by voxel adjacency
  std::size_t fragmentsAttached = 0;  // pieces of crown joined to their tree
};

}  // namespace sieve

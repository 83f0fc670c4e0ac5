// The range-image ground's per-frame buffers (internal, not installed): what RangeGroundSegmenter's stages
// share within a frame and keep across frames, so a stream of frames allocates nothing once they are large
// enough (tests/ground/frame_allocation_test.cpp).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "../core/plane_fit.h"
#include "../range/range_image.h"
#include "line_runs.h"
#include "range_ground.h"

namespace sieve {

struct RangeGroundSegmenter::Workspace {
  RangeImage image;
  std::vector<std::uint8_t> usable, ground;
  std::vector<float> horizontal;
  std::vector<std::uint8_t> flat, segmentBits;  // stage 1: flat per point, and its segments' bits
  std::vector<std::int32_t> segmentEnd, candidates;
  std::vector<std::int32_t> chain, chainIndex;  // stage 1's ring chains
  std::vector<float> chainX, chainY, chainZ;
  std::vector<std::uint8_t> chainLinkedToNext, chainSteep;
  std::vector<std::int32_t> chainEnd;
  std::vector<std::uint8_t> runVisited;
  std::vector<std::int32_t> stack;
  std::vector<std::pair<int, int>> seedRuns;  // stage 2: flat runs of the seed ring (start, length)
  std::vector<PlaneSums> sectorSums;          // stage 2's plane seeds, per sector
  std::vector<double> sectorPlanes;           // per sector a, b, c of z = a + b x + c y, and 1 when fitted
  std::vector<std::uint8_t> onPlane;          // per column of the ring being seeded: flat and on a plane
  // Stage 3's worklists (kept across frames).
  std::vector<std::int32_t> joined, removed, nearMisses, changed;
  std::vector<std::uint32_t> candidateStamp;
  // Other per-frame buffers, kept so a stream of frames allocates nothing once they are large enough.
  std::vector<double> breakFactor;
  NeighbourAngles angles;  // the segments' beam angles
  std::vector<std::int32_t> run;
  std::vector<std::int32_t> bankChain;  // a column's returns between two ground returns
  std::vector<std::uint32_t> segmentSizes, segmentIdOfRoot, segmentRenumber, segmentParent;
  RingRuns segmentRuns;  // the points' runs along their rings, for the set-back test
  std::vector<std::uint8_t> segmentObject;
  // Window sums of ground heights: per ring a Fenwick tree over the columns (z sum and count), built from
  // ground when first needed after region growing; wherever ground changes afterwards,
  // syncGroundSums brings the trees up to date (inSums: what the trees hold per point).
  bool groundSumsBuilt = false;
  std::vector<double> fenwickSum, ringSum;
  std::vector<std::int32_t> fenwickCount, ringCount;
  std::vector<std::uint8_t> inSums;
};

}  // namespace sieve

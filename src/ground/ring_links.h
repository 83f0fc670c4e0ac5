// Links between a spinning sensor's range-image neighbours for the voxel segments (ours, for `sieve segment`
// on Velodyne frames): a wall 20 m from an HDL-32E is sampled in rings 0.5 m apart, farther than voxel
// adjacency ([B] Algorithm 2) reaches, so each ring is its own segment. Two returns that are neighbours on
// the range image graph (design.md §2: along a ring, or on the rings below and above) join when they are
// within ring-link-distance of each other and pass depth_clustering's angle criterion (depth_clustering.h),
// the test the range-image segments use.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "../core/config.h"
#include "../core/point_cloud.h"
#include "../range/range_image.h"

namespace sieve {

struct RingLinkParams {
  double distance = 0;     // m, ring-link-distance: farthest link (0: no links)
  double angleDeg = 10;    // deg, ring-link-angle: depth_clustering's theta
  RangeImageParams image;  // the graph's edge limits (the ground stage's max-edge-* options)
};

// Buffers reused from frame to frame.
struct RingLinkScratch {
  std::vector<std::uint8_t> usable;
  RangeImage image;
  NeighbourAngles angles;
};

// Appends (point, point) for every graph edge that joins; `organisation` is the scan's rings (organiseScan).
void findRingLinks(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links);

}  // namespace sieve

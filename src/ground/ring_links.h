// Links between a spinning sensor's range-image neighbours for the voxel segments (ours, for `sieve segment`
// on Velodyne frames): a wall 20 m from an HDL-32E is sampled in rings 0.5 m apart, farther than voxel
// adjacency ([B] Algorithm 2) reaches, so each ring is its own segment. Two returns that are neighbours on
// the range image graph (docs/ground.md "Stages", graph: along a ring, or on the rings below and above) join
// when they are within ring-link-distance of each other and pass depth_clustering's angle criterion
// (depth_clustering.h), the test the range-image segments use, or, along a ring, lie on an evenly spaced line
// with the returns beside them (a surface seen at a grazing angle). Across sparse rings the distance limit
// grows to the gap the two beams leave on a vertical surface at that range (ring-link-beam-gap-factor).
// Shadow links (shadow-link-distance) join the two sides of a surface that an object in front of it cuts on a
// ring: a tree trunk 8 m away splits a wall 13 m away in two.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "../core/config.h"
#include "../core/parameters.h"
#include "../core/point_cloud.h"
#include "../range/range_image.h"
#include "line_runs.h"

namespace sieve {

struct RingLinkParams {
  double distance = 0;   // m, ring-link-distance: farthest link (0: no links)
  double angleDeg = 10;  // deg, ring-link-angle: depth_clustering's theta
  // m, ring-link-collinear-tolerance: ring neighbours that fail the angle test still join when they and the
  // return beside either of them make three evenly spaced returns on one line within this (0: off), a surface
  // seen at a grazing angle
  double collinearTolerance = 0.03;
  double spacingRatio = 1.5;  // ring-link-spacing-ratio: most uneven spacing of such a line
  // m, shadow-link-distance: farthest link across an object's shadow on a ring (0: none); the returns
  // between the two ends must all be nearer the sensor than both, and the ends pass the angle test across
  // the shadow's width
  double shadowDistance = 0;
  // ring-link-beam-gap-factor: across the rings a link may also reach this times the gap between the two
  // beams on a vertical surface at the pair's range (0: off)
  double beamGapFactor = 1.5;
  // m, ring-link-setback: ring neighbours across the rings that fail the angle test still join when the upper
  // one lies at most this much farther and its run along its ring lies within the lower one's, their ends
  // agreeing (line_runs.h: a car's cabin set back above its rear face; 0: off)
  double setback = 2.0;
  RangeImageParams image;  // the graph's edge limits (the ground stage's max-edge-* options)
};

// The ring links' parameters (core/parameters.h), one per field above.
ParameterList ringLinkParameters(RingLinkParams& params);

// Buffers reused from frame to frame.
struct RingLinkScratch {
  std::vector<std::uint8_t> usable;
  RangeImage image;
  NeighbourAngles angles;
  RingRuns runs;                 // the set-back test's ring runs (line_runs.h)
  std::vector<float> beamSlope;  // tan of each ring's beam elevation
};

// Appends (point, point) for every graph edge that joins; `organisation` is the scan's rings (organiseScan).
void findRingLinks(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links);
// The same on a range image already built from the scan (the range ground's, with params.image's limits);
// scratch.image is not used.
void findRingLinks(const PointCloud& cloud, const RangeImage& image, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links);

}  // namespace sieve

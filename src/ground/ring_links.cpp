#include "ring_links.h"

#include <algorithm>
#include <cmath>

#include "depth_clustering.h"
#include "line_runs.h"

#include "../core/angles.h"

namespace sieve {

namespace {

// Horizontal distance of c from the line through a and b (a != b).
float offLine(const Point3f* points, std::int32_t a, std::int32_t b, std::int32_t c) {
  const float ux = points[b].x - points[a].x, uy = points[b].y - points[a].y;
  const float vx = points[c].x - points[a].x, vy = points[c].y - points[a].y;
  return std::abs(ux * vy - uy * vx) / std::sqrt(ux * ux + uy * uy);
}

// Whether the two sides are the faces of a corner behind the object in front: their lines (before -> p and
// after
// -> q, horizontally) meet at X on from both ends, and neither leg p-X, q-X is longer than the gap p-q (plus
// 0.1 m of noise), as at a corner of 90 deg or more (the law of cosines). On the HDL-32E sample a tree trunk
// in front of a building's corner cut its two facades apart in every frame.
bool meetAtHiddenCorner(const Point3f* points, std::int32_t before, std::int32_t p, std::int32_t after,
                        std::int32_t q) {
  const float ux = points[p].x - points[before].x, uy = points[p].y - points[before].y;
  const float vx = points[q].x - points[after].x, vy = points[q].y - points[after].y;
  const float cross = ux * vy - uy * vx;
  const float lengthU = std::sqrt(ux * ux + uy * uy), lengthV = std::sqrt(vx * vx + vy * vy);
  if (std::abs(cross) < 0.5f * lengthU * lengthV) return false;  // within 30 deg of parallel: no corner
  // X = p + s u = q + t v.
  const float wx = points[q].x - points[p].x, wy = points[q].y - points[p].y;
  const float s = (wx * vy - wy * vx) / cross, t = (wx * uy - wy * ux) / cross;
  const float longestLeg = std::sqrt(wx * wx + wy * wy) + 0.1f;
  return s > 0 && t > 0 && s * lengthU <= longestLeg && t * lengthV <= longestLeg;
}

// Shadow links along each ring (ours): from a return p rightwards over empty cells and returns in front of p
// (nearer the sensor by kOccluderMargin: the object in front), to a return q such that everything between
// lies in front of both p and q by that margin. When the two lie within shadowDistance and depth_clustering's
// angle test passes over the columns between them, and the surface on each side continues as a line to the
// other end (or the two sides' lines meet at a corner in the shadow), they are one surface behind the object
// (the far side of a wall seen at an angle may be nearer than p, hence the test against both ends). A return
// not in front of p ends the walk: a gap between two objects shows what lies behind them. Measured on
// simulated urban frames and the samples (docs/ground.md).
void findShadowLinks(const PointCloud& cloud, const RangeImage& image, const RingLinkParams& params,
                     double tanTheta, std::vector<std::pair<std::uint32_t, std::uint32_t>>& links) {
  constexpr float kOccluderMargin = 0.5f;  // m: an object must stand this far in front of the surface
  const int columns = image.columns;
  if (columns <= 1 || image.azimuthStep <= 0) return;
  const float distance2 = float(params.shadowDistance * params.shadowDistance);
  const Point3f* points = cloud.points.data();
  for (int ring = 0; ring < image.rings; ++ring) {
    const std::int32_t* row = &image.cellPoint[std::size_t(ring) * std::size_t(columns)];
    // From the return at `column` outwards (step -1 or 1) along the ring, the first return at least 0.5 m
    // away horizontally within kColumns, reached without a depth step between consecutive returns (0.3 m
    // plus 5 % of the range: a wall seen at an angle 30 m away steps farther than 0.3 m per column): the
    // surface on that side. -1 when none.
    auto surfaceBeyond = [&](int column, int step) -> std::int32_t {
      constexpr int kColumns = 16;
      constexpr float kSpan2 = 0.5f * 0.5f;  // m^2
      const std::int32_t start = row[column];
      float previous = image.range[std::size_t(start)];
      const float depthStep = 0.3f + 0.05f * previous;
      for (int k = 1, c = column; k <= kColumns; ++k) {
        c = image.wrapColumn(c + step);
        const std::int32_t r = row[c];
        if (r < 0) continue;
        if (std::abs(image.range[std::size_t(r)] - previous) > depthStep) return -1;
        previous = image.range[std::size_t(r)];
        const float dx = points[r].x - points[start].x, dy = points[r].y - points[start].y;
        if (dx * dx + dy * dy >= kSpan2) return r;
      }
      return -1;
    };
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = row[c];
      if (p < 0) continue;
      const float rangeP = image.range[std::size_t(p)];
      // The widest shadow within reach at this range (the columns a chord of shadowDistance spans).
      const int reach = std::min(columns / 4, int(params.shadowDistance / (rangeP * image.azimuthStep)) + 1);
      float occluderFar = 0;  // the farthest return of the object in between
      bool occluded = false;
      for (int k = 1; k <= reach; ++k) {
        const std::int32_t q = row[image.wrapColumn(c + k)];
        if (q < 0) continue;
        const float rangeQ = image.range[std::size_t(q)];
        // q is the far end when everything between lies in front of both ends.
        if (occluded && occluderFar < std::min(rangeP, rangeQ) - kOccluderMargin) {
          const Point3f &a = cloud.points[std::size_t(p)], &b = cloud.points[std::size_t(q)];
          const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
          const double alpha = k * image.azimuthStep;
          if (dx * dx + dy * dy + dz * dz < distance2 &&
              depthClusteringJoins(rangeP, rangeQ, std::sin(alpha), std::cos(alpha), tanTheta)) {
            // The surface on each side, extended as a line across the shadow, meets the other end (within
            // 0.1 m plus 30 % of the gap): a tree crown and the wall behind it, or two trees, do not.
            const std::int32_t before = surfaceBeyond(c, -1),
                               after = surfaceBeyond(image.wrapColumn(c + k), 1);
            const float tolerance = 0.1f + 0.3f * std::sqrt(dx * dx + dy * dy);
            if (before >= 0 && after >= 0 &&
                ((offLine(points, before, p, q) <= tolerance && offLine(points, after, q, p) <= tolerance) ||
                 meetAtHiddenCorner(points, before, p, after, q)))
              links.emplace_back(std::uint32_t(p), std::uint32_t(q));
            break;
          }
        }
        if (rangeQ >= rangeP - kOccluderMargin) break;  // not in front of p: the walk ends
        occluded = true;
        occluderFar = std::max(occluderFar, rangeQ);
      }
    }
  }
}

}  // namespace

void findRingLinks(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links) {
  if ((params.distance <= 0 && params.shadowDistance <= 0) || organisation.rings <= 0) return;
  markUsablePoints(cloud, sensor, scratch.usable);
  buildRangeImage(cloud, organisation, scratch.usable, sensor, params.image, scratch.image);
  findRingLinks(cloud, scratch.image, sensor, params, scratch, links);
}

void findRingLinks(const PointCloud& cloud, const RangeImage& image, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links) {
  if (params.distance <= 0 && params.shadowDistance <= 0) return;
  NeighbourAngles& angles = scratch.angles;
  angles.compute(image, sensor, params.image.maxColumnGap);
  const double tanTheta = std::tan(params.angleDeg * kPi / 180.0);
  const float distance2 = float(params.distance * params.distance);
  const std::size_t n = cloud.size();
  // Ring neighbours on a surface seen at a grazing angle join too (ring-link-collinear-tolerance and
  // ring-link-spacing-ratio; depth_clustering.h), on a line with the return beside either of them: urban seed
  // 35 cars VLP-32C 0.83 -> 0.87, HDL-64E 0.85 -> 0.91 against both sides (docs/ground.md).
  OneSurfaceTests tests;  // line_runs.h
  tests.tanTheta = tanTheta;
  tests.collinear2 = float(params.collinearTolerance * params.collinearTolerance);
  tests.spacingRatio = float(params.spacingRatio);
  tests.eitherSide = true;
  tests.setback = float(params.setback);
  // Across the rings a link may also reach beamGapFactor times the gap between the two beams on a vertical
  // surface at the pair's range: h |tan(theta') - tan(theta)|.
  const bool beamGaps = params.beamGapFactor > 0 && int(sensor.elevationDeg.size()) == image.rings;
  std::vector<float>& beamSlope = scratch.beamSlope;  // tan of each ring's beam elevation
  beamSlope.clear();
  if (beamGaps)
    for (const double degrees : sensor.elevationDeg)
      beamSlope.push_back(float(std::tan(degrees * kPi / 180.0)));
  const float beamGapFactor = float(params.beamGapFactor);
  // A surface set back above another (ring-link-setback; line_runs.h): a car's cabin above its rear face.
  if (tests.setback > 0) scratch.runs.reset(image, angles, tanTheta);
  for (std::size_t i = 0; i < n && params.distance > 0; ++i) {
    const std::int32_t p = std::int32_t(i);
    if (!image.holds(p)) continue;
    // Left edges are the right edges reversed (buildRangeImage sets the two together): right, down, up.
    for (int d = kRight; d < 4; ++d) {
      const std::int32_t q = image.neighbourOf(p, Direction(d));
      if (q < 0) continue;
      const Point3f &a = cloud.points[i], &b = cloud.points[std::size_t(q)];
      const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
      if (dx * dx + dy * dy + dz * dz >= distance2) {
        if (!beamGaps || d == kRight) continue;
        const float h = std::hypot(a.x - float(sensor.extrinsicTranslation[0]),
                                   a.y - float(sensor.extrinsicTranslation[1]));
        const float gap =
            beamGapFactor * h *
            std::abs(beamSlope[image.pointRing[i]] - beamSlope[image.pointRing[std::size_t(q)]]);
        if (dx * dx + dy * dy + dz * dz >= gap * gap) continue;
      }
      if (onOneSurface(cloud, image, angles, scratch.runs, p, q, Direction(d), tests))
        links.emplace_back(std::uint32_t(p), std::uint32_t(q));
    }
  }
  if (params.shadowDistance > 0) findShadowLinks(cloud, image, params, tanTheta, links);
}

}  // namespace sieve

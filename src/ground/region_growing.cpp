// Stage 2 of [A]: region growing from seeds. The ground is seen around the sensor, so the seeds are the
// longest run of consecutive points on the lowest ring with returns whose gradient is below the threshold
// (and, ours, the other long flat runs of that ring at its height: see seed-height-tolerance); the region
// grows over the graph's edges to points below the threshold, with an explicit stack ([A] notes recursion
// overflows on full scans). Then (ours, plane-seed-tolerance and far-seed-slope) the flat runs of the higher
// rings that growth did not reach seed too when they lie on the plane of the grown ground or rise gently from
// the ground below them.
#include <algorithm>
#include <cmath>

#include "../core/plane_fit.h"
#include "range_ground.h"
#include "range_ground_workspace.h"

namespace sieve {

void RangeGroundSegmenter::growRegion(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  w_->ground.assign(n, 0);
  w_->groundSumsBuilt = false;
  const int columns = w_->image.columns;
  // The lowest ring where at least a tenth of the columns hold a flat point (ring 0 may be mostly self-hits).
  int seedRing = -1;
  for (int ring = 0; ring < w_->image.rings && seedRing < 0; ++ring) {
    int flat = 0;
    for (int c = 0; c < columns; ++c) {
      const std::int32_t p = w_->image.cellPoint[std::size_t(ring) * columns + c];
      flat += p >= 0 && w_->flat[std::size_t(p)];
    }
    if (flat * 10 >= columns) seedRing = ring;
  }
  stats_.seeds = 0;
  if (seedRing < 0) return;
  const std::int32_t* row = &w_->image.cellPoint[std::size_t(seedRing) * columns];
  auto flatAt = [&](int c) {
    const std::int32_t p = row[((c % columns) + columns) % columns];
    return p >= 0 && w_->flat[std::size_t(p)];
  };
  // The ring's cyclic runs of flat points (start column, length), one pass; the longest is [A]'s seed run.
  w_->seedRuns.clear();
  for (int c = 0; c < columns; ++c) {
    if (!flatAt(c) || flatAt(c - 1)) continue;  // runs start after a non-flat column
    int length = 0;
    while (length < columns && flatAt(c + length)) ++length;
    w_->seedRuns.emplace_back(c, length);
  }
  if (w_->seedRuns.empty() && flatAt(0)) w_->seedRuns.emplace_back(0, columns);  // the whole ring is flat
  w_->stack.clear();
  if (w_->seedRuns.empty()) return;
  auto seedRun = [&](int start, int length) {
    for (int k = 0; k < length; ++k) {
      const std::int32_t p = row[(start + k) % columns];
      if (w_->ground[std::size_t(p)]) continue;
      w_->ground[std::size_t(p)] = 1;
      w_->stack.push_back(p);
    }
  };
  auto meanHeight = [&](int start, int length) {
    double sum = 0;
    for (int k = 0; k < length; ++k) sum += cloud.points[std::size_t(row[(start + k) % columns])].z;
    return sum / length;
  };
  std::size_t longest = 0;  // the first of equally long runs
  for (std::size_t k = 1; k < w_->seedRuns.size(); ++k)
    if (w_->seedRuns[k].second > w_->seedRuns[longest].second) longest = k;
  seedRun(w_->seedRuns[longest].first, w_->seedRuns[longest].second);
  if (params_.seedHeightTolerance > 0) {
    const double longestHeight = meanHeight(w_->seedRuns[longest].first, w_->seedRuns[longest].second);
    for (std::size_t k = 0; k < w_->seedRuns.size(); ++k) {
      const auto [start, length] = w_->seedRuns[k];
      if (k != longest && length >= params_.seedMinRun &&
          std::abs(meanHeight(start, length) - longestHeight) <= params_.seedHeightTolerance)
        seedRun(start, length);
    }
  }
  stats_.seeds = w_->stack.size();
  stats_.grown = w_->stack.size() + growFromStack();
  if (params_.planeSeedTolerance > 0 || params_.farSeedSlope > 0) seedUnreachedRuns(cloud, seedRing);
}

// Ours: ground the seed ring's growth cannot reach seeds too. Such a run is long (seed-min-run points, all
// flat and not yet ground), and either kind below holds for each of its points. Rings bottom up; growth
// resumes from each run, so a run it reaches is not seeded again.
//
// plane-seed-tolerance: on the ground's plane. A car parked beside the sensor takes the lowest rings on its
// side, and the ground beyond it shows only on higher rings, whose runs there end at the car's edges: no
// edge joins them to the grown ground (a simulated HDL-32E street, seed 35: F1 0.877, the half of the street
// behind the car missed). The point lies within the tolerance of the least-squares plane through the grown
// ground, and stands no more than that above a ground point in the cell below it: a fence top seen above the
// ground in front of it, on a hillside where the plane runs through it, is not ground. The plane is the
// scan's, or that of the point's azimuth sector (plane-seed-sectors of the turn, each fitted to its own
// grown ground): a hillside on one side tilts the scan's plane away from it (rural and park scenes gained up
// to 0.006 F1 with 8 sectors; the sector plane alone lost up to 0.012 where a sector's ground is a small
// patch).
//
// far-seed-slope: rising from the ground below it. Where the terrain rises or falls away, a sparse sensor's
// rings land metres apart, farther than the edge limit: a VLP-16's hillside rings 30-90 m away were missed
// whole (simulated rural, seed 35: 1,000 of 15,000 ground points). The nearest return below the point in its
// column is ground, lies nearer the sensor horizontally, and the slope between them is within this. Nearer
// matters: a 2.5D terrain seen from above puts each higher beam of a column farther out than the one below
// it, so a return nearer than the ground return below it stands in front of the line of sight (a fence
// rail 9 m away above ground hit 19 m away, which the slope alone let in).
namespace {

// The planes of the grown ground, relative to its first point (conditioning): the scan's, and per sector of
// columns its own (sectorPlanes: a, b, c and 1 when fitted, 0 when not), from one pass over the points.
struct GroundPlanes {
  double originX = 0, originY = 0, originZ = 0;
  double plane[3] = {0, 0, 0};
  bool fitted = false;  // the scan's plane
};

GroundPlanes fitGroundPlanes(const PointCloud& cloud, const std::vector<std::uint8_t>& ground,
                             const RangeImage& image, int sectors, std::vector<PlaneSums>& sectorSums,
                             std::vector<double>& sectorPlanes) {
  GroundPlanes g;
  PlaneSums sums;
  sectorSums.assign(std::size_t(sectors), PlaneSums{});
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!ground[i]) continue;
    const Point3f& p = cloud.points[i];
    if (sums.count == 0) {
      g.originX = p.x;
      g.originY = p.y;
      g.originZ = p.z;
    }
    const double x = p.x - g.originX, y = p.y - g.originY, z = p.z - g.originZ;
    sums.add(x, y, z);
    if (sectors > 0 && image.pointCell[i] >= 0)
      sectorSums[std::size_t(int(image.pointColumn[i]) * sectors / image.columns)].add(x, y, z);
  }
  constexpr double kMinPlanePoints = 100;  // fewer grown points fit no plane worth trusting
  g.fitted = sums.count >= kMinPlanePoints && sums.solve(g.plane[0], g.plane[1], g.plane[2]);
  sectorPlanes.resize(std::size_t(sectors) * 4);
  for (int k = 0; k < sectors; ++k) {
    double* sector = &sectorPlanes[std::size_t(k) * 4];
    sector[3] = sectorSums[std::size_t(k)].count >= kMinPlanePoints &&
                sectorSums[std::size_t(k)].solve(sector[0], sector[1], sector[2]);
  }
  return g;
}

}  // namespace

void RangeGroundSegmenter::seedUnreachedRuns(const PointCloud& cloud, int seedRing) {
  const int columns = w_->image.columns;
  const Point3f* points = cloud.points.data();
  const double tolerance = params_.planeSeedTolerance;
  const float farSlope2 = float(params_.farSeedSlope * params_.farSeedSlope);
  const bool farSeeds = params_.farSeedSlope > 0;
  const int sectors = std::max(0, params_.planeSeedSectors);
  GroundPlanes g;
  if (tolerance > 0)
    g = fitGroundPlanes(cloud, w_->ground, w_->image, sectors, w_->sectorSums, w_->sectorPlanes);
  const bool planeSeeds = g.fitted;
  const double originX = g.originX, originY = g.originY, originZ = g.originZ;
  const double* plane = g.plane;
  if (!planeSeeds && !farSeeds) return;
  auto nearPlane = [&](const Point3f& q, const double* coefficients) {
    const double z =
        originZ + coefficients[0] + coefficients[1] * (q.x - originX) + coefficients[2] * (q.y - originY);
    return std::abs(q.z - z) <= tolerance;
  };
  for (int ring = seedRing + 1; ring < w_->image.rings; ++ring) {
    const std::int32_t* row = &w_->image.cellPoint[std::size_t(ring) * std::size_t(columns)];
    const std::int32_t* below = &w_->image.cellPoint[std::size_t(ring - 1) * std::size_t(columns)];
    // What cannot change while this ring is seeded (a flat point, not yet ground, on a plane: ground stays
    // ground), once per column; what growth changes (ground here and below) at each look.
    w_->onPlane.assign(std::size_t(columns), 0);
    for (int c = 0; c < columns && planeSeeds; ++c) {
      const std::int32_t p = row[c];
      const double* sector =
          sectors > 0 ? &w_->sectorPlanes[std::size_t(c * sectors / columns) * 4] : nullptr;
      w_->onPlane[std::size_t(c)] =
          p >= 0 && w_->flat[std::size_t(p)] && !w_->ground[std::size_t(p)] &&
          (nearPlane(points[p], plane) || (sector && sector[3] > 0 && nearPlane(points[p], sector)));
    }
    auto risesFromGroundBelow = [&](int c, std::int32_t p) {
      for (int r = ring - 1; r >= 0; --r) {
        const std::int32_t q = w_->image.cellPoint[std::size_t(r) * std::size_t(columns) + std::size_t(c)];
        if (q < 0) continue;
        if (!w_->ground[std::size_t(q)] || w_->horizontal[std::size_t(p)] <= w_->horizontal[std::size_t(q)])
          return false;
        const float dx = points[p].x - points[q].x, dy = points[p].y - points[q].y,
                    dz = points[p].z - points[q].z;
        return dz * dz <= farSlope2 * (dx * dx + dy * dy);
      }
      return false;
    };
    auto candidate = [&](int c) {
      c = w_->image.wrapColumn(c);
      const std::int32_t p = row[c];
      if (p < 0 || w_->ground[std::size_t(p)] || !w_->flat[std::size_t(p)]) return false;
      if (w_->onPlane[std::size_t(c)]) {
        const std::int32_t under = below[c];
        if (!(under >= 0 && w_->ground[std::size_t(under)] && points[p].z - points[under].z > tolerance))
          return true;
      }
      return farSeeds && risesFromGroundBelow(c, p);
    };
    for (int c = 0; c < columns; ++c) {
      if (!candidate(c) || candidate(c - 1)) continue;  // runs start after a column that is not one
      int length = 0;
      while (length < columns && candidate(c + length)) ++length;
      if (length < params_.seedMinRun) continue;
      for (int k = 0; k < length; ++k) {
        const std::int32_t p = row[w_->image.wrapColumn(c + k)];
        w_->ground[std::size_t(p)] = 1;
        w_->stack.push_back(p);
      }
      stats_.seeds += std::size_t(length);
      stats_.grown += std::size_t(length) + growFromStack();
    }
  }
}

std::size_t RangeGroundSegmenter::growFromStack(std::vector<std::int32_t>* grownPoints) {
  std::size_t grown = 0;
  while (!w_->stack.empty()) {
    const std::int32_t p = w_->stack.back();
    w_->stack.pop_back();
    for (int d = 0; d < 4; ++d) {
      const std::int32_t q = w_->image.neighbourOf(p, Direction(d));
      if (q < 0 || w_->ground[std::size_t(q)] || !w_->flat[std::size_t(q)]) continue;
      w_->ground[std::size_t(q)] = 1;
      w_->stack.push_back(q);
      if (grownPoints) grownPoints->push_back(q);
      ++grown;
    }
  }
  return grown;
}

}  // namespace sieve

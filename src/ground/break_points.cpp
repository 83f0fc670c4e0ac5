// Stage 3 of [A]: adaptive break points (Borges & Aldon) at the boundary of the grown region, both ways
// ([A] Fig. 9). On one ring, projected to the horizontal plane, consecutive points p(n-1), p(n) with range
// r(n-1) and angular step dphi break when |p(n) - p(n-1)| > r(n-1) sin(dphi) / sin(lambda - dphi) + 3
// sigma_r. A non-ground point with no break to a ground neighbour joins the ground (uneven ground growing
// missed); a ground boundary point that breaks from every ground neighbour on its ring leaves it (a small
// obstacle that growing took in). Repeated until nothing changes, at most break-iterations times.
#include <algorithm>
#include <cmath>
#include <limits>

#include "range_ground.h"
#include "range_ground_workspace.h"

#include "../core/angles.h"

namespace sieve {

void RangeGroundSegmenter::applyBreakPoints(const PointCloud& cloud, double sigma) {
  const double lambda = params_.breakLambdaDeg * kPi / 180.0;
  const int columns = w_->image.columns;
  // sin(dphi) / sin(lambda - dphi) for the column gaps an edge can span (ring edges skip at most
  // max-column-gap columns; the runs below look that far too); infinite once dphi reaches lambda.
  const int maxGap = std::max(1, params_.image.maxColumnGap);
  std::vector<double>& factor = w_->breakFactor;
  factor.assign(std::size_t(maxGap) + 1, std::numeric_limits<double>::infinity());
  for (int gap = 1; gap <= maxGap; ++gap) {
    const double dphi = gap * w_->image.azimuthStep;
    if (dphi < lambda) factor[std::size_t(gap)] = std::sin(dphi) / std::sin(lambda - dphi);
  }
  auto breaks = [&](std::int32_t a, std::int32_t b) {
    const Point3f &p = cloud.points[std::size_t(a)], &q = cloud.points[std::size_t(b)];
    const double dx = double(q.x) - p.x, dy = double(q.y) - p.y;
    int columnGap =
        std::abs(int(w_->image.pointColumn[std::size_t(a)]) - int(w_->image.pointColumn[std::size_t(b)]));
    columnGap = std::max(1, std::min(columnGap, columns - columnGap));
    if (columnGap > maxGap) return true;
    const double f = factor[std::size_t(columnGap)];
    if (!std::isfinite(f)) return true;
    const double limit = w_->horizontal[std::size_t(a)] * f + 3.0 * sigma;
    return dx * dx + dy * dy > limit * limit;
  };
  // The height test is against the ground of the whole window, not the one neighbour: along a vertical face a
  // ring is a level line, and neighbour-to-neighbour steps would walk the ground up a car's back.
  auto nearGround = [&](std::int32_t p) {
    double mean;
    return groundMeanAround(w_->image.pointRing[std::size_t(p)], w_->image.pointColumn[std::size_t(p)],
                            mean) &&
           std::abs(cloud.points[std::size_t(p)].z - mean) < params_.breakMaxStep;
  };
  // A point above a near-vertical face: its segment to the ring below (stage 1's walk past gradient-baseline,
  // so a dense sensor's rings a few cm apart, offset along the wall by the width of a column, do not read as
  // a gentle slope) is steeper than break-max-face-slope. A point at the foot of one: its segment to the ring
  // above is steeper than break-max-foot-slope. Where a ring meets a wall it runs along the wall's foot, a
  // level line within break-max-step of the ground in front, and the ring below it is on that ground: only
  // the wall above tells it from the ground. Fixed properties of the point, so the passes below stay exact.
  auto squaredTangent = [](double degrees) {
    const double t = std::tan(degrees * kPi / 180.0);
    return t * t;
  };
  const double faceSlope2 = squaredTangent(params_.breakMaxFaceSlopeDeg),
               footSlope2 = squaredTangent(params_.breakMaxFootSlopeDeg);
  auto steeperThan = [&](std::int32_t p, Direction d, double slope2) {
    const std::int32_t e = w_->segmentEnd[std::size_t(p) * 4 + d];
    if (e < 0) return false;
    const Point3f &a = cloud.points[std::size_t(p)], &b = cloud.points[std::size_t(e)];
    const double dx = double(b.x) - a.x, dy = double(b.y) - a.y, dz = double(b.z) - a.z;
    return dz * dz > slope2 * (dx * dx + dy * dy);
  };
  auto onFace = [&](std::int32_t p) {
    return steeperThan(p, kDown, faceSlope2) || steeperThan(p, kUp, footSlope2);
  };
  // Pass 0 looks at every point; a later pass only at the points whose test can have changed: those next to
  // a point that changed in the pass before (on its ring within max-column-gap, on the rings beside it within
  // a column: a superset of the points that have it as a neighbour), and the points that failed only on the
  // window-height test (the window moves as the ground grows). The result equals testing every point each
  // pass.
  const std::size_t n = cloud.size();
  std::vector<std::int32_t>& joined = w_->joined;
  std::vector<std::int32_t>& removed = w_->removed;
  std::vector<std::int32_t>& nearMisses = w_->nearMisses;
  std::vector<std::int32_t>& changed = w_->changed;
  std::vector<std::int32_t>& candidates = w_->candidates;
  w_->candidateStamp.assign(n, 0);
  nearMisses.clear();
  auto evaluate = [&](std::int32_t i) {
    const std::int32_t left = w_->image.neighbourOf(i, kLeft), right = w_->image.neighbourOf(i, kRight);
    if (!w_->ground[std::size_t(i)]) {
      // Join: no break towards a ground neighbour on the ring, and near the ground of the window.
      bool unbroken = false;
      for (std::int32_t q : {left, right})
        if (q >= 0 && w_->ground[std::size_t(q)] && !breaks(q, i)) {
          unbroken = true;
          break;
        }
      if (!unbroken || onFace(i)) return;
      (nearGround(i) ? joined : nearMisses).push_back(i);
      return;
    }
    // Leave: on the boundary (some neighbour missing or not ground) and broken from every ground ring
    // neighbour.
    bool boundary = false;
    for (int d = 0; d < 4; ++d) {
      const std::int32_t q = w_->image.neighbourOf(i, Direction(d));
      boundary |= q < 0 || !w_->ground[std::size_t(q)];
    }
    if (!boundary) return;
    int groundNeighbours = 0, broken = 0;
    for (std::int32_t q : {left, right}) {
      if (q < 0 || !w_->ground[std::size_t(q)]) continue;
      ++groundNeighbours;
      broken += breaks(q, i);
    }
    if (groundNeighbours > 0 && broken == groundNeighbours) removed.push_back(i);
  };
  const int gap = std::max(1, params_.image.maxColumnGap);
  for (int pass = 0; pass < params_.breakIterations; ++pass) {
    buildGroundSums(cloud);
    joined.clear();
    removed.clear();
    if (pass == 0) {
      for (std::size_t i = 0; i < n; ++i)
        if (w_->image.holds(std::int32_t(i))) evaluate(std::int32_t(i));
    } else {
      const std::uint32_t stamp = std::uint32_t(pass);
      candidates.clear();
      auto consider = [&](std::int32_t p) {
        if (p >= 0 && w_->candidateStamp[std::size_t(p)] != stamp) {
          w_->candidateStamp[std::size_t(p)] = stamp;
          candidates.push_back(p);
        }
      };
      for (std::int32_t p : nearMisses) consider(p);
      for (std::int32_t p : changed) {
        consider(p);
        const int ring = w_->image.pointRing[std::size_t(p)], column = w_->image.pointColumn[std::size_t(p)];
        const std::int32_t* row = &w_->image.cellPoint[std::size_t(ring) * std::size_t(columns)];
        for (int k = 1; k <= gap; ++k) {
          consider(row[w_->image.wrapColumn(column - k)]);
          consider(row[w_->image.wrapColumn(column + k)]);
        }
        for (int r : {ring - 1, ring + 1}) {
          if (r < 0 || r >= w_->image.rings) continue;
          const std::int32_t* other = &w_->image.cellPoint[std::size_t(r) * std::size_t(columns)];
          for (int dc = -1; dc <= 1; ++dc) consider(other[w_->image.wrapColumn(column + dc)]);
        }
      }
      nearMisses.clear();
      for (std::int32_t p : candidates) evaluate(p);
    }
    changed.clear();
    for (std::int32_t p : removed) {
      w_->ground[std::size_t(p)] = 0;
      changed.push_back(p);
    }
    w_->stack.clear();
    for (std::int32_t p : joined) {
      w_->ground[std::size_t(p)] = 1;
      w_->stack.push_back(p);
      changed.push_back(p);
    }
    stats_.joinedByBreakPoints += joined.size() + growFromStack(&changed);
    for (std::int32_t p : changed) syncGroundSums(cloud, p);
    stats_.removedByBreakPoints += removed.size();
    if (joined.empty() && removed.empty()) break;
  }
  // Runs of ground points on a ring that break from the ground on both sides and lie in front of it are a
  // small obstacle seen by a few rings (the back of a car 25 m away reads as a 20 degree slope): they leave.
  // A run that lies behind both neighbours (a dip, a ditch) stays.
  std::vector<std::uint8_t>& visited = w_->runVisited;
  visited.assign(cloud.size(), 0);
  std::vector<std::int32_t>& run = w_->run;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!w_->image.holds(std::int32_t(i)) || !w_->ground[i] || visited[i]) continue;
    auto linkedOnRing = [&](std::int32_t a, std::int32_t b) {
      return b >= 0 && w_->ground[std::size_t(b)] && !breaks(a, b);
    };
    std::int32_t start = std::int32_t(i);
    for (int guard = 0; guard < columns; ++guard) {
      const std::int32_t left = w_->image.neighbourOf(start, kLeft);
      if (!linkedOnRing(start, left) || left == std::int32_t(i) || visited[std::size_t(left)]) break;
      start = left;
    }
    run.assign(1, start);
    visited[std::size_t(start)] = 1;
    for (int guard = 0; guard < columns; ++guard) {
      const std::int32_t right = w_->image.neighbourOf(run.back(), kRight);
      if (!linkedOnRing(run.back(), right) || visited[std::size_t(right)]) break;
      run.push_back(right);
      visited[std::size_t(right)] = 1;
    }
    // The returns beside the run on its ring, whether or not an edge links them (a long jump has none).
    auto besideOnRing = [&](std::int32_t p, int direction) -> std::int32_t {
      const int ring = w_->image.pointRing[std::size_t(p)], column = w_->image.pointColumn[std::size_t(p)];
      for (int k = 1; k <= params_.image.maxColumnGap; ++k) {
        const std::int32_t q = w_->image.cellPoint[std::size_t(ring) * columns +
                                                   std::size_t(w_->image.wrapColumn(column + direction * k))];
        if (q >= 0) return q;
      }
      return -1;
    };
    const std::int32_t outerLeft = besideOnRing(run.front(), -1), outerRight = besideOnRing(run.back(), 1);
    if (outerLeft < 0 || outerRight < 0 || !w_->ground[std::size_t(outerLeft)] ||
        !w_->ground[std::size_t(outerRight)])
      continue;
    if (int(run.size()) > params_.maxObstacleRunPoints) continue;
    const double margin = 3.0 * sigma + 0.1;
    const bool inFront =
        w_->horizontal[std::size_t(run.front())] + margin < w_->horizontal[std::size_t(outerLeft)] &&
        w_->horizontal[std::size_t(run.back())] + margin < w_->horizontal[std::size_t(outerRight)];
    if (!inFront) continue;
    // An obstacle stands up (ours, obstacle-min-rise): a run at the height of the ground beside it is ground
    // seen past something, like the sidewalk by a pedestrian's feet (on the HDL-32E sample 44 of 263 ground
    // returns within 0.8 m of a pedestrian left, and joined the pedestrian's segment).
    float top = -std::numeric_limits<float>::infinity();
    for (std::int32_t p : run) top = std::max(top, cloud.points[std::size_t(p)].z);
    const float beside =
        std::max(cloud.points[std::size_t(outerLeft)].z, cloud.points[std::size_t(outerRight)].z);
    if (top - beside < float(params_.obstacleMinRise)) continue;
    for (std::int32_t p : run) {
      w_->ground[std::size_t(p)] = 0;
      syncGroundSums(cloud, p);
    }
    stats_.removedByBreakPoints += run.size();
  }
}

}  // namespace sieve

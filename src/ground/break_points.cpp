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

namespace {
using Workspace = RangeGroundSegmenter::Workspace;

// The break test between ring neighbours, and the face test; fixed properties of the points for the frame, so
// the passes below stay exact.
class BreakTest {
 public:
  BreakTest(const PointCloud& cloud, const RangeGroundParams& params, double sigma, Workspace& w)
      : cloud_(cloud),
        w_(w),
        sigma_(sigma),
        maxGap_(std::max(1, params.image.maxColumnGap)),
        faceSlope2_(squaredTangent(params.breakMaxFaceSlopeDeg)),
        footSlope2_(squaredTangent(params.breakMaxFootSlopeDeg)) {
    tabulateFactors(params.breakLambdaDeg * kPi / 180.0);
  }

  // Borges & Aldon: b breaks from a when |p(b) - p(a)| > r(a) sin(dphi) / sin(lambda - dphi) + 3 sigma_r.
  bool breaks(std::int32_t a, std::int32_t b) const {
    const Point3f &p = cloud_.points[std::size_t(a)], &q = cloud_.points[std::size_t(b)];
    const double dx = double(q.x) - p.x, dy = double(q.y) - p.y;
    const int columns = w_.image.columns;
    int columnGap =
        std::abs(int(w_.image.pointColumn[std::size_t(a)]) - int(w_.image.pointColumn[std::size_t(b)]));
    columnGap = std::max(1, std::min(columnGap, columns - columnGap));
    if (columnGap > maxGap_) return true;
    const double f = w_.breakFactor[std::size_t(columnGap)];
    if (!std::isfinite(f)) return true;
    const double limit = w_.horizontal[std::size_t(a)] * f + 3.0 * sigma_;
    return dx * dx + dy * dy > limit * limit;
  }

  // A point above a near-vertical face: its segment to the ring below (stage 1's walk past gradient-baseline,
  // so a dense sensor's rings a few cm apart, offset along the wall by the width of a column, do not read as
  // a gentle slope) is steeper than break-max-face-slope. A point at the foot of one: its segment to the ring
  // above is steeper than break-max-foot-slope. Where a ring meets a wall it runs along the wall's foot, a
  // level line within break-max-step of the ground in front, and the ring below it is on that ground: only
  // the wall above tells it from the ground.
  bool onFace(std::int32_t p) const {
    return steeperThan(p, kDown, faceSlope2_) || steeperThan(p, kUp, footSlope2_);
  }

 private:
  static double squaredTangent(double degrees) {
    const double t = std::tan(degrees * kPi / 180.0);
    return t * t;
  }

  // sin(dphi) / sin(lambda - dphi) for the column gaps an edge can span (ring edges skip at most
  // max-column-gap columns; the runs below look that far too); infinite once dphi reaches lambda.
  void tabulateFactors(double lambda) {
    std::vector<double>& factor = w_.breakFactor;
    factor.assign(std::size_t(maxGap_) + 1, std::numeric_limits<double>::infinity());
    for (int gap = 1; gap <= maxGap_; ++gap) {
      const double dphi = gap * w_.image.azimuthStep;
      if (dphi < lambda) factor[std::size_t(gap)] = std::sin(dphi) / std::sin(lambda - dphi);
    }
  }

  bool steeperThan(std::int32_t p, Direction d, double slope2) const {
    const std::int32_t e = w_.segmentEnd[std::size_t(p) * 4 + d];
    if (e < 0) return false;
    const Point3f &a = cloud_.points[std::size_t(p)], &b = cloud_.points[std::size_t(e)];
    const double dx = double(b.x) - a.x, dy = double(b.y) - a.y, dz = double(b.z) - a.z;
    return dz * dz > slope2 * (dx * dx + dy * dy);
  }

  const PointCloud& cloud_;
  Workspace& w_;
  double sigma_;
  int maxGap_;
  double faceSlope2_, footSlope2_;
};

// One point's verdict for this pass. A non-ground point joins (w.joined) with no break towards a ground
// neighbour on its ring, off a face and near the ground of the window (failing only that: w.nearMisses); a
// ground point on the boundary (some neighbour missing or not ground) broken from every ground ring
// neighbour leaves (w.removed).
template <class NearGround>
void judgePoint(std::int32_t i, const BreakTest& test, const NearGround& nearGround, Workspace& w) {
  const std::int32_t left = w.image.neighbourOf(i, kLeft), right = w.image.neighbourOf(i, kRight);
  if (!w.ground[std::size_t(i)]) {
    bool unbroken = false;
    for (std::int32_t q : {left, right})
      if (q >= 0 && w.ground[std::size_t(q)] && !test.breaks(q, i)) {
        unbroken = true;
        break;
      }
    if (!unbroken || test.onFace(i)) return;
    (nearGround(i) ? w.joined : w.nearMisses).push_back(i);
    return;
  }
  bool boundary = false;
  for (int d = 0; d < 4; ++d) {
    const std::int32_t q = w.image.neighbourOf(i, Direction(d));
    boundary |= q < 0 || !w.ground[std::size_t(q)];
  }
  if (!boundary) return;
  int groundNeighbours = 0, broken = 0;
  for (std::int32_t q : {left, right}) {
    if (q < 0 || !w.ground[std::size_t(q)]) continue;
    ++groundNeighbours;
    broken += test.breaks(q, i);
  }
  if (groundNeighbours > 0 && broken == groundNeighbours) w.removed.push_back(i);
}

// Pass 0 looks at every point; a later pass only at the points whose test can have changed: those next to
// a point that changed in the pass before (on its ring within max-column-gap, on the rings beside it within
// a column: a superset of the points that have it as a neighbour), and the points that failed only on the
// window-height test (the window moves as the ground grows). The result equals testing every point each
// pass. Fills w.candidates, stamped with the pass.
void gatherCandidates(int pass, int gap, Workspace& w) {
  const std::uint32_t stamp = std::uint32_t(pass);
  const std::size_t columns = std::size_t(w.image.columns);
  w.candidates.clear();
  auto consider = [&](std::int32_t p) {
    if (p >= 0 && w.candidateStamp[std::size_t(p)] != stamp) {
      w.candidateStamp[std::size_t(p)] = stamp;
      w.candidates.push_back(p);
    }
  };
  for (std::int32_t p : w.nearMisses) consider(p);
  for (std::int32_t p : w.changed) {
    consider(p);
    const int ring = w.image.pointRing[std::size_t(p)], column = w.image.pointColumn[std::size_t(p)];
    const std::int32_t* row = &w.image.cellPoint[std::size_t(ring) * columns];
    for (int k = 1; k <= gap; ++k) {
      consider(row[w.image.wrapColumn(column - k)]);
      consider(row[w.image.wrapColumn(column + k)]);
    }
    for (int r : {ring - 1, ring + 1}) {
      if (r < 0 || r >= w.image.rings) continue;
      const std::int32_t* other = &w.image.cellPoint[std::size_t(r) * columns];
      for (int dc = -1; dc <= 1; ++dc) consider(other[w.image.wrapColumn(column + dc)]);
    }
  }
  w.nearMisses.clear();
}

// The ground run through point i on its ring, unbroken, into w.run (left to right), marked visited.
void collectGroundRun(std::int32_t i, const BreakTest& test, Workspace& w) {
  const int columns = w.image.columns;
  std::vector<std::uint8_t>& visited = w.runVisited;
  auto linkedOnRing = [&](std::int32_t a, std::int32_t b) {
    return b >= 0 && w.ground[std::size_t(b)] && !test.breaks(a, b);
  };
  std::int32_t start = i;
  for (int guard = 0; guard < columns; ++guard) {
    const std::int32_t left = w.image.neighbourOf(start, kLeft);
    if (!linkedOnRing(start, left) || left == i || visited[std::size_t(left)]) break;
    start = left;
  }
  w.run.assign(1, start);
  visited[std::size_t(start)] = 1;
  for (int guard = 0; guard < columns; ++guard) {
    const std::int32_t right = w.image.neighbourOf(w.run.back(), kRight);
    if (!linkedOnRing(w.run.back(), right) || visited[std::size_t(right)]) break;
    w.run.push_back(right);
    visited[std::size_t(right)] = 1;
  }
}

// The return beside p on its ring that way (direction -1 or 1) within max-column-gap, whether or not an
// edge links them (a long jump has none); -1: none.
std::int32_t besideOnRing(std::int32_t p, int direction, int maxColumnGap, const Workspace& w) {
  const int ring = w.image.pointRing[std::size_t(p)], column = w.image.pointColumn[std::size_t(p)];
  for (int k = 1; k <= maxColumnGap; ++k) {
    const std::int32_t q = w.image.cellPoint[std::size_t(ring) * std::size_t(w.image.columns) +
                                             std::size_t(w.image.wrapColumn(column + direction * k))];
    if (q >= 0) return q;
  }
  return -1;
}

// w.run is a small obstacle: ground on both sides of it, at most max-obstacle-run-points long, in front of
// both neighbours (a run behind them is a dip, a ditch) and standing up from them.
bool isSmallObstacle(const PointCloud& cloud, const RangeGroundParams& params, double sigma,
                     const Workspace& w) {
  const std::vector<std::int32_t>& run = w.run;
  const std::int32_t outerLeft = besideOnRing(run.front(), -1, params.image.maxColumnGap, w),
                     outerRight = besideOnRing(run.back(), 1, params.image.maxColumnGap, w);
  if (outerLeft < 0 || outerRight < 0 || !w.ground[std::size_t(outerLeft)] ||
      !w.ground[std::size_t(outerRight)])
    return false;
  if (int(run.size()) > params.maxObstacleRunPoints) return false;
  const double margin = 3.0 * sigma + 0.1;
  const bool inFront =
      w.horizontal[std::size_t(run.front())] + margin < w.horizontal[std::size_t(outerLeft)] &&
      w.horizontal[std::size_t(run.back())] + margin < w.horizontal[std::size_t(outerRight)];
  if (!inFront) return false;
  // An obstacle stands up (ours, obstacle-min-rise): a run at the height of the ground beside it is ground
  // seen past something, like the sidewalk by a pedestrian's feet (on the HDL-32E sample 44 of 263 ground
  // returns within 0.8 m of a pedestrian left, and joined the pedestrian's segment).
  float top = -std::numeric_limits<float>::infinity();
  for (std::int32_t p : run) top = std::max(top, cloud.points[std::size_t(p)].z);
  const float beside =
      std::max(cloud.points[std::size_t(outerLeft)].z, cloud.points[std::size_t(outerRight)].z);
  return top - beside >= float(params.obstacleMinRise);
}
}  // namespace

void RangeGroundSegmenter::applyBreakPoints(const PointCloud& cloud, double sigma) {
  const BreakTest test(cloud, params_, sigma, *w_);
  // The height test is against the ground of the whole window, not the one neighbour: along a vertical face a
  // ring is a level line, and neighbour-to-neighbour steps would walk the ground up a car's back.
  auto nearGround = [&](std::int32_t p) {
    double mean;
    return groundMeanAround(w_->image.pointRing[std::size_t(p)], w_->image.pointColumn[std::size_t(p)],
                            mean) &&
           std::abs(cloud.points[std::size_t(p)].z - mean) < params_.breakMaxStep;
  };
  const std::size_t n = cloud.size();
  w_->candidateStamp.assign(n, 0);
  w_->nearMisses.clear();
  for (int pass = 0; pass < params_.breakIterations; ++pass) {
    buildGroundSums(cloud);
    w_->joined.clear();
    w_->removed.clear();
    if (pass == 0) {
      for (std::size_t i = 0; i < n; ++i)
        if (w_->image.holds(std::int32_t(i))) judgePoint(std::int32_t(i), test, nearGround, *w_);
    } else {
      gatherCandidates(pass, std::max(1, params_.image.maxColumnGap), *w_);
      for (std::int32_t p : w_->candidates) judgePoint(p, test, nearGround, *w_);
    }
    // The verdicts take effect together; growth continues from the joined points.
    w_->changed.clear();
    for (std::int32_t p : w_->removed) {
      w_->ground[std::size_t(p)] = 0;
      w_->changed.push_back(p);
    }
    w_->stack.clear();
    for (std::int32_t p : w_->joined) {
      w_->ground[std::size_t(p)] = 1;
      w_->stack.push_back(p);
      w_->changed.push_back(p);
    }
    stats_.joinedByBreakPoints += w_->joined.size() + growFromStack(&w_->changed);
    for (std::int32_t p : w_->changed) syncGroundSums(cloud, p);
    stats_.removedByBreakPoints += w_->removed.size();
    if (w_->joined.empty() && w_->removed.empty()) break;
  }
  // Runs of ground points on a ring that break from the ground on both sides and lie in front of it are a
  // small obstacle seen by a few rings (the back of a car 25 m away reads as a 20 degree slope): they leave.
  w_->runVisited.assign(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!w_->image.holds(std::int32_t(i)) || !w_->ground[i] || w_->runVisited[i]) continue;
    collectGroundRun(std::int32_t(i), test, *w_);
    if (!isSmallObstacle(cloud, params_, sigma, *w_)) continue;
    for (std::int32_t p : w_->run) {
      w_->ground[std::size_t(p)] = 0;
      syncGroundSums(cloud, p);
    }
    stats_.removedByBreakPoints += w_->run.size();
  }
}

}  // namespace sieve

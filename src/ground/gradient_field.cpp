// Stage 1 of [A]: the gradient field. For each point and each of its 4 directions, |dz| over the horizontal
// distance to the neighbour in that direction; where the next pair along that direction is steeper, the
// larger (so one missing or noisy neighbour does not hide a step). The point's gradient is the maximum over
// the directions with an edge. Neighbours closer than gradient-baseline are stepped over: at 5 m an HDL-32E's
// ring neighbours are 1.5 cm apart, and 1 cm of range noise alone would read as a slope of 0.7.
//
// Ours, foot-level-slope: the walk up does not count for ground at the foot of an object (below).
//
// The later stages only ask whether a point's gradient is below gradient-threshold, so that is what is kept
// (w_->flat): a segment is steep when dz^2 >= threshold^2 h^2, which needs no root or division per segment.
//
// Along a ring the walks run over the ring's chains of linked points laid out in arrays (no pointer chasing:
// most walks take several steps there); across rings, where one step usually clears the baseline, they follow
// the graph's edges.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "range_ground.h"
#include "range_ground_workspace.h"

#include "../core/angles.h"

namespace sieve {

namespace {
constexpr int kMaxSteps = 8;  // a walk gives up after this many neighbours: the farthest reached counts

// Per point bits of w_->segmentBits.
constexpr std::uint8_t kHasSegment = 1;  // some direction has a segment (no edge at all: not flat)
constexpr std::uint8_t kRingSteep = 2;   // a ring segment of the point, or the next one along it, is steep
constexpr std::uint8_t steepBit(int direction) {  // the point's own segment along a walked direction
  return std::uint8_t(16u << direction);
}

// Bit k set when point k of the 8 at (x, y) lies at least sqrt(baseline2) from (x0, y0) horizontally.
unsigned farMask(const float* x, const float* y, float x0, float y0, float baseline2) {
#if defined(__SSE2__)
  const __m128 bx = _mm_set1_ps(x0), by = _mm_set1_ps(y0), limit = _mm_set1_ps(baseline2);
  auto half = [&](int at) {
    const __m128 dx = _mm_sub_ps(_mm_loadu_ps(x + at), bx), dy = _mm_sub_ps(_mm_loadu_ps(y + at), by);
    const __m128 d2 = _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy));
    return unsigned(_mm_movemask_ps(_mm_cmpge_ps(d2, limit)));
  };
  return half(0) | half(4) << 4;
#else
  unsigned far = 0;
  for (int k = 0; k < kMaxSteps; ++k) {
    const float dx = x[k] - x0, dy = y[k] - y0;
    far |= unsigned(dx * dx + dy * dy >= baseline2) << k;
  }
  return far;
#endif
}

// The 8-bit mask read backwards: bit k becomes bit 7 - k (the points before a position, nearest first).
unsigned reverse8(unsigned mask) {
  mask = (mask & 0xF0u) >> 4 | (mask & 0x0Fu) << 4;
  mask = (mask & 0xCCu) >> 2 | (mask & 0x33u) << 2;
  return (mask & 0xAAu) >> 1 | (mask & 0x55u) << 1;
}

using Workspace = RangeGroundSegmenter::Workspace;

// [A]'s segment test: a segment is steep unless |dz| / h < gradient-threshold; a slope below the threshold
// needs h > 1e-6 (a vertical pair is infinitely steep). Squared, so no root or division per segment.
struct SteepTest {
  float threshold, threshold2;
  explicit SteepTest(double gradientThreshold)
      : threshold(float(gradientThreshold)), threshold2(threshold * threshold) {}
  bool operator()(float dx, float dy, float dz) const {
    const float h2 = dx * dx + dy * dy;
    return !(threshold > 0 && h2 > 1e-12f && dz * dz < threshold2 * h2);
  }
};

// One ring's returns laid out for its walks: positions from just after the ring's first break (so every
// open chain is contiguous), with kMaxSteps entries on both sides (the wrap-around of a closed ring, filler
// the walks of an open chain read but mask out), so each walk tests its 8 candidates without branching.
struct RingLayout {
  const float *x, *y, *z;
  const std::int32_t* index;  // point index per position
  int m;                      // the ring's returns
  int first;                  // the ring position of layout position 0
  bool cyclic;                // linked all the way round: one closed chain
  // A closed ring's walks may wrap past its ends (several times round a ring of fewer than 8 returns).
  int wrap(int position) const {
    if (position >= 0 && position < m) return position;
    return ((position % m) + m) % m;
  }
};

// The ring's returns in column order into w.chain; their count.
int gatherRing(Workspace& w, int ring) {
  const int columns = w.image.columns;
  const std::int32_t* row = &w.image.cellPoint[std::size_t(ring) * std::size_t(columns)];
  std::int32_t* out = w.chain.data();
  int m = 0;
  for (int c = 0; c < columns; ++c)
    if (row[c] >= 0) out[m++] = row[c];
  return m;
}

// Per ring position whether its right link is the next return (w.chainLinkedToNext), and the first position
// that is not (-1: none). False when the left links are not the right links reversed.
bool linkRingPositions(Workspace& w, int m, int& firstBreak) {
  const std::int32_t* ring = w.chain.data();
  const std::int32_t* neighbour = w.image.neighbour.data();
  std::uint8_t* linkedToNext = w.chainLinkedToNext.data();
  bool symmetric = true;
  firstBreak = -1;
  for (int k = 0; k < m; ++k) {
    const std::int32_t p = ring[k], next = ring[k + 1 == m ? 0 : k + 1],
                       previous = ring[k == 0 ? m - 1 : k - 1];
    const std::int32_t right = neighbour[std::size_t(p) * 4 + kRight],
                       left = neighbour[std::size_t(p) * 4 + kLeft];
    const bool linked = right >= 0 && right == next;
    if ((right >= 0 && right != next) || (left >= 0 && left != previous) ||
        (linked && neighbour[std::size_t(next) * 4 + kLeft] != p))
      symmetric = false;
    linkedToNext[k] = linked;
    if (!linked && firstBreak < 0) firstBreak = k;
  }
  return symmetric;
}

RingLayout layOutRing(Workspace& w, const Point3f* points, int m, int firstBreak) {
  const int pad = kMaxSteps;
  const std::int32_t* ring = w.chain.data();
  RingLayout layout;
  layout.m = m;
  layout.cyclic = firstBreak < 0;
  layout.first = layout.cyclic ? 0 : (firstBreak + 1 == m ? 0 : firstBreak + 1);
  int at = ((layout.first - pad) % m + m) % m;  // the position of entry -pad
  for (int q = -pad; q < m + pad; ++q, at = at + 1 == m ? 0 : at + 1) {
    const std::int32_t p = ring[at];
    w.chainX[std::size_t(q + pad)] = points[p].x;
    w.chainY[std::size_t(q + pad)] = points[p].y;
    w.chainZ[std::size_t(q + pad)] = points[p].z;
    w.chainIndex[std::size_t(q + pad)] = p;
  }
  layout.x = w.chainX.data() + pad;
  layout.y = w.chainY.data() + pad;
  layout.z = w.chainZ.data() + pad;
  layout.index = w.chainIndex.data() + pad;
  return layout;
}

// The segments of the chain's positions [chainStart, chainEnd] to the right and left: per position and side
// the end's position (-1: none) and whether the segment is steep, and the end point in w.segmentEnd.
void walkChain(const RingLayout& ring, int chainStart, int chainEnd, float baseline2, SteepTest steep,
               Workspace& w) {
  const float *x = ring.x, *y = ring.y, *z = ring.z;
  std::int32_t* end = w.chainEnd.data();
  std::uint8_t* steepAlong = w.chainSteep.data();
  std::int32_t* endOut = w.segmentEnd.data();
  for (int i = chainStart; i <= chainEnd; ++i) {
    for (int side = 0; side < 2; ++side) {
      const int sign = side == 0 ? 1 : -1;
      const std::size_t slot = std::size_t(i) * 2 + std::size_t(side);
      const std::size_t out = std::size_t(ring.index[i]) * 4 + (side == 0 ? kRight : kLeft);
      const int available = ring.cyclic ? kMaxSteps : (sign > 0 ? chainEnd - i : i - chainStart);
      const int limit = std::min(kMaxSteps, available);
      end[slot] = -1;
      steepAlong[slot] = 0;
      endOut[out] = -1;          // for the face test
      if (limit <= 0) continue;  // no edge that way
      // The first of the next `limit` points at least the baseline away, else the farthest of them.
      unsigned far = sign > 0
                         ? farMask(x + i + 1, y + i + 1, x[i], y[i], baseline2)
                         : reverse8(farMask(x + i - kMaxSteps, y + i - kMaxSteps, x[i], y[i], baseline2));
      far &= (1u << limit) - 1u;
      const int e = i + sign * (far ? __builtin_ctz(far) + 1 : limit);
      end[slot] = ring.wrap(e);
      steepAlong[slot] = steep(x[e] - x[i], y[e] - y[i], z[e] - z[i]);
      endOut[out] = ring.index[end[slot]];
    }
  }
}

// A point's ring verdict: whether it has a segment, and whether its own segments or the next ones along
// them are steep.
void judgeChain(const RingLayout& ring, int chainStart, int chainEnd, Workspace& w) {
  const std::int32_t* end = w.chainEnd.data();
  const std::uint8_t* steepAlong = w.chainSteep.data();
  std::uint8_t* bits = w.segmentBits.data();
  for (int i = chainStart; i <= chainEnd; ++i) {
    bool ringSteep = false, has = false;
    for (int side = 0; side < 2; ++side) {
      const std::size_t slot = std::size_t(i) * 2 + std::size_t(side);
      const int e = end[slot];
      if (e < 0) continue;
      has = true;
      ringSteep |= steepAlong[slot] | steepAlong[std::size_t(e) * 2 + std::size_t(side)];
    }
    bits[ring.index[i]] = std::uint8_t((has ? kHasSegment : 0) | (ringSteep ? kRingSteep : 0));
  }
}

// Ring chains: maximal runs of a ring's returns, in column order, joined by right links (a ring edge joins
// a return to the next one within max-column-gap columns, so a chain is a run of the ring's occupied
// cells); a ring linked all the way round is one closed chain. Left links are the right links reversed;
// false when that does not hold somewhere (every ring walk then falls back to the edges).
bool walkRingChains(const Point3f* points, float baseline2, SteepTest steep, Workspace& w) {
  const std::size_t columns = std::size_t(w.image.columns), pad = kMaxSteps;
  w.chain.resize(columns);
  w.chainLinkedToNext.resize(columns);  // per ring position: linked to the next one
  for (auto* coordinate : {&w.chainX, &w.chainY, &w.chainZ}) coordinate->resize(columns + 2 * pad);
  w.chainIndex.resize(columns + 2 * pad);
  w.chainEnd.resize(columns * 2);  // per chain position and side: its segment's end position
  w.chainSteep.resize(columns * 2);
  for (int r = 0; r < w.image.rings; ++r) {
    const int m = gatherRing(w, r);
    if (m == 0) continue;
    int firstBreak = -1;
    if (!linkRingPositions(w, m, firstBreak)) return false;
    const RingLayout ring = layOutRing(w, points, m, firstBreak);
    int chainStart = 0;
    for (int j = 0; j < m; ++j) {
      const int position = j + ring.first < m ? j + ring.first : j + ring.first - m;
      if (!ring.cyclic && w.chainLinkedToNext[std::size_t(position)]) continue;  // not the chain's end yet
      const int chainEnd = ring.cyclic ? m - 1 : j;
      walkChain(ring, chainStart, chainEnd, baseline2, steep, w);
      judgeChain(ring, chainStart, chainEnd, w);
      if (ring.cyclic) break;
      chainStart = j + 1;
    }
  }
  return true;
}

// The directions walked by the graph's edges: across the rings always, along them too where the ring chains
// could not be used.
struct WalkedDirections {
  Direction direction[4];
  int count = 0;
  explicit WalkedDirections(bool ringsOnChains) {
    if (!ringsOnChains) {
      direction[count++] = kLeft;
      direction[count++] = kRight;
    }
    direction[count++] = kDown;
    direction[count++] = kUp;
  }
};

// The next point along direction d at least `baseline` away horizontally, or -1 (by the graph's edges).
std::int32_t stepAlong(const Point3f* points, const std::int32_t* neighbour, std::int32_t from, Direction d,
                       float baseline2) {
  const Point3f& p = points[from];
  std::int32_t at = from;
  for (int k = 0; k < kMaxSteps; ++k) {
    const std::int32_t next = neighbour[std::size_t(at) * 4 + d];
    // The chain ends (no edge): the farthest point reached counts, so a short object still shows its side.
    if (next < 0) return at == from ? -1 : at;
    at = next;
    const Point3f& q = points[at];
    if ((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y) >= baseline2) return at;
  }
  return at;  // the farthest reached within the step budget
}

// Every held point's segments along the walked directions: their ends (w.segmentEnd) and steep bits.
void walkEdges(const Point3f* points, float baseline2, SteepTest steep, const WalkedDirections& walked,
               Workspace& w) {
  const std::int32_t* neighbour = w.image.neighbour.data();
  const std::int32_t* cellPoint = w.image.cellPoint.data();
  std::int32_t* endOut = w.segmentEnd.data();
  std::uint8_t* bits = w.segmentBits.data();
  const bool ringsWalked = walked.count == 4;
  const std::size_t cells = std::size_t(w.image.rings) * std::size_t(w.image.columns);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::int32_t p = cellPoint[cell];
    if (p < 0) continue;
    if (ringsWalked) bits[p] = 0;  // the chains may have set some rings before the asymmetry showed
    for (int k = 0; k < walked.count; ++k) {
      const Direction d = walked.direction[k];
      const std::int32_t e = stepAlong(points, neighbour, p, d, baseline2);
      endOut[std::size_t(p) * 4 + d] = e;
      if (e < 0) continue;
      const Point3f &a = points[p], &b = points[e];
      bits[p] |= std::uint8_t(kHasSegment | (steep(b.x - a.x, b.y - a.y, b.z - a.z) ? steepBit(d) : 0));
    }
  }
}

// The per-point tests that decide flatness from the segments (the "next pair" of a point along a walked
// direction is the segment of the point its own segment ends at).
class FlatnessTests {
 public:
  FlatnessTests(const RangeGroundParams& params, const Point3f* points, float baseline2,
                const WalkedDirections& walked, const Workspace& w)
      : points_(points),
        endOut_(w.segmentEnd.data()),
        bits_(w.segmentBits.data()),
        horizontal_(w.horizontal.data()),
        walked_(walked),
        baseline2_(baseline2),
        testFeet_(params.footLevelSlopeDeg > 0),
        footLevel2_(square(float(std::tan(params.footLevelSlopeDeg * kPi / 180.0)))),
        footMaxStep_(float(params.footMaxStep)),
        testOccluders_(params.occluderMargin > 0),
        occluderMargin_(float(params.occluderMargin)),
        testFaces_(params.grazingFaceSlopeDeg > 0),
        faceCos2_(square(float(std::cos(params.grazingFaceSlopeDeg * kPi / 180.0)))) {}

  // [A]: the maximum over the directions, of the point's own segments and the next pairs; steep up counts
  // only where the point is not at the foot of a face; ours, the occluder test, last.
  bool steep(std::int32_t p) const {
    const std::uint8_t own = bits_[p];
    bool isSteep = (own & kSteepButUp) != 0, upSteep = (own & steepBit(kUp)) != 0;
    for (int k = 0; k < walked_.count && !isSteep; ++k) {
      const Direction d = walked_.direction[k];
      const std::int32_t e = endOut_[std::size_t(p) * 4 + d];
      const bool steepPair = e >= 0 && (bits_[e] & steepBit(d));
      if (d == kUp)
        upSteep |= steepPair;
      else
        isSteep = steepPair;
    }
    if (!isSteep && upSteep) isSteep = !(testFeet_ && atFootOfFace(p));
    return isSteep || (testOccluders_ && standsOverBeamBelow(p));
  }

  bool hasSegment(std::int32_t p) const { return (bits_[p] & kHasSegment) != 0; }

  // Ours, grazing-face-slope: the plane the ring walk and the walk across the rings span. A wall seen at a
  // grazing angle (down a street) is level along its ring, and a dense sensor's next ring hits it a little
  // higher and farther along: each walk alone reads flat, and growth climbs the wall. Only where the two
  // walks run within 30 deg of each other horizontally, as they do there; on ground seen around the sensor
  // the ring runs across the beams and the other walk along them.
  bool onGrazingFace(std::int32_t p) const {
    if (!testFaces_) return false;
    const std::int32_t right = endOut_[std::size_t(p) * 4 + kRight], up = endOut_[std::size_t(p) * 4 + kUp];
    const std::int32_t along = right >= 0 ? right : endOut_[std::size_t(p) * 4 + kLeft];
    const std::int32_t across = up >= 0 ? up : endOut_[std::size_t(p) * 4 + kDown];
    if (along < 0 || across < 0) return false;
    const Point3f &o = points_[p], &u = points_[along], &v = points_[across];
    const float ux = u.x - o.x, uy = u.y - o.y, uz = u.z - o.z, vx = v.x - o.x, vy = v.y - o.y,
                vz = v.z - o.z;
    const float crossHorizontal = ux * vy - uy * vx;
    if (crossHorizontal * crossHorizontal >= kSinParallel2 * (ux * ux + uy * uy) * (vx * vx + vy * vy))
      return false;
    const float nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = crossHorizontal;
    const float n2 = nx * nx + ny * ny + nz * nz;
    return n2 > 1e-12f && nz * nz < faceCos2_ * n2;
  }

 private:
  static constexpr unsigned kSteepButUp = (kRingSteep | 0xF0u) & ~unsigned(steepBit(kUp));
  static constexpr float kSinParallel2 =
      0.25f;  // sin^2 30 deg: walks within 30 deg of each other horizontally
  static float square(float v) { return v * v; }

  // Ours, foot-level-slope: ground at the foot of a wall, a car or a curb. The ring above hits the object, so
  // the walk up reads steep, and [A]'s maximum over the directions calls the point steep: a ring lying along
  // a wall's foot was missed whole (no ground ring neighbour for stage 3 either). The walk up does not count
  // when it spans at least gradient-baseline horizontally (the face stands apart from the point; on a face
  // the walk up stays within the baseline) and the point's walk down is within foot-level-slope of level and
  // foot-max-step of the point's height: the lowest ring on a wall or a car side reaches the ground in front
  // of it at a slant, or, 30 m away, 0.15-0.3 m above it over several metres.
  bool atFootOfFace(std::int32_t p) const {
    const std::int32_t up = endOut_[std::size_t(p) * 4 + kUp], down = endOut_[std::size_t(p) * 4 + kDown];
    if (up < 0 || down < 0) return false;
    const Point3f &o = points_[p], &u = points_[up], &d = points_[down];
    if ((u.x - o.x) * (u.x - o.x) + (u.y - o.y) * (u.y - o.y) < baseline2_) return false;
    const float dx = d.x - o.x, dy = d.y - o.y, dz = d.z - o.z;
    return std::abs(dz) <= footMaxStep_ && dz * dz <= footLevel2_ * (dx * dx + dy * dy);
  }

  // Ours, occluder-margin: seen from the sensor, terrain puts each lower beam of a column nearer than the
  // one above it (up a slope or down one, short of an overhang). A return whose walk down lands farther out
  // stands over the space the beam below passed through: the side of a car 30 m away with the ground seen
  // under its body, 1 m up, whose rings read level along the car and across to the ground behind it; a
  // grass blade over the soil. The walk's end, not the next ring: on a vertical face the rings below lie at
  // the same range. Measured on the simulated frames and KITTI (docs/ground.md): no scene lower but VLP-16
  // rural seed 35 (0.002), rural scenes up to 0.01 higher.
  bool standsOverBeamBelow(std::int32_t p) const {
    const std::int32_t below = endOut_[std::size_t(p) * 4 + kDown];
    return below >= 0 && horizontal_[below] > horizontal_[p] + occluderMargin_;
  }

  const Point3f* points_;
  const std::int32_t* endOut_;
  const std::uint8_t* bits_;
  const float* horizontal_;
  const WalkedDirections& walked_;
  float baseline2_;
  bool testFeet_;
  float footLevel2_, footMaxStep_;
  bool testOccluders_;
  float occluderMargin_;
  bool testFaces_;
  float faceCos2_;
};

// Flat: some segment, not steep, not on a grazing face (isolated returns are never flat).
void markFlatPoints(const FlatnessTests& tests, Workspace& w) {
  const std::int32_t* cellPoint = w.image.cellPoint.data();
  std::uint8_t* flat = w.flat.data();
  const std::size_t cells = std::size_t(w.image.rings) * std::size_t(w.image.columns);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::int32_t p = cellPoint[cell];
    if (p < 0) continue;
    flat[p] = tests.hasSegment(p) && !tests.steep(p) && !tests.onGrazingFace(p);
  }
}
}  // namespace

void RangeGroundSegmenter::computeGradients(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  w_->flat.assign(n, 0);
  w_->segmentBits.assign(n, 0);
  w_->segmentEnd.resize(n * 4);  // written for every held point and walked direction before it is read
  const float baseline2 = float(params_.gradientBaseline * params_.gradientBaseline);
  const SteepTest steep(params_.gradientThreshold);
  const Point3f* points = cloud.points.data();
  // Along a ring on its chains where the links allow it; across the rings (and otherwise along them too)
  // by the edges; then each point's verdict.
  const WalkedDirections walked(walkRingChains(points, baseline2, steep, *w_));
  walkEdges(points, baseline2, steep, walked, *w_);
  markFlatPoints(FlatnessTests(params_, points, baseline2, walked, *w_), *w_);
}

}  // namespace sieve

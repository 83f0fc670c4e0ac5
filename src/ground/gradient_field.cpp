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
#include <cmath>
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
}  // namespace

void RangeGroundSegmenter::computeGradients(const PointCloud& cloud) {
  const std::size_t n = cloud.size();
  w_->flat.assign(n, 0);
  w_->segmentBits.assign(n, 0);
  w_->segmentEnd.resize(n * 4);  // written for every held point and walked direction before it is read
  const float baseline2 = float(params_.gradientBaseline * params_.gradientBaseline);
  const float threshold = float(params_.gradientThreshold), threshold2 = threshold * threshold;
  // slope = |dz| / h; a slope below the threshold needs h > 1e-6 (a vertical pair is infinitely steep).
  auto steep = [&](float dx, float dy, float dz) {
    const float h2 = dx * dx + dy * dy;
    return !(threshold > 0 && h2 > 1e-12f && dz * dz < threshold2 * h2);
  };
  // Raw pointers: the stores below would otherwise make the compiler reload every vector's data pointer.
  const Point3f* points = cloud.points.data();
  const std::int32_t* neighbour = w_->image.neighbour.data();
  std::int32_t* endOut = w_->segmentEnd.data();
  std::uint8_t* bits = w_->segmentBits.data();
  // The next point along direction d at least `baseline` away horizontally, or -1 (by the graph's edges).
  auto stepAlong = [&](std::int32_t from, Direction d) -> std::int32_t {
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
  };

  // Ring chains: maximal runs of a ring's returns, in column order, joined by right links (a ring edge joins
  // a return to the next one within max-column-gap columns, so a chain is a run of the ring's occupied
  // cells); a ring linked all the way round is one closed chain. Left links are the right links reversed;
  // should that not hold anywhere, every ring walk falls back to the edges.
  const int rings = w_->image.rings, columns = w_->image.columns;
  const int pad = kMaxSteps;
  w_->chain.resize(std::size_t(columns));
  w_->chainLinkedToNext.resize(std::size_t(columns));  // per ring position: linked to the next one
  w_->chainX.resize(std::size_t(columns + 2 * pad));
  w_->chainY.resize(std::size_t(columns + 2 * pad));
  w_->chainZ.resize(std::size_t(columns + 2 * pad));
  w_->chainIndex.resize(std::size_t(columns + 2 * pad));
  // Per chain position: its segment's end position right and left (-1: none) and whether it is steep.
  w_->chainEnd.resize(std::size_t(columns) * 2);
  w_->chainSteep.resize(std::size_t(columns) * 2);
  bool symmetric = true;
  for (int r = 0; r < rings && symmetric; ++r) {
    const std::int32_t* row = &w_->image.cellPoint[std::size_t(r) * std::size_t(columns)];
    std::int32_t* ring = w_->chain.data();
    int m = 0;
    for (int c = 0; c < columns; ++c)
      if (row[c] >= 0) ring[m++] = row[c];
    if (m == 0) continue;
    std::uint8_t* linkedToNext = w_->chainLinkedToNext.data();
    int firstBreak = -1;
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
    if (!symmetric) break;
    // Positions from just after the first break, so every open chain is contiguous; kMaxSteps entries on both
    // sides (the wrap-around of a closed ring, filler the walks of an open chain read but mask out) let each
    // walk test its 8 candidates without branching.
    const bool cyclic = firstBreak < 0;
    const int first = cyclic ? 0 : (firstBreak + 1 == m ? 0 : firstBreak + 1);
    int at = ((first - pad) % m + m) % m;  // the position of entry -pad
    for (int q = -pad; q < m + pad; ++q, at = at + 1 == m ? 0 : at + 1) {
      const std::int32_t p = ring[at];
      w_->chainX[std::size_t(q + pad)] = points[p].x;
      w_->chainY[std::size_t(q + pad)] = points[p].y;
      w_->chainZ[std::size_t(q + pad)] = points[p].z;
      w_->chainIndex[std::size_t(q + pad)] = p;
    }
    const float* x = w_->chainX.data() + pad;
    const float* y = w_->chainY.data() + pad;
    const float* z = w_->chainZ.data() + pad;
    const std::int32_t* index = w_->chainIndex.data() + pad;
    std::int32_t* end = w_->chainEnd.data();
    std::uint8_t* steepAlong = w_->chainSteep.data();
    // A closed ring's walks may wrap past its ends (several times round a ring of fewer than 8 returns).
    auto wrap = [&](int position) {
      if (position >= 0 && position < m) return position;
      return ((position % m) + m) % m;
    };
    int chainStart = 0;
    for (int j = 0; j < m; ++j) {
      const int position = j + first < m ? j + first : j + first - m;
      if (!cyclic && linkedToNext[position]) continue;  // j is not the end of its chain yet
      const int chainEnd = cyclic ? m - 1 : j;
      for (int i = chainStart; i <= chainEnd; ++i) {
        for (int side = 0; side < 2; ++side) {
          const int sign = side == 0 ? 1 : -1;
          const std::size_t slot = std::size_t(i) * 2 + std::size_t(side);
          const int available = cyclic ? kMaxSteps : (sign > 0 ? chainEnd - i : i - chainStart);
          const int limit = std::min(kMaxSteps, available);
          end[slot] = -1;
          steepAlong[slot] = 0;
          endOut[std::size_t(index[i]) * 4 + (side == 0 ? kRight : kLeft)] = -1;  // for the face test
          if (limit <= 0) continue;                                               // no edge that way
          // The first of the next `limit` points at least the baseline away, else the farthest of them.
          unsigned far = sign > 0
                             ? farMask(x + i + 1, y + i + 1, x[i], y[i], baseline2)
                             : reverse8(farMask(x + i - kMaxSteps, y + i - kMaxSteps, x[i], y[i], baseline2));
          far &= (1u << limit) - 1u;
          const int e = i + sign * (far ? __builtin_ctz(far) + 1 : limit);
          end[slot] = wrap(e);
          steepAlong[slot] = steep(x[e] - x[i], y[e] - y[i], z[e] - z[i]);
          endOut[std::size_t(index[i]) * 4 + (side == 0 ? kRight : kLeft)] = index[end[slot]];
        }
      }
      // A point's ring verdict: its own segments and the next ones along them.
      for (int i = chainStart; i <= chainEnd; ++i) {
        bool ringSteep = false, has = false;
        for (int side = 0; side < 2; ++side) {
          const std::size_t slot = std::size_t(i) * 2 + std::size_t(side);
          const int e = end[slot];
          if (e < 0) continue;
          has = true;
          ringSteep |= steepAlong[slot] | steepAlong[std::size_t(e) * 2 + std::size_t(side)];
        }
        bits[index[i]] = std::uint8_t((has ? kHasSegment : 0) | (ringSteep ? kRingSteep : 0));
      }
      if (cyclic) break;
      chainStart = j + 1;
    }
  }
  // The walked directions: across the rings always, along them too where the links are not symmetric.
  Direction walkedStore[4];
  int walkedCount = 0;
  if (!symmetric) {
    walkedStore[walkedCount++] = kLeft;
    walkedStore[walkedCount++] = kRight;
  }
  walkedStore[walkedCount++] = kDown;
  walkedStore[walkedCount++] = kUp;
  const std::int32_t* cellPoint = w_->image.cellPoint.data();
  const std::size_t cells = std::size_t(rings) * std::size_t(columns);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::int32_t p = cellPoint[cell];
    if (p < 0) continue;
    if (!symmetric) bits[p] = 0;  // the chains above may have set some rings before the asymmetry showed
    for (int w = 0; w < walkedCount; ++w) {
      const Direction d = walkedStore[w];
      const std::int32_t e = stepAlong(p, d);
      endOut[std::size_t(p) * 4 + d] = e;
      if (e < 0) continue;
      const Point3f &a = points[p], &b = points[e];
      bits[p] |= std::uint8_t(kHasSegment | (steep(b.x - a.x, b.y - a.y, b.z - a.z) ? steepBit(d) : 0));
    }
  }
  // The "next pair" of a point along a walked direction is the segment of the point its own segment ends at.
  std::uint8_t* flat = w_->flat.data();
  // Ours, foot-level-slope: ground at the foot of a wall, a car or a curb. The ring above hits the object, so
  // the walk up reads steep, and [A]'s maximum over the directions calls the point steep: a ring lying along
  // a wall's foot was missed whole (no ground ring neighbour for stage 3 either). The walk up does not count
  // when it spans at least gradient-baseline horizontally (the face stands apart from the point; on a face
  // the walk up stays within the baseline) and the point's walk down is within foot-level-slope of level and
  // foot-max-step of the point's height: the lowest ring on a wall or a car side reaches the ground in front
  // of it at a slant, or, 30 m away, 0.15-0.3 m above it over several metres.
  const bool testOccluders = params_.occluderMargin > 0;
  const float occluderMargin = float(params_.occluderMargin);
  const float* horizontal = w_->horizontal.data();
  const bool testFeet = params_.footLevelSlopeDeg > 0;
  const float footLevel = float(std::tan(params_.footLevelSlopeDeg * kPi / 180.0));
  const float footLevel2 = footLevel * footLevel, footMaxStep = float(params_.footMaxStep);
  auto atFootOfFace = [&](std::int32_t p) {
    const std::int32_t up = endOut[std::size_t(p) * 4 + kUp], down = endOut[std::size_t(p) * 4 + kDown];
    if (up < 0 || down < 0) return false;
    const Point3f &o = points[p], &u = points[up], &d = points[down];
    if ((u.x - o.x) * (u.x - o.x) + (u.y - o.y) * (u.y - o.y) < baseline2) return false;
    const float dx = d.x - o.x, dy = d.y - o.y, dz = d.z - o.z;
    return std::abs(dz) <= footMaxStep && dz * dz <= footLevel2 * (dx * dx + dy * dy);
  };
  constexpr unsigned kSteepButUp = (kRingSteep | 0xF0u) & ~unsigned(steepBit(kUp));
  const bool testFaces = params_.grazingFaceSlopeDeg > 0;
  const float faceCos = float(std::cos(params_.grazingFaceSlopeDeg * kPi / 180.0));
  const float faceCos2 = faceCos * faceCos;
  constexpr float kSinParallel2 = 0.25f;  // sin^2 30 deg: walks within 30 deg of each other horizontally
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::int32_t p = cellPoint[cell];
    if (p < 0) continue;
    const std::uint8_t own = bits[p];
    // Steep other than up, and steep up (own segment or the next pair); the foot test only where it decides.
    bool isSteep = (own & kSteepButUp) != 0, upSteep = (own & steepBit(kUp)) != 0;
    for (int w = 0; w < walkedCount && !isSteep; ++w) {
      const Direction d = walkedStore[w];
      const std::int32_t e = endOut[std::size_t(p) * 4 + d];
      const bool steepPair = e >= 0 && (bits[e] & steepBit(d));
      if (d == kUp)
        upSteep |= steepPair;
      else
        isSteep = steepPair;
    }
    if (!isSteep && upSteep) isSteep = !(testFeet && atFootOfFace(p));
    // Ours, occluder-margin: seen from the sensor, terrain puts each lower beam of a column nearer than the
    // one above it (up a slope or down one, short of an overhang). A return whose walk down lands farther out
    // stands over the space the beam below passed through: the side of a car 30 m away with the ground seen
    // under its body, 1 m up, whose rings read level along the car and across to the ground behind it; a
    // grass blade over the soil. The walk's end, not the next ring: on a vertical face the rings below lie at
    // the same range. Measured on the simulated frames and KITTI (docs/ground.md): no scene lower but VLP-16
    // rural seed 35 (0.002), rural scenes up to 0.01 higher.
    if (!isSteep && testOccluders) {
      const std::int32_t below = endOut[std::size_t(p) * 4 + kDown];
      isSteep = below >= 0 && horizontal[below] > horizontal[p] + occluderMargin;
    }
    flat[p] = (own & kHasSegment) && !isSteep;  // no segment at all: an isolated return, never flat
    if (!flat[p] || !testFaces) continue;
    // Ours, grazing-face-slope: the plane the ring walk and the walk across the rings span. A wall seen at a
    // grazing angle (down a street) is level along its ring, and a dense sensor's next ring hits it a little
    // higher and farther along: each walk alone reads flat, and growth climbs the wall. Only where the two
    // walks run within 30 deg of each other horizontally, as they do there; on ground seen around the sensor
    // the ring runs across the beams and the other walk along them.
    const std::int32_t right = endOut[std::size_t(p) * 4 + kRight], up = endOut[std::size_t(p) * 4 + kUp];
    const std::int32_t along = right >= 0 ? right : endOut[std::size_t(p) * 4 + kLeft];
    const std::int32_t across = up >= 0 ? up : endOut[std::size_t(p) * 4 + kDown];
    if (along < 0 || across < 0) continue;
    const Point3f &o = points[p], &u = points[along], &v = points[across];
    const float ux = u.x - o.x, uy = u.y - o.y, uz = u.z - o.z, vx = v.x - o.x, vy = v.y - o.y,
                vz = v.z - o.z;
    const float crossHorizontal = ux * vy - uy * vx;
    if (crossHorizontal * crossHorizontal >= kSinParallel2 * (ux * ux + uy * uy) * (vx * vx + vy * vy))
      continue;
    const float nx = uy * vz - uz * vy, ny = uz * vx - ux * vz, nz = crossHorizontal;
    const float n2 = nx * nx + ny * ny + nz * nz;
    if (n2 > 1e-12f && nz * nz < faceCos2 * n2) flat[p] = 0;
  }
}

}  // namespace sieve

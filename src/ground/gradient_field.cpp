// Stage 1 of [A]: the gradient field. For each point and each of its 4 directions, |dz| over the horizontal
// distance to the neighbour in that direction; where the next pair along that direction is steeper, the
// larger (so one missing or noisy neighbour does not hide a step). The point's gradient is the maximum over
// the directions with an edge. Neighbours closer than gradient-baseline are stepped over: at 5 m an HDL-32E's
// ring neighbours are 1.5 cm apart, and 1 cm of range noise alone would read as a slope of 0.7.
//
// Along a ring the walks run over the ring's chains of linked points laid out in arrays (no pointer chasing:
// most walks take several steps there); across rings, where one step usually clears the baseline, they follow
// the graph's edges.
#include <cmath>
#include <limits>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "range_ground.h"

namespace sieve {

namespace {
constexpr int kMaxSteps = 8;  // a walk gives up after this many neighbours: the farthest reached counts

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
  gradient_.assign(n, std::numeric_limits<float>::infinity());
  const float baseline2 = float(params_.gradientBaseline * params_.gradientBaseline);
  segmentSlope_.assign(n * 4, -1.0f);
  segmentEnd_.assign(n * 4, -1);
  // Raw pointers: the stores below would otherwise make the compiler reload every vector's data pointer.
  const Point3f* points = cloud.points.data();
  const std::int32_t* neighbour = image_.neighbour.data();
  float* slopeOut = segmentSlope_.data();
  std::int32_t* endOut = segmentEnd_.data();
  auto slope = [&](std::int32_t a, std::int32_t b) {
    const Point3f &p = points[a], &q = points[b];
    const float h = std::sqrt((q.x - p.x) * (q.x - p.x) + (q.y - p.y) * (q.y - p.y));
    return h > 1e-6f ? std::abs(q.z - p.z) / h : std::numeric_limits<float>::infinity();
  };
  auto record = [&](std::int32_t from, Direction d, std::int32_t end) {
    if (end < 0) return;
    endOut[std::size_t(from) * 4 + d] = end;
    slopeOut[std::size_t(from) * 4 + d] = slope(from, end);
  };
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
  const int rings = image_.rings, columns = image_.columns;
  const int pad = kMaxSteps;
  chain_.resize(std::size_t(columns));
  chainLinkedToNext_.resize(std::size_t(columns));  // per ring position: linked to the next one
  chainX_.resize(std::size_t(columns + 2 * pad));
  chainY_.resize(std::size_t(columns + 2 * pad));
  chainZ_.resize(std::size_t(columns + 2 * pad));
  chainIndex_.resize(std::size_t(columns + 2 * pad));
  bool symmetric = true;
  for (int r = 0; r < rings && symmetric; ++r) {
    const std::int32_t* row = &image_.cellPoint[std::size_t(r) * std::size_t(columns)];
    std::int32_t* ring = chain_.data();
    int m = 0;
    for (int c = 0; c < columns; ++c)
      if (row[c] >= 0) ring[m++] = row[c];
    if (m == 0) continue;
    std::uint8_t* linkedToNext = chainLinkedToNext_.data();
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
      chainX_[std::size_t(q + pad)] = points[p].x;
      chainY_[std::size_t(q + pad)] = points[p].y;
      chainZ_[std::size_t(q + pad)] = points[p].z;
      chainIndex_[std::size_t(q + pad)] = p;
    }
    const float* x = chainX_.data() + pad;
    const float* y = chainY_.data() + pad;
    const float* z = chainZ_.data() + pad;
    const std::int32_t* index = chainIndex_.data() + pad;
    int chainStart = 0;
    for (int j = 0; j < m; ++j) {
      const int position = j + first < m ? j + first : j + first - m;
      if (!cyclic && linkedToNext[position]) continue;  // j is not the end of its chain yet
      const int chainEnd = cyclic ? m - 1 : j;
      for (int i = chainStart; i <= chainEnd; ++i) {
        const std::int32_t p = index[i];
        for (int sign : {1, -1}) {
          const int available = cyclic ? kMaxSteps : (sign > 0 ? chainEnd - i : i - chainStart);
          const int limit = std::min(kMaxSteps, available);
          if (limit <= 0) continue;  // no edge that way
          // The first of the next `limit` points at least the baseline away, else the farthest of them.
          unsigned far = sign > 0
                             ? farMask(x + i + 1, y + i + 1, x[i], y[i], baseline2)
                             : reverse8(farMask(x + i - kMaxSteps, y + i - kMaxSteps, x[i], y[i], baseline2));
          far &= (1u << limit) - 1u;
          const int e = i + sign * (far ? __builtin_ctz(far) + 1 : limit);
          const float h = std::sqrt((x[e] - x[i]) * (x[e] - x[i]) + (y[e] - y[i]) * (y[e] - y[i]));
          const std::size_t slot = std::size_t(p) * 4 + (sign > 0 ? kRight : kLeft);
          endOut[slot] = index[e];
          slopeOut[slot] = h > 1e-6f ? std::abs(z[e] - z[i]) / h : std::numeric_limits<float>::infinity();
        }
      }
      if (cyclic) break;
      chainStart = j + 1;
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!image_.holds(std::int32_t(i))) continue;
    if (!symmetric) {  // the chains above may have recorded some rings before the asymmetry showed
      for (Direction d : {kLeft, kRight}) {
        endOut[i * 4 + d] = -1;
        slopeOut[i * 4 + d] = -1.0f;
      }
      record(std::int32_t(i), kLeft, stepAlong(std::int32_t(i), kLeft));
      record(std::int32_t(i), kRight, stepAlong(std::int32_t(i), kRight));
    }
    record(std::int32_t(i), kDown, stepAlong(std::int32_t(i), kDown));
    record(std::int32_t(i), kUp, stepAlong(std::int32_t(i), kUp));
  }
  // The "next pair" of a point is the first segment of the point its own segment ends at.
  float* gradient = gradient_.data();
  for (std::size_t i = 0; i < n; ++i) {
    float best = -1.0f;  // points outside the image have no segments
    for (int d = 0; d < 4; ++d) {
      const std::int32_t first = endOut[i * 4 + std::size_t(d)];
      if (first < 0) continue;
      const float next = slopeOut[std::size_t(first) * 4 + std::size_t(d)];
      best = std::max(best, std::max(slopeOut[i * 4 + std::size_t(d)], next));
    }
    if (best >= 0) gradient[i] = best;  // no edge at all: stays infinite (an isolated return)
  }
}

}  // namespace sieve

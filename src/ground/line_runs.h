// Runs of one surface along a scan line (a ring of a spinning sensor's range image, a row of a station's
// angular grid), and the set-back test of the ring and scan links that reads them (ours). A car seen end on
// 30-40 m away shows its rear face and, 1.3-1.5 m behind it with no return on the boot lid between, its
// cabin: to depth_clustering's angle test that is a car in front of a wall. The two are one object when the
// upper surface's run along its line is no wider than the lower one's and their ends agree: a wall behind
// the car would go on past the car's ends, a crown behind a pole past the pole's, and an object in front
// hides where a run ends unless it cuts both at the same column.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "../core/point_cloud.h"
#include "../range/range_image.h"
#include "depth_clustering.h"

namespace sieve {

struct LineRun {
  std::int32_t start = 0, width = 0;           // first column and width in columns (the whole turn: open)
  bool closedLow = false, closedHigh = false;  // its first, its last column's end meets no nearer return
};

// The run of return k (in column `column` of a turn of `columns`) along its line, found by walking from it
// both ways. next(k, step, gap) gives the
// return beside k (step +1: up the columns, -1: down) within the largest gap a run may span, with the gap in
// columns, or -1; joins(a, b, gap) whether two returns side by side are one surface; range(k) its range. A
// run's end is open when the return beyond it is nearer by more than 0.3 m plus 5 % of the range (an
// occluder); a run around the whole turn is open. members receives the returns of the run.
template <typename Next, typename Joins, typename Range>
LineRun walkLineRun(int k, int column, int columns, Next next, Joins joins, Range range,
                    std::vector<int>& members) {
  auto occludes = [&](int outside, int inside) {
    const float a = float(range(outside)), b = float(range(inside));
    return a < b - (0.3f + 0.05f * std::min(a, b));
  };
  members.assign(1, k);
  int left = column, span = 1;
  bool closedHigh = true, closedLow = true, wholeTurn = false;
  for (int at = k;;) {  // up the columns
    int gap = 0;
    const int q = next(at, 1, gap);
    if (q < 0) break;
    if (q == k) {
      wholeTurn = true;
      break;
    }
    if (!joins(at, q, gap)) {
      closedHigh = !occludes(q, at);
      break;
    }
    span += gap;
    members.push_back(q);
    at = q;
  }
  for (int at = k; !wholeTurn;) {  // down the columns
    int gap = 0;
    const int q = next(at, -1, gap);
    if (q < 0) break;
    if (!joins(at, q, gap)) {
      closedLow = !occludes(q, at);
      break;
    }
    left -= gap;
    span += gap;
    members.push_back(q);
    at = q;
  }
  if (wholeTurn || span >= columns) return {0, columns, false, false};
  return {((left % columns) + columns) % columns, span, closedLow, closedHigh};
}

// Each held return's run along its ring of a range image (walkLineRun): returns as far apart as a ring edge
// of the graph may reach (max-column-gap columns) that pass depth_clustering's angle test (theta:
// atan(tanTheta)) pairwise, with the angles the caller computed for the graph. Found when first asked for,
// for the whole run at once: the set-back test asks for few of them (finding every run of a KITTI frame took
// 1.7 ms). The buffers are kept from frame to frame.
class RingRuns {
 public:
  // image and angles must outlive the calls to of() until the next reset.
  void reset(const RangeImage& image, const NeighbourAngles& angles, double tanTheta);
  const LineRun& of(std::int32_t point);

 private:
  const RangeImage* image_ = nullptr;
  const NeighbourAngles* angles_ = nullptr;
  double tanTheta_ = 0;
  std::vector<LineRun> runs_;  // per point; width 0: not found yet
  std::vector<int> members_;
};

// The tests by which two neighbours on the range image graph are one surface, which the range-image segments
// and the ring links share: depth_clustering's angle; to the right along a ring, a grazing line
// (ringNeighboursOnGrazingLine; collinear2 0: off), on both sides of the pair or with eitherSide on one;
// across the rings, a surface set back above the other (setBackAbove, with runs reset for the image; setback
// 0: off).
struct OneSurfaceTests {
  double tanTheta = 0;
  float collinear2 = 0, spacingRatio = 1.5;
  bool eitherSide = false;
  float setback = 0;
};

// Whether an upper return (the line above) at upperRange lies set back above a lower one at lowerRange: at
// most `setback` farther, on a run within the lower's run, to a column either side (the beams of neighbouring
// lines fire at small offsets). At each end, either both runs end there with no nearer return beyond (the
// upper one inside), or both are cut there by something in front, at the same column to one either side (the
// same occluder cuts both: a car behind another). The lower run spans at least 5 columns and the upper one 3:
// with that column of slack a blob of leaves 2 columns wide took the fence behind it (a station 2 m from a
// fence). No share of the lower run is asked of the upper one: a car seen obliquely shows a cabin narrower
// than its side and rear together (60 % cost the HDL-32E sample the cabins of 10 car frames).
inline bool setBackAbove(const LineRun& lower, float lowerRange, const LineRun& upper, float upperRange,
                         float setback, int columns) {
  const float step = upperRange - lowerRange;
  if (!(step > 0 && step <= setback) || lower.width < 5 || upper.width < 3 || lower.width >= columns ||
      upper.width >= columns)
    return false;
  auto aroundTurn = [columns](int c) {  // c into (-columns / 2, columns / 2]
    c = ((c % columns) + columns) % columns;
    return c > columns / 2 ? c - columns : c;
  };
  // Columns the upper run's ends lie inside the lower's (negative: outside).
  const int low = aroundTurn(upper.start - lower.start),
            high = aroundTurn(lower.start + lower.width - upper.start - upper.width);
  // 2: both runs end there, the upper one inside; 1: both are cut there at the same column; 0: neither.
  auto endAgrees = [](bool lowerClosed, bool upperClosed, int inside) {
    if (lowerClosed && upperClosed) return inside >= -1 ? 2 : 0;
    return !lowerClosed && !upperClosed && inside >= -1 && inside <= 1 ? 1 : 0;
  };
  const int lowEnd = endAgrees(lower.closedLow, upper.closedLow, low),
            highEnd = endAgrees(lower.closedHigh, upper.closedHigh, high);
  return lowEnd > 0 && highEnd > 0 && lowEnd + highEnd >= 3;  // one end at least seen whole
}

// The tests of OneSurfaceTests (above), inline: they run for every graph edge of a frame.
inline bool onOneSurface(const PointCloud& cloud, const RangeImage& image, const NeighbourAngles& angles,
                         RingRuns& runs, std::int32_t p, std::int32_t q, Direction d,
                         const OneSurfaceTests& tests) {
  double sine, cosine;
  angles.between(image, p, q, d, sine, cosine);
  const std::size_t a = std::size_t(p), b = std::size_t(q);
  if (depthClusteringJoins(image.range[a], image.range[b], sine, cosine, tests.tanTheta)) return true;
  if (d == kRight)
    return tests.collinear2 > 0 && ringNeighboursOnGrazingLine(cloud, image, p, q, tests.collinear2,
                                                               tests.spacingRatio, tests.eitherSide);
  if ((d != kUp && d != kDown) || tests.setback <= 0) return false;
  const std::int32_t lower = d == kUp ? p : q, upper = d == kUp ? q : p;
  return setBackAbove(runs.of(lower), image.range[std::size_t(lower)], runs.of(upper),
                      image.range[std::size_t(upper)], tests.setback, image.columns);
}

}  // namespace sieve

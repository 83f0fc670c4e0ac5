// Trees told apart at their stems (tree_separation.h, tree_stems.h; docs/ground.md, "Separating trees"), in
// three phases: the stems in a slice above the ground, the shortest paths from every stem through its
// segment's voxels, and the segment's voxels regrouped by the stem that reached them first.
#include "tree_stems.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>

#include "../core/union_find.h"

namespace sieve {

namespace {

constexpr std::int32_t kNone = -1;

bool keyLess(const VoxelKey& a, const VoxelKey& b) {
  if (a.x != b.x) return a.x < b.x;
  if (a.y != b.y) return a.y < b.y;
  return a.z < b.z;
}

// The voxel at key, or kNone (the voxels are sorted by key).
std::int32_t findVoxel(const std::vector<Voxel>& voxels, const VoxelKey& key) {
  auto it = std::lower_bound(voxels.begin(), voxels.end(), key,
                             [](const Voxel& v, const VoxelKey& k) { return keyLess(v.key, k); });
  if (it == voxels.end() || !(it->key == key)) return kNone;
  return std::int32_t(it - voxels.begin());
}

// Calls visit(neighbour, distance in voxels) for each object voxel within `link` voxels on every axis.
template <typename Visit>
void forEachNeighbour(const std::vector<Voxel>& voxels, const std::vector<std::uint32_t>& objectPoints,
                      std::uint32_t v, std::int32_t link, Visit&& visit) {
  const VoxelKey& k = voxels[v].key;
  for (std::int32_t dx = -link; dx <= link; ++dx)
    for (std::int32_t dy = -link; dy <= link; ++dy)
      for (std::int32_t dz = -link; dz <= link; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        const std::int32_t n = findVoxel(voxels, {k.x + dx, k.y + dy, k.z + dz});
        if (n == kNone || !objectPoints[std::size_t(n)]) continue;
        visit(std::uint32_t(n), std::sqrt(double(dx * dx + dy * dy + dz * dz)));
      }
}

struct Stem {
  std::uint32_t segmentRoot = 0;
  std::vector<std::uint32_t> voxels;
};

// Phase 1: the slice's voxels joined by adjacency; a cluster narrow on x and y, tall through most of the
// slice and holding enough points is a stem (a branch crossing the slice is short, a wall or a car is wide).
std::vector<Stem> findStems(const std::vector<Voxel>& voxels, const std::vector<std::uint32_t>& objectPoints,
                            const std::vector<float>& heightAboveGround, double resolution, std::int32_t link,
                            const TreeSeparationParams& params, std::vector<std::uint32_t>& parent) {
  std::vector<std::uint8_t> inSlice(voxels.size(), 0);
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    const float h = heightAboveGround[v];
    inSlice[v] = objectPoints[v] && std::isfinite(h) && h >= params.sliceLow && h <= params.sliceHigh;
  }
  std::vector<std::uint32_t> sliceParent;
  resetUnionFind(sliceParent, voxels.size());
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!inSlice[v]) continue;
    forEachNeighbour(voxels, objectPoints, v, link, [&](std::uint32_t n, double) {
      if (n > v && inSlice[n]) unite(sliceParent, v, n);
    });
  }
  struct Extent {
    std::int32_t lo[3] = {std::numeric_limits<std::int32_t>::max(), std::numeric_limits<std::int32_t>::max(),
                          std::numeric_limits<std::int32_t>::max()};
    std::int32_t hi[3] = {std::numeric_limits<std::int32_t>::min(), std::numeric_limits<std::int32_t>::min(),
                          std::numeric_limits<std::int32_t>::min()};
    std::size_t points = 0;
    std::vector<std::uint32_t> members;
  };
  std::map<std::uint32_t, Extent> clusters;  // by root: ordered, so the stems come in voxel order
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!inSlice[v]) continue;
    Extent& e = clusters[findRoot(sliceParent, v)];
    const std::int32_t key[3] = {voxels[v].key.x, voxels[v].key.y, voxels[v].key.z};
    for (int a = 0; a < 3; ++a) {
      e.lo[a] = std::min(e.lo[a], key[a]);
      e.hi[a] = std::max(e.hi[a], key[a]);
    }
    e.points += objectPoints[v];
    e.members.push_back(v);
  }
  std::vector<Stem> stems;
  for (auto& [root, e] : clusters) {
    const double width = double(std::max(e.hi[0] - e.lo[0], e.hi[1] - e.lo[1]) + 1) * resolution;
    const double tall = double(e.hi[2] - e.lo[2] + 1) * resolution;
    if (width > params.stemMaxWidth || tall < 0.5 * (params.sliceHigh - params.sliceLow) ||
        e.points < std::size_t(std::max(1, params.stemMinPoints)))
      continue;
    stems.push_back({findRoot(parent, root), std::move(e.members)});
  }
  return stems;
}

// Phase 2: Dijkstra from every stem of the segments that hold several at once, over the adjacency of their
// object voxels, edge length the distance between voxel centres; ties go to the lower voxel index, so the
// result does not depend on the heap's order. Returns per voxel the stem that reached it (kNone: none).
std::vector<std::int32_t> nearestStemAlongSegment(const std::vector<Voxel>& voxels,
                                                  const std::vector<std::uint32_t>& objectPoints,
                                                  const std::vector<Stem>& stems,
                                                  const std::vector<std::uint8_t>& split, std::int32_t link,
                                                  std::vector<std::uint32_t>& parent) {
  std::vector<double> distance(voxels.size(), std::numeric_limits<double>::infinity());
  std::vector<std::int32_t> stemOf(voxels.size(), kNone);
  using Entry = std::pair<double, std::uint32_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (std::size_t s = 0; s < stems.size(); ++s) {
    if (!split[s]) continue;
    for (std::uint32_t v : stems[s].voxels) {
      distance[v] = 0;
      stemOf[v] = std::int32_t(s);
      queue.push({0.0, v});
    }
  }
  while (!queue.empty()) {
    // Not a structured binding: the lambda below captures them (C++17 lambdas cannot capture bindings).
    const double d = queue.top().first;
    const std::uint32_t v = queue.top().second;
    queue.pop();
    if (d > distance[v]) continue;
    const std::uint32_t root = findRoot(parent, v);
    forEachNeighbour(voxels, objectPoints, v, link, [&](std::uint32_t n, double step) {
      const double through = d + step;
      if (through < distance[n] && findRoot(parent, n) == root) {
        distance[n] = through;
        stemOf[n] = stemOf[v];
        queue.push({through, n});
      }
    });
  }
  return stemOf;
}

// Per stem: whether its share (the voxels it reached) is as wide as a crown above the slice: twice the
// standard deviation of the share's voxel centres 1 m and more above the slice, across their narrower
// horizontal axis.
std::vector<std::uint8_t> stemsWithCrowns(const std::vector<Voxel>& voxels,
                                          const std::vector<float>& heightAboveGround,
                                          const std::vector<std::int32_t>& stemOf, std::size_t stemCount,
                                          double resolution, const TreeSeparationParams& params) {
  struct Moments {
    double n = 0, x = 0, y = 0, xx = 0, xy = 0, yy = 0;
  };
  std::vector<Moments> m(stemCount);
  for (std::size_t v = 0; v < voxels.size(); ++v) {
    if (stemOf[v] == kNone || !(heightAboveGround[v] >= params.sliceHigh + 1.0)) continue;
    Moments& s = m[std::size_t(stemOf[v])];
    const double x = voxels[v].key.x, y = voxels[v].key.y;
    s.n += 1;
    s.x += x;
    s.y += y;
    s.xx += x * x;
    s.xy += x * y;
    s.yy += y * y;
  }
  std::vector<std::uint8_t> crowned(stemCount, 0);
  for (std::size_t k = 0; k < stemCount; ++k) {
    const Moments& s = m[k];
    if (s.n < 3) continue;
    const double mx = s.x / s.n, my = s.y / s.n;
    const double a = s.xx / s.n - mx * mx, b = s.xy / s.n - mx * my, c = s.yy / s.n - my * my;
    const double smaller = 0.5 * (a + c) - std::sqrt(0.25 * (a - c) * (a - c) + b * b);  // voxels^2
    crowned[k] = 2.0 * std::sqrt(std::max(0.0, smaller)) >= params.crownMinWidth / resolution;
  }
  return crowned;
}

// Per voxel the stem whose tree it belongs to: its share in a split segment, or the one stem of its segment.
std::vector<std::int32_t> treeOfEachVoxel(const std::vector<Voxel>& voxels,
                                          const std::vector<std::uint32_t>& objectPoints,
                                          const std::vector<Stem>& stems,
                                          const std::vector<std::uint8_t>& active,
                                          const std::vector<std::uint8_t>& split,
                                          const std::vector<std::int32_t>& stemOf,
                                          std::vector<std::uint32_t>& parent) {
  std::map<std::uint32_t, std::int32_t> soleStem;  // segment root -> its one stem
  for (std::size_t s = 0; s < stems.size(); ++s)
    if (active[s] && !split[s]) soleStem.emplace(stems[s].segmentRoot, std::int32_t(s));
  std::vector<std::int32_t> treeOf(voxels.size(), kNone);
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!objectPoints[v]) continue;
    if (stemOf[v] != kNone) {
      treeOf[v] = stemOf[v];
      continue;
    }
    const auto it = soleStem.find(findRoot(parent, v));
    if (it != soleStem.end()) treeOf[v] = it->second;
  }
  return treeOf;
}

// Phase 3: every voxel of a split segment points at the first voxel of its stem's share (or of the share no
// stem reached), so each share is a component whose root comes first, as numberSegments expects.
void regroupShares(const std::vector<Voxel>& voxels, const std::vector<std::uint32_t>& objectPoints,
                   const std::vector<std::int32_t>& stemOf,
                   const std::map<std::uint32_t, std::size_t>& stemsOfSegment,
                   std::vector<std::uint32_t>& parent, TreeSeparationStats& stats) {
  std::vector<std::uint32_t> segmentOf(voxels.size(), 0);
  std::vector<std::uint8_t> inSplit(voxels.size(), 0);
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!objectPoints[v]) continue;
    segmentOf[v] = findRoot(parent, v);
    const auto it = stemsOfSegment.find(segmentOf[v]);
    inSplit[v] = it != stemsOfSegment.end() && it->second > 1;
  }
  std::map<std::uint32_t, std::uint32_t> firstOfStem, firstUnreached;  // stem / segment root -> first voxel
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!inSplit[v]) continue;
    if (stemOf[v] == kNone) {
      ++stats.unreachedVoxels;
      firstUnreached.emplace(segmentOf[v], v);
    } else {
      firstOfStem.emplace(std::uint32_t(stemOf[v]), v);
    }
  }
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!inSplit[v]) continue;
    parent[v] = stemOf[v] == kNone ? firstUnreached[segmentOf[v]] : firstOfStem[std::uint32_t(stemOf[v])];
  }
}

// Phase 4: crowns apart from their stem. A segment with no stem that floats wholly above the slice (a piece
// of crown that voxel adjacency left apart: a far tree seen between nearer stems) joins the tree of the
// crowned stem nearest to it horizontally, centroid to stem, within crown-reach. Returns the pieces joined.
std::size_t attachCrownFragments(const std::vector<Voxel>& voxels,
                                 const std::vector<std::uint32_t>& objectPoints,
                                 const std::vector<float>& heightAboveGround, const std::vector<Stem>& stems,
                                 const std::vector<std::uint8_t>& crowned,
                                 const std::vector<std::int32_t>& treeOf, double resolution,
                                 const TreeSeparationParams& params, std::vector<std::uint32_t>& parent) {
  if (params.crownReach <= 0) return 0;
  struct Place {
    double x = 0, y = 0, count = 0;
  };
  std::vector<Place> stemPlace(stems.size());
  for (std::size_t s = 0; s < stems.size(); ++s)
    for (const std::uint32_t v : stems[s].voxels) {
      stemPlace[s].x += voxels[v].key.x + 0.5;
      stemPlace[s].y += voxels[v].key.y + 0.5;
      ++stemPlace[s].count;
    }
  struct Piece {
    Place place;
    bool floating = true, tree = false;
  };
  std::map<std::uint32_t, Piece> pieces;  // by root, in voxel order
  for (std::uint32_t v = 0; v < voxels.size(); ++v) {
    if (!objectPoints[v]) continue;
    Piece& piece = pieces[findRoot(parent, v)];
    piece.place.x += voxels[v].key.x + 0.5;
    piece.place.y += voxels[v].key.y + 0.5;
    ++piece.place.count;
    piece.floating = piece.floating && heightAboveGround[v] >= params.sliceHigh;
    piece.tree = piece.tree || treeOf[v] != kNone;
  }
  const double reach = params.crownReach / resolution;  // voxels
  std::size_t attached = 0;
  for (const auto& [root, piece] : pieces) {
    if (!piece.floating || piece.tree) continue;
    const double x = piece.place.x / piece.place.count, y = piece.place.y / piece.place.count;
    std::int32_t nearest = kNone;
    double best = reach;
    for (std::size_t s = 0; s < stems.size(); ++s) {
      if (!crowned[s]) continue;
      const double d =
          std::hypot(stemPlace[s].x / stemPlace[s].count - x, stemPlace[s].y / stemPlace[s].count - y);
      if (d <= best) {
        best = d;
        nearest = std::int32_t(s);
      }
    }
    if (nearest == kNone) continue;
    unite(parent, root, stems[std::size_t(nearest)].voxels.front());
    ++attached;
  }
  return attached;
}

}  // namespace

TreeSeparationStats separateTreesAtStems(const std::vector<Voxel>& voxels,
                                         const std::vector<std::uint32_t>& objectPoints,
                                         const std::vector<float>& heightAboveGround, double resolution,
                                         int linkRadius, const TreeSeparationParams& params,
                                         std::vector<std::uint32_t>& parent) {
  TreeSeparationStats stats;
  const std::int32_t link = std::max(1, linkRadius);
  const std::vector<Stem> stems =
      findStems(voxels, objectPoints, heightAboveGround, resolution, link, params, parent);
  // A segment splits when it holds several stems with crowns: the shares are found, the stems whose share has
  // no crown dropped (their voxels go to the others), and again until every stem left has its crown.
  std::vector<std::uint8_t> active(stems.size(), 1), split(stems.size(), 0);
  std::map<std::uint32_t, std::size_t> stemsOfSegment;
  std::vector<std::int32_t> stemOf;
  for (bool dropped = true; dropped;) {
    stemsOfSegment.clear();
    for (std::size_t s = 0; s < stems.size(); ++s) stemsOfSegment[stems[s].segmentRoot] += active[s];
    for (std::size_t s = 0; s < stems.size(); ++s)
      split[s] = active[s] && stemsOfSegment[stems[s].segmentRoot] > 1;
    if (std::find(split.begin(), split.end(), 1) == split.end()) {
      stemOf.assign(voxels.size(), kNone);
      break;
    }
    stemOf = nearestStemAlongSegment(voxels, objectPoints, stems, split, link, parent);
    const auto crowned = stemsWithCrowns(voxels, heightAboveGround, stemOf, stems.size(), resolution, params);
    dropped = false;
    for (std::size_t s = 0; s < stems.size(); ++s)
      if (split[s] && !crowned[s]) {
        active[s] = 0;
        dropped = true;
      }
  }
  for (std::size_t s = 0; s < stems.size(); ++s) stats.stems += split[s];
  for (const auto& [root, count] : stemsOfSegment) stats.segmentsSplit += count > 1;
  const std::vector<std::int32_t> treeOf =
      treeOfEachVoxel(voxels, objectPoints, stems, active, split, stemOf, parent);
  const std::vector<std::uint8_t> crowned =
      stemsWithCrowns(voxels, heightAboveGround, treeOf, stems.size(), resolution, params);
  if (stats.segmentsSplit > 0) regroupShares(voxels, objectPoints, stemOf, stemsOfSegment, parent, stats);
  stats.fragmentsAttached = attachCrownFragments(voxels, objectPoints, heightAboveGround, stems, crowned,
                                                 treeOf, resolution, params, parent);
  return stats;
}

}  // namespace sieve

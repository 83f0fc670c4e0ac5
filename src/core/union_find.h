// Union-find over indices 0..n-1 in a caller-owned parent array (reused across frames), with path halving.
// Unions keep the smaller index as the root, so a component's root is its first member: ids numbered by first
// appearance follow from it without sorting.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace sieve {

// parent becomes 0, 1, ..., n - 1 (every index its own component).
inline void resetUnionFind(std::vector<std::uint32_t>& parent, std::size_t n) {
  parent.resize(n);
  for (std::size_t i = 0; i < n; ++i) parent[i] = std::uint32_t(i);
}

inline std::uint32_t findRoot(std::vector<std::uint32_t>& parent, std::uint32_t a) {
  while (parent[a] != a) {
    parent[a] = parent[parent[a]];
    a = parent[a];
  }
  return a;
}

inline void unite(std::vector<std::uint32_t>& parent, std::uint32_t a, std::uint32_t b) {
  a = findRoot(parent, a);
  b = findRoot(parent, b);
  if (a != b) parent[std::max(a, b)] = std::min(a, b);
}

}  // namespace sieve

// The cloth simulation filter (Zhang et al. 2016), from the paper. Heights here are of the cloud turned
// upside down (h = -z), so the cloth falls onto the ground from above and vegetation lies in pits beneath it.
#include "cloth_simulation_filter.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sieve::peers {

namespace {
constexpr double kGravity = 0.2;                // per step², the paper's implementation
constexpr double kDamping = 0.01;               // of the Verlet velocity
constexpr double kSettledDisplacement = 0.005;  // m: the cloth has settled when no particle moves more

// Breadth-first over the 4-neighbours of a width x height grid from the particles on `queue`: take(from, to)
// returns whether the step is taken (and takes it), and a taken particle spreads in turn.
template <typename Take>
void spread(std::vector<std::size_t>& queue, int width, int height, Take take) {
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::size_t k = queue[head];
    const int i = int(k % std::size_t(width)), j = int(k / std::size_t(width));
    const int di[4] = {-1, 1, 0, 0}, dj[4] = {0, 0, -1, 1};
    for (int d = 0; d < 4; ++d) {
      const int a = i + di[d], b = j + dj[d];
      if (a < 0 || b < 0 || a >= width || b >= height) continue;
      const std::size_t other = std::size_t(b) * std::size_t(width) + std::size_t(a);
      if (take(k, other)) queue.push_back(other);
    }
  }
}
}  // namespace

ClothResult clothSimulationFilter(const PointCloud& cloud, const ClothParams& params) {
  ClothResult result;
  result.ground.assign(cloud.size(), 0);
  if (cloud.empty()) return result;
  double minX = 1e300, minY = 1e300, maxX = -1e300, maxY = -1e300, maxH = -1e300;
  for (const auto& p : cloud.points) {
    if (!isValidPoint(p)) continue;
    minX = std::min(minX, double(p.x));
    maxX = std::max(maxX, double(p.x));
    minY = std::min(minY, double(p.y));
    maxY = std::max(maxY, double(p.y));
    maxH = std::max(maxH, -double(p.z));
  }
  if (maxX < minX) return result;
  const double res = params.clothResolution;
  // Particles on a grid one cell beyond the cloud on each side.
  const double originX = minX - res, originY = minY - res;
  const int width = int(std::ceil((maxX - originX) / res)) + 2,
            height = int(std::ceil((maxY - originY) / res)) + 2;
  const std::size_t count = std::size_t(width) * std::size_t(height);
  // Intersection height values: per particle the highest inverted point (the lowest return) nearest to it;
  // particles without a point take the nearest particle's that has one (paper §2.3).
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  std::vector<double> surface(count, kNone);
  auto nearestParticle = [&](const Point3f& p) {
    const int i = std::clamp(int(std::lround((p.x - originX) / res)), 0, width - 1);
    const int j = std::clamp(int(std::lround((p.y - originY) / res)), 0, height - 1);
    return std::size_t(j) * std::size_t(width) + std::size_t(i);
  };
  for (const auto& p : cloud.points)
    if (isValidPoint(p)) {
      double& s = surface[nearestParticle(p)];
      s = std::max(s, -double(p.z));
    }
  {
    std::vector<std::size_t> queue;
    for (std::size_t k = 0; k < count; ++k)
      if (surface[k] != kNone) queue.push_back(k);
    spread(queue, width, height, [&](std::size_t from, std::size_t to) {
      if (surface[to] != kNone) return false;
      surface[to] = surface[from];
      return true;
    });
  }
  // The cloth starts above everything and falls (Verlet integration, paper eq. 2); internal springs between
  // 4-neighbours pull a movable particle toward its neighbour's height, rigidness times halving the
  // remaining difference (paper eq. 3); a particle reaching the surface stops there for good.
  std::vector<double> h(count, maxH + 1.0), previous(count, maxH + 1.0);
  std::vector<std::uint8_t> movable(count, 1);
  const double shrink = 1.0 - std::pow(0.5, params.rigidness);  // of the difference, over rigidness halvings
  const double step2 = params.timeStep * params.timeStep;
  for (int iteration = 0; iteration < params.maxIterations; ++iteration) {
    result.iterations = iteration + 1;
    for (std::size_t k = 0; k < count; ++k) {
      if (!movable[k]) continue;
      const double now = h[k];
      h[k] = now + (now - previous[k]) * (1.0 - kDamping) - kGravity * step2;
      previous[k] = now;
    }
    auto spring = [&](std::size_t a, std::size_t b) {
      const double difference = h[b] - h[a];
      if (movable[a] && movable[b]) {
        h[a] += 0.5 * shrink * difference;
        h[b] -= 0.5 * shrink * difference;
      } else if (movable[a]) {
        h[a] += shrink * difference;
      } else if (movable[b]) {
        h[b] -= shrink * difference;
      }
    };
    for (int j = 0; j < height; ++j)
      for (int i = 0; i < width; ++i) {
        const std::size_t k = std::size_t(j) * std::size_t(width) + std::size_t(i);
        if (i + 1 < width) spring(k, k + 1);
        if (j + 1 < height) spring(k, k + std::size_t(width));
      }
    double largest = 0;
    for (std::size_t k = 0; k < count; ++k) {
      if (!movable[k]) continue;
      if (h[k] <= surface[k]) {
        h[k] = surface[k];
        movable[k] = 0;
      }
      largest = std::max(largest, std::abs(h[k] - previous[k]));
    }
    if (largest < kSettledDisplacement && iteration > 0) break;
  }
  if (params.slopeSmoothing) {
    // Paper §2.4: on steep slopes the cloth hangs above the ground between fixed particles; a movable
    // particle beside a fixed one, within classThreshold of its surface, is moved onto it (and so on
    // outward).
    std::vector<std::size_t> queue;
    for (std::size_t k = 0; k < count; ++k)
      if (!movable[k]) queue.push_back(k);
    spread(queue, width, height, [&](std::size_t, std::size_t to) {
      if (!movable[to] || std::abs(h[to] - surface[to]) >= params.classThreshold) return false;
      h[to] = surface[to];
      movable[to] = 0;
      return true;
    });
  }
  // Ground: points within classThreshold of the cloth, bilinearly interpolated at the point.
  for (std::size_t n = 0; n < cloud.size(); ++n) {
    const Point3f& p = cloud.points[n];
    if (!isValidPoint(p)) continue;
    const double fx = (p.x - originX) / res, fy = (p.y - originY) / res;
    const int i = std::clamp(int(std::floor(fx)), 0, width - 2),
              j = std::clamp(int(std::floor(fy)), 0, height - 2);
    const double u = std::clamp(fx - i, 0.0, 1.0), v = std::clamp(fy - j, 0.0, 1.0);
    const std::size_t k = std::size_t(j) * std::size_t(width) + std::size_t(i);
    const double cloth = (1 - u) * (1 - v) * h[k] + u * (1 - v) * h[k + 1] +
                         (1 - u) * v * h[k + std::size_t(width)] + u * v * h[k + std::size_t(width) + 1];
    result.ground[n] = std::abs(-double(p.z) - cloth) < params.classThreshold;
  }
  return result;
}

}  // namespace sieve::peers

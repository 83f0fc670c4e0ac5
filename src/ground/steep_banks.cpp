// Ours, after stage 4: steep banks. Terrain steeper than gradient-threshold between two stretches of ground
// (the sides of a ditch, an embankment) is ground the gradient test cannot keep: on simulated VLP-16 rural
// frames the 30-40 deg banks of the roadside ditches, 5 m from the sensor, were 1,000-1,200 missed points a
// frame. Each column of the image is walked bottom up; between two ground returns at most bank-max-rings
// non-ground returns join the ground when the chain from the lower ground return through them to the upper
// one is a 2.5D valley side:
// - each return lies farther from the sensor horizontally than the one below it (a face stands still or, an
//   overhang, comes nearer; see far-seed-slope in region_growing.cpp for why terrain must recede);
// - each step rises or falls at most bank-max-slope (a car's side, a wall, a trunk are vertical);
// - the chain never rises and then falls (a bump is an object on the ground; a ditch falls, then rises).
#include <cmath>

#include "../core/angles.h"
#include "range_ground.h"
#include "range_ground_workspace.h"

namespace sieve {

void RangeGroundSegmenter::joinSteepBanks(const PointCloud& cloud) {
  const int rings = w_->image.rings, columns = w_->image.columns;
  const float slope = float(std::tan(params_.bankMaxSlopeDeg * kPi / 180.0));
  const float slope2 = slope * slope;
  constexpr float kMinRecession = 0.02f;  // m: farther than the return below by this, beyond range noise
  constexpr float kLevel = 0.03f;         // m: steps within this count as neither rising nor falling
  const std::size_t maxMiddle = std::size_t(params_.bankMaxRings);
  const Point3f* points = cloud.points.data();
  std::vector<std::int32_t>& middle = w_->bankChain;
  for (int c = 0; c < columns; ++c) {
    std::int32_t lower = -1;  // the last ground return below, -1 when none within reach
    middle.clear();
    for (int r = 0; r < rings; ++r) {
      const std::int32_t p = w_->image.cellPoint[std::size_t(r) * std::size_t(columns) + std::size_t(c)];
      if (p < 0) continue;
      if (!w_->ground[std::size_t(p)]) {
        if (lower < 0) continue;
        middle.push_back(p);
        if (middle.size() > maxMiddle) {
          lower = -1;
          middle.clear();
        }
        continue;
      }
      if (lower >= 0 && !middle.empty()) {
        bool valleySide = true;
        int trend = 0;  // -1 falling, 1 rising: the last step that did either
        std::int32_t a = lower;
        for (std::size_t k = 0; k <= middle.size() && valleySide; ++k) {
          const std::int32_t b = k < middle.size() ? middle[k] : p;
          const float dx = points[b].x - points[a].x, dy = points[b].y - points[a].y,
                      dz = points[b].z - points[a].z;
          const int step = dz > kLevel ? 1 : dz < -kLevel ? -1 : 0;
          valleySide = w_->horizontal[std::size_t(b)] > w_->horizontal[std::size_t(a)] + kMinRecession &&
                       dz * dz <= slope2 * (dx * dx + dy * dy) && !(step < 0 && trend > 0);
          if (step != 0) trend = step;
          a = b;
        }
        if (valleySide)
          for (const std::int32_t m : middle) w_->ground[std::size_t(m)] = 1;
        stats_.joinedByBanks += valleySide ? middle.size() : 0;
      }
      lower = p;
      middle.clear();
    }
  }
}

}  // namespace sieve

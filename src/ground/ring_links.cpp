#include "ring_links.h"

#include <cmath>

#include "depth_clustering.h"

namespace sieve {

void findRingLinks(const PointCloud& cloud, const ScanOrganisation& organisation, const SensorModel& sensor,
                   const RingLinkParams& params, RingLinkScratch& scratch,
                   std::vector<std::pair<std::uint32_t, std::uint32_t>>& links) {
  if (params.distance <= 0 || organisation.rings <= 0) return;
  markUsablePoints(cloud, sensor, scratch.usable);
  buildRangeImage(cloud, organisation, scratch.usable, sensor, params.image, scratch.image);
  const RangeImage& image = scratch.image;
  scratch.angles.compute(image, sensor, params.image.maxColumnGap);
  const double tanTheta = std::tan(params.angleDeg * 3.14159265358979323846 / 180.0);
  const float distance2 = float(params.distance * params.distance);
  const std::size_t n = cloud.size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::int32_t p = std::int32_t(i);
    if (!image.holds(p)) continue;
    // Left edges are the right edges reversed (buildRangeImage sets the two together): right, down, up.
    for (int d = kRight; d < 4; ++d) {
      const std::int32_t q = image.neighbourOf(p, Direction(d));
      if (q < 0) continue;
      const Point3f &a = cloud.points[i], &b = cloud.points[std::size_t(q)];
      const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
      if (dx * dx + dy * dy + dz * dz >= distance2) continue;
      double sine, cosine;
      scratch.angles.between(image, p, q, Direction(d), sine, cosine);
      if (depthClusteringJoins(image.range[i], image.range[std::size_t(q)], sine, cosine, tanTheta))
        links.emplace_back(std::uint32_t(p), std::uint32_t(q));
    }
  }
}

}  // namespace sieve

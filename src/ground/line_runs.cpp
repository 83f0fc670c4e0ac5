// The ring runs of a range image (line_runs.h).
#include "line_runs.h"

#include <cmath>

#include "depth_clustering.h"

namespace sieve {

void findRingRuns(const RangeImage& image, int maxColumnGap, double tanTheta, std::vector<LineRun>& runs,
                  std::vector<int>& held) {
  runs.assign(image.pointCell.size(), LineRun{});
  const int columns = image.columns;
  for (int ring = 0; ring < image.rings; ++ring) {
    const std::int32_t* row = &image.cellPoint[std::size_t(ring) * std::size_t(columns)];
    held.clear();
    for (int c = 0; c < columns; ++c)
      if (row[c] >= 0) held.push_back(c);
    auto point = [&](int k) { return std::size_t(row[held[std::size_t(k)]]); };
    auto range = [&](int k) { return image.range[point(k)]; };
    findLineRuns(
        int(held.size()), columns, maxColumnGap + 1, [&](int k) { return held[std::size_t(k)]; }, range,
        [&](int a, int b, int gap) {
          const double alpha = gap * image.azimuthStep;
          return gap > 0 && gap <= maxColumnGap + 1 &&
                 depthClusteringJoins(range(a), range(b), std::sin(alpha), std::cos(alpha), tanTheta);
        },
        [&](int k, const LineRun& run) { runs[point(k)] = run; });
  }
}

}  // namespace sieve

#include "range_image.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "../core/angles.h"

namespace sieve {

namespace {
// The range image works in float: pi as a float (3.14159265358979f, the same value).
constexpr float kPiF = float(kPi);
}  // namespace

float fastAtan2(float y, float x) {
  // Octant reduction plus a degree-7 odd minimax polynomial for atan on [0, 1] (max error ~2e-4 rad, a tenth
  // of a KITTI column).
  const float ax = std::abs(x), ay = std::abs(y);
  const float mx = std::max(ax, ay), mn = std::min(ax, ay);
  if (mx == 0.0f) return 0.0f;
  const float a = mn / mx;
  const float s = a * a;
  float r = ((-0.0464964749f * s + 0.15931422f) * s - 0.327622764f) * s * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = kPiF - r;
  if (y < 0) r = -r;
  return r;
}

void markUsablePoints(const PointCloud& cloud, const SensorModel& sensor, std::vector<std::uint8_t>& usable,
                      std::vector<float>* horizontal) {
  const std::size_t n = cloud.size();
  usable.assign(n, 0);
  if (horizontal) horizontal->assign(n, 0.0f);
  const float ox = float(sensor.extrinsicTranslation[0]), oy = float(sensor.extrinsicTranslation[1]),
              oz = float(sensor.extrinsicTranslation[2]);
  const float minRange2 = float(sensor.minRange * sensor.minRange);
  for (std::size_t i = 0; i < n; ++i) {
    const Point3f& p = cloud.points[i];
    if (!isValidPoint(p)) continue;
    const float x = p.x - ox, y = p.y - oy, z = p.z - oz;
    if (horizontal) (*horizontal)[i] = std::sqrt(x * x + y * y);
    if (x * x + y * y + z * z < minRange2) continue;
    if (sensor.hasSelfHitBox && p.x >= sensor.selfHitMin[0] && p.x <= sensor.selfHitMax[0] &&
        p.y >= sensor.selfHitMin[1] && p.y <= sensor.selfHitMax[1] && p.z >= sensor.selfHitMin[2] &&
        p.z <= sensor.selfHitMax[2])
      continue;
    usable[i] = 1;
  }
}

void NeighbourAngles::compute(const RangeImage& image, const SensorModel& sensor, int maxColumnGap) {
  const int rings = image.rings;
  const bool beams = int(sensor.elevationDeg.size()) == rings;
  auto elevation = [&](int r) {
    return (beams ? sensor.elevationDeg[std::size_t(r)] : -25.0 + 40.0 * r / std::max(1, rings - 1)) *
           double(kPiF) / 180.0;
  };
  sinUp.assign(std::size_t(std::max(1, rings)), 0.0);
  cosUp.assign(std::size_t(std::max(1, rings)), 1.0);
  for (int r = 0; r + 1 < rings; ++r) {
    const double alpha = std::abs(elevation(r + 1) - elevation(r));
    sinUp[std::size_t(r)] = std::sin(alpha);
    cosUp[std::size_t(r)] = std::cos(alpha);
  }
  const int gaps = std::max(1, maxColumnGap);
  sinAlong.assign(std::size_t(gaps) + 1, 0.0);
  cosAlong.assign(std::size_t(gaps) + 1, 1.0);
  for (int gap = 1; gap <= gaps; ++gap) {
    sinAlong[std::size_t(gap)] = std::sin(gap * image.azimuthStep);
    cosAlong[std::size_t(gap)] = std::cos(gap * image.azimuthStep);
  }
}

void NeighbourAngles::between(const RangeImage& image, std::int32_t p, std::int32_t q, Direction d,
                              double& sine, double& cosine) const {
  if (d == kLeft || d == kRight) {
    int gap = std::abs(int(image.pointColumn[std::size_t(p)]) - int(image.pointColumn[std::size_t(q)]));
    gap = std::clamp(std::min(gap, image.columns - gap), 1, int(sinAlong.size()) - 1);
    sine = sinAlong[std::size_t(gap)];
    cosine = cosAlong[std::size_t(gap)];
    return;
  }
  const std::size_t lower = std::min(image.pointRing[std::size_t(p)], image.pointRing[std::size_t(q)]);
  sine = sinUp[lower];
  cosine = cosUp[lower];
}

double medianAzimuthStep(const std::vector<float>& azimuth, const std::vector<std::uint16_t>& ring,
                         const std::vector<std::uint8_t>& usable) {
  std::vector<float> last, steps;
  return medianAzimuthStep(azimuth, ring, usable, last, steps);
}

double medianAzimuthStep(const std::vector<float>& azimuth, const std::vector<std::uint16_t>& ring,
                         const std::vector<std::uint8_t>& usable, std::vector<float>& last,
                         std::vector<float>& steps) {
  const std::size_t n = azimuth.size();
  std::uint16_t maxRing = 0;
  for (std::size_t i = 0; i < n; ++i)
    if (usable[i]) maxRing = std::max(maxRing, ring[i]);
  last.assign(std::size_t(maxRing) + 1, 1e9f);
  steps.clear();
  // About 20,000 samples are plenty for a median.
  const std::size_t stride = std::max<std::size_t>(1, n / 20000);
  std::size_t sinceSample = stride - 1;  // i % stride without a division per point
  for (std::size_t i = 0; i < n; ++i) {
    sinceSample = sinceSample + 1 == stride ? 0 : sinceSample + 1;
    if (!usable[i]) continue;
    float& previous = last[ring[i]];
    if (previous < 1e8f && sinceSample == 0) {
      float d = std::abs(azimuth[i] - previous);
      if (d > kPiF) d = 2 * kPiF - d;
      if (d > 1e-5f && d < 0.05f) steps.push_back(d);
    }
    previous = azimuth[i];
  }
  if (steps.empty()) return 0.0;
  std::nth_element(steps.begin(), steps.begin() + long(steps.size() / 2), steps.end());
  return steps[steps.size() / 2];
}

std::vector<std::uint32_t> repairReversedLines(const PointCloud& cloud,
                                               const std::vector<std::size_t>& lineStarts,
                                               double reversalThreshold, std::size_t& reversedLines) {
  const std::size_t n = cloud.size();
  std::vector<std::uint32_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = std::uint32_t(i);
  reversedLines = 0;
  auto distance = [&](std::size_t a, std::size_t b) {
    const Point3f &p = cloud.points[a], &q = cloud.points[b];
    return std::sqrt((p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) + (p.z - q.z) * (p.z - q.z));
  };
  // The first valid point of a stored line (in the order chosen so far) and its last.
  auto firstValid = [&](std::size_t begin, std::size_t end, bool fromEnd) -> long {
    for (std::size_t k = 0; k < end - begin; ++k) {
      const std::size_t at = fromEnd ? end - 1 - k : begin + k;
      if (isValidPoint(cloud.points[order[at]])) return long(order[at]);
    }
    return -1;
  };
  for (std::size_t line = 1; line < lineStarts.size(); ++line) {
    const std::size_t prevBegin = lineStarts[line - 1], begin = lineStarts[line];
    const std::size_t end = line + 1 < lineStarts.size() ? lineStarts[line + 1] : n;
    const long prevFirst = firstValid(prevBegin, begin, false);
    const long first = firstValid(begin, end, false), last = firstValid(begin, end, true);
    if (prevFirst < 0 || first < 0 || last < 0 || first == last) continue;
    const double toFirst = distance(std::size_t(prevFirst), std::size_t(first));
    const double toLast = distance(std::size_t(prevFirst), std::size_t(last));
    if (toFirst - toLast > reversalThreshold) {
      std::reverse(order.begin() + long(begin), order.begin() + long(end));
      ++reversedLines;
    }
  }
  return order;
}

namespace {

// The image's columns and azimuth step (rad): organised clouds keep their own; otherwise the step is measured
// from the data as the median step between consecutive points of a ring (docs/ground.md "Stages": the column
// count is not a model constant), the points' sensor-frame azimuths kept in image.azimuth.
void measureColumns(const PointCloud& cloud, const ScanOrganisation& organisation,
                    const std::vector<std::uint8_t>& usable, const SensorModel& sensor, RangeImage& image,
                    int& columns, double& step) {
  const std::size_t n = cloud.size();
  if (organisation.organised) {
    columns = int(organisation.width);
    step = 2.0 * kPiF / columns;
  } else {
    image.azimuth.resize(n);
    const float sx = float(sensor.extrinsicTranslation[0]), sy = float(sensor.extrinsicTranslation[1]);
    for (std::size_t i = 0; i < n; ++i)
      if (usable[i])
        image.azimuth[i] = fastAtan2(cloud.points[i].y - sy, cloud.points[i].x - sx);  // sensor frame
    step = medianAzimuthStep(image.azimuth, organisation.ring, usable, image.lastScratch, image.stepScratch);
    if (step <= 0) step = 2.0 * kPiF / 1024;
    columns = std::max(16, int(std::lround(2.0 * kPiF / step)));
    step = 2.0 * kPiF / columns;
  }
}

// Each usable point into its cell (its ring, its column), the nearest return keeping a cell shared.
void binPoints(const PointCloud& cloud, const ScanOrganisation& organisation,
               const std::vector<std::uint8_t>& usable, const SensorModel& sensor, RangeImage& image) {
  const std::size_t n = cloud.size();
  const int columns = image.columns;
  const double step = image.azimuthStep;
  // Azimuths in the sensor frame: undo the extrinsic translation (rotation about z is irrelevant to binning).
  const float ox = float(sensor.extrinsicTranslation[0]), oy = float(sensor.extrinsicTranslation[1]),
              oz = float(sensor.extrinsicTranslation[2]);
  const float inverseStep = float(1.0 / step);
  for (std::size_t i = 0; i < n; ++i) {
    if (!usable[i]) continue;
    const Point3f& p = cloud.points[i];
    const float x = p.x - ox, y = p.y - oy, z = p.z - oz;
    const float r = std::sqrt(x * x + y * y + z * z);
    image.range[i] = r;
    int column;
    if (organisation.organised) {
      column = int(i % organisation.width);
    } else {
      float az = image.azimuth[i];
      if (az < 0) az += 2 * kPiF;
      column = int(az * inverseStep);
      if (column >= columns) column -= columns;
    }
    const std::int32_t cell = std::int32_t(organisation.ring[i]) * columns + column;
    std::int32_t& slot = image.cellPoint[std::size_t(cell)];
    image.pointCell[i] = cell;
    image.pointRing[i] = organisation.ring[i];
    image.pointColumn[i] = std::uint16_t(column);
    if (slot >= 0) {
      ++image.collisions;
      // Keep the nearest return in the cell; the other keeps its cell index but is not the cell's point.
      if (image.range[std::size_t(slot)] <= r) continue;
    }
    slot = std::int32_t(i);
  }
}

// The cells' coordinates and edge limits, read in order by the linking below. Edges are kept only when
// shorter than the range-adaptive limit max-edge-length + max-edge-growth * range of the nearer end; the
// limit grows with range, so an edge's limit is the smaller of its ends' own limits, computed once per cell.
void fillCells(const PointCloud& cloud, const RangeImageParams& params, RangeImage& image) {
  const int rings = image.rings, columns = image.columns;
  const std::size_t cells = std::size_t(rings) * std::size_t(columns);
  image.cellX.resize(cells);
  image.cellY.resize(cells);
  image.cellZ.resize(cells);
  image.cellLimit.resize(cells);
  for (std::size_t cell = 0; cell < cells; ++cell) {
    const std::int32_t p = image.cellPoint[cell];
    if (p < 0) continue;
    const Point3f& q = cloud.points[std::size_t(p)];
    image.cellX[cell] = q.x;
    image.cellY[cell] = q.y;
    image.cellZ[cell] = q.z;
    image.cellLimit[cell] = float(params.maxEdgeLength + params.maxEdgeGrowth * image.range[std::size_t(p)]);
  }
}

// The four neighbours of every cell's point: along its ring and across the rings, within the edge limits.
void linkNeighbours(const SensorModel& sensor, const RangeImageParams& params, RangeImage& image) {
  const int rings = image.rings, columns = image.columns;
  const bool limitGrows = params.maxEdgeGrowth >= 0;
  const float* cx = image.cellX.data();
  const float* cy = image.cellY.data();
  const float* cz = image.cellZ.data();
  const float* cellLimit = image.cellLimit.data();
  auto linked = [&](std::size_t a, std::size_t b) {
    const float dx = cx[a] - cx[b], dy = cy[a] - cy[b], dz = cz[a] - cz[b];
    const float limit =
        limitGrows ? std::min(cellLimit[a], cellLimit[b]) : std::max(cellLimit[a], cellLimit[b]);
    return dx * dx + dy * dy + dz * dz < limit * limit;
  };
  const std::int32_t* cellPoint = image.cellPoint.data();
  std::int32_t* neighbour = image.neighbour.data();
  // Across the rings on flat ground (ours, ring-spacing-factor): a return at range r on a beam at elevation
  // theta below the horizon lies r sin|theta| below the sensor; the next beam up, at theta', meets that level
  // r sin|theta| / tan|theta'| - r cos theta farther out. Beams far apart (a VLP-32C's lowest, 9 deg) leave
  // rings on flat ground farther apart than the range-adaptive limit; the up edge may then reach this times
  // ring-spacing-factor.
  const bool ringGeometry = params.ringSpacingFactor > 0 && int(sensor.elevationDeg.size()) == rings;
  auto upLimit = [&](int ring, std::int32_t p) -> float {
    if (!ringGeometry || ring + 1 >= rings) return 0.0f;
    const double low = -sensor.elevationDeg[std::size_t(ring)] * kPiF / 180,
                 high = -sensor.elevationDeg[std::size_t(ring) + 1] * kPiF / 180;
    if (high < 0.5 * kPiF / 180 || low <= high) return 0.0f;  // the next beam does not meet the ground
    const double r = image.range[std::size_t(p)];
    return float(params.ringSpacingFactor * (r * std::sin(low) / std::tan(high) - r * std::cos(low)));
  };
  // A ring edge reaches round the turn at most (an organised cloud only a few columns wide).
  const int columnGapLimit = std::min(params.maxColumnGap, columns - 1);
  for (int ring = 0; ring < rings; ++ring) {
    const std::size_t rowStart = std::size_t(ring) * std::size_t(columns);
    for (int column = 0; column < columns; ++column) {
      const std::size_t cell = rowStart + std::size_t(column);
      const std::int32_t p = cellPoint[cell];
      if (p < 0) continue;
      std::int32_t* out = &neighbour[std::size_t(p) * 4];
      // Along the ring: the next return within max-column-gap columns; the edge serves both ways (the
      // return's own left search finds this one, the cells between being empty).
      for (int k = 1; k <= columnGapLimit; ++k) {
        const std::size_t other = rowStart + std::size_t(image.wrapColumn(column + k));
        const std::int32_t q = cellPoint[other];
        if (q < 0) continue;
        if (linked(cell, other)) {
          out[kRight] = q;
          neighbour[std::size_t(q) * 4 + kLeft] = p;
        }
        break;
      }
      // Across the rings: the return in the same column of the ring below (above), else the one beside it.
      for (int side = 0; side < 2; ++side) {
        const int r = ring + (side == 0 ? -1 : 1);
        if (r < 0 || r >= rings) continue;
        for (int dc : {0, -1, 1}) {
          const std::size_t other =
              std::size_t(r) * std::size_t(columns) + std::size_t(image.wrapColumn(column + dc));
          if (cellPoint[other] < 0) continue;
          bool link = linked(cell, other);
          if (!link && ringGeometry) {
            // The lower end's flat-ground spacing to the ring above.
            const float geometric = side == 1 ? upLimit(ring, p) : upLimit(r, cellPoint[other]);
            const float dx = cx[cell] - cx[other], dy = cy[cell] - cy[other], dz = cz[cell] - cz[other];
            link = dx * dx + dy * dy + dz * dz < geometric * geometric;
          }
          if (link) out[side == 0 ? kDown : kUp] = cellPoint[other];
          break;
        }
      }
    }
  }
}

}  // namespace

void buildRangeImage(const PointCloud& cloud, const ScanOrganisation& organisation,
                     const std::vector<std::uint8_t>& usable, const SensorModel& sensor,
                     const RangeImageParams& params, RangeImage& image) {
  const std::size_t n = cloud.size();
  const int rings = organisation.rings;
  int columns;
  double step;
  measureColumns(cloud, organisation, usable, sensor, image, columns, step);
  image.rings = rings;
  image.columns = columns;
  image.azimuthStep = step;
  image.cellPoint.assign(std::size_t(rings) * columns, -1);
  image.pointCell.assign(n, -1);
  image.pointRing.resize(n);
  image.pointColumn.resize(n);
  image.neighbour.assign(n * 4, -1);
  image.range.assign(n, 0.0f);
  image.collisions = 0;
  binPoints(cloud, organisation, usable, sensor, image);
  fillCells(cloud, params, image);
  linkNeighbours(sensor, params, image);
}

}  // namespace sieve

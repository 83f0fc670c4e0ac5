// The scan as a rings x columns image graph ([A] §"Graph representation"; docs/ground.md "Stages"): one cell
// per beam and azimuth step, each point linked to up to 4 neighbours (left/right on its ring, down/up on the
// rings below and above) by edges shorter than a range-adaptive limit.
#pragma once

#include <cstdint>
#include <vector>

#include "../core/config.h"
#include "../core/point_cloud.h"

namespace sieve {

// How a scan becomes a range image and which neighbours its graph joins ([A] §II-A; docs/ground.md).
struct RangeImageParams {
  double maxEdgeLength = 0.5;  // m: max-edge-length, the edge limit at zero range
  double maxEdgeGrowth =
      0.3;               // m per m of range: max-edge-growth (rings spread ~ range^2 / height on flat ground)
  int maxColumnGap = 3;  // columns a left/right edge may skip over missing returns: max-column-gap
  double ringSpacingFactor = 0;  // ring-spacing-factor: up edges may reach this times the flat-ground spacing
};

// A neighbour's side in the image: along the ring (left, right) or across the rings (down, up).
enum Direction : int { kLeft = 0, kRight = 1, kDown = 2, kUp = 3 };

// A scan's returns in rings x columns cells, with the graph of their neighbours.
struct RangeImage {
  int rings = 0, columns = 0;           // the image's size
  double azimuthStep = 0;               // rad per column
  std::vector<std::int32_t> cellPoint;  // rings * columns, point index or -1
  std::vector<std::int32_t> pointCell;  // per point, its cell, or -1 when it is not usable (invalid, noise)
  // Per point, its ring and column (where pointCell >= 0): the stages read these instead of dividing cells.
  std::vector<std::uint16_t> pointRing, pointColumn;
  std::vector<std::int32_t> neighbour;  // 4 per point (Direction order), point index or -1
  std::vector<float> range;             // per point, m from the sensor origin (0 when not in the image)
  // Per cell, its point's coordinates and edge limit (m; unset where the cell is empty): the loops over
  // neighbouring cells read these in order instead of gathering points.
  std::vector<float> cellX, cellY, cellZ, cellLimit;
  std::vector<float> azimuth;  // per point, rad in the sensor frame (unorganised clouds only)
  std::vector<float> lastScratch, stepScratch;  // buffers of the azimuth-step measurement, reused
  std::size_t collisions = 0;                   // points that shared a cell with a nearer one
  std::size_t reversedLines = 0;                // ring-ordered lines found stored in reverse and repaired

  // Whether the point is its cell's point (the nearest of those that fell in it).
  bool holds(std::int32_t point) const {
    const std::int32_t cell = pointCell[std::size_t(point)];
    return cell >= 0 && cellPoint[std::size_t(cell)] == point;
  }
  // Column c + delta wrapped around the turn: without a division for |delta| < columns (every hot caller),
  // with one beyond (a max-column-gap wider than an organised cloud a few columns wide).
  int wrapColumn(int column) const {
    if (column >= -columns && column < 2 * columns)
      return column < 0 ? column + columns : column >= columns ? column - columns : column;
    const int wrapped = column % columns;
    return wrapped < 0 ? wrapped + columns : wrapped;
  }
  std::int32_t neighbourOf(std::int32_t point, Direction d) const {
    return neighbour[std::size_t(point) * 4 + d];
  }
};

// How each point got its ring and column.
struct ScanOrganisation {
  std::vector<std::uint16_t> ring;  // per point
  int rings = 0;
  bool organised = false;  // width x height: the column is the index within the row
  std::uint32_t width = 0;
};

// The points that take part: valid, beyond the sensor's min-range and outside its self-hit box
// (docs/ground.md "Parameters", repair 3; the others are noise). horizontal, when given, gets every valid
// point's horizontal distance from the sensor origin (0 for the others). Buffers are reused.
void markUsablePoints(const PointCloud& cloud, const SensorModel& sensor, std::vector<std::uint8_t>& usable,
                      std::vector<float>* horizontal = nullptr);

// The angle between the beams of two image neighbours, as sine and cosine: per ring pair across the rings
// (the preset's beams when they match the image, else spread evenly over 40 deg) and per column gap along a
// ring (up to max-column-gap).
struct NeighbourAngles {
  std::vector<double> sinUp, cosUp, sinAlong, cosAlong;
  void compute(const RangeImage& image, const SensorModel& sensor, int maxColumnGap);
  // For q, the neighbour of p in direction d.
  void between(const RangeImage& image, std::int32_t p, std::int32_t q, Direction d, double& sine,
               double& cosine) const;
};

// usable[i]: the point takes part (valid and not noise). Sensor-frame azimuths use the preset's extrinsic.
// Buffers in `image` are reused across calls (no allocation once they are large enough).
void buildRangeImage(const PointCloud& cloud, const ScanOrganisation& organisation,
                     const std::vector<std::uint8_t>& usable, const SensorModel& sensor,
                     const RangeImageParams& params, RangeImage& image);

// [A]'s repair for ring-ordered storage: consecutive lines stored in opposite directions. For each line after
// the first, compare the first-to-first and first-to-last edge lengths with the previous line; when storing
// it reversed explains the data better by more than reversalThreshold, the line is reversed. Returns the
// point order to use (a permutation of 0..n-1) and counts the reversed lines. lineStarts: first index of each
// line.
std::vector<std::uint32_t> repairReversedLines(const PointCloud& cloud,
                                               const std::vector<std::size_t>& lineStarts,
                                               double reversalThreshold, std::size_t& reversedLines);

// Median azimuth step (rad) between consecutive usable points of the same ring, 0 when there are none: the
// column width of the range image, measured from the data (docs/ground.md "Stages": not a model constant).
double medianAzimuthStep(const std::vector<float>& azimuth, const std::vector<std::uint16_t>& ring,
                         const std::vector<std::uint8_t>& usable);
// The same with caller-owned scratch buffers (a stream of frames allocates nothing).
double medianAzimuthStep(const std::vector<float>& azimuth, const std::vector<std::uint16_t>& ring,
                         const std::vector<std::uint8_t>& usable, std::vector<float>& lastScratch,
                         std::vector<float>& stepScratch);

// atan2 to about 2e-4 rad, several times cheaper than libm's (docs/ground.md "Measured": libm atan2 alone
// costs 1.3 ms per KITTI frame).
float fastAtan2(float y, float x);

}  // namespace sieve

// How a spinning-LiDAR scan is organised into rings x columns (docs/ground.md "Stages"), and which sensor
// preset fits it. Three cases, in order: an organised cloud (width x height), a ring field, KITTI point order
// (rings stored one after another, each starting near azimuth 0); otherwise each point's elevation against a
// preset's beams.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "../core/config.h"
#include "../core/point_cloud.h"

namespace sieve {

// Where a scan's rings come from: none found, the rows of an organised cloud, a ring field, KITTI's point
// order, or the elevations against a preset's beams.
enum class RingSource { None, Organised, RingField, KittiOrder, Elevation };
const char* ringSourceName(RingSource source);  // none, organised, ring field, KITTI point order, ...

// What analyseScanStructure found in a scan (`sieve info`).
struct ScanStructure {
  RingSource source = RingSource::None;
  int rings = 0;              // rings found (0: none)
  int columns = 0;            // typical points per ring (median over rings)
  double azimuthStepDeg = 0;  // median step between consecutive points of a ring, 0 when unknown
  std::string sensor;         // best-fitting preset name, empty when none fits
  double elevationFit = 0;    // elevationFit() of the detected sensor
  int ringsCovered = 0;       // of the detected sensor's beams, those the points cover (beamCoverage)
  int presetRings = 0;        // the detected sensor's beam count
};

// No preset is detected from fewer distinct points (centimetre cells) than this.
inline constexpr std::size_t kMinDistinctPoints = 100;

// How much of a preset's beam pattern a cloud fills (beamCoverage).
struct BeamCoverage {
  int ringsCovered = 0;            // beams with at least a twentieth of an even share of the on-beam samples
  double fraction = 0;             // ringsCovered / the preset's beams
  std::size_t distinctPoints = 0;  // distinct sampled points, by centimetre cell
};
// How many of the preset's beams the points cover (sampled as elevationFit), and how many distinct points
// there are: what elevationFit alone cannot tell (points on one beam fit it perfectly).
BeamCoverage beamCoverage(const PointCloud& cloud, const SensorModel& sensor);

// Ring index per point for KITTI-ordered clouds (top beam first, each ring from azimuth ~0
// counter-clockwise): a ring ends where the azimuth crosses from negative to positive near 0. ring = lines -
// 1 - line index. Returns an empty vector when the line count differs from expectedRings (0 = accept any
// count).
std::vector<std::uint16_t> kittiOrderRings(const PointCloud& cloud, int expectedRings);
// The same into `ring` (its buffer reused); false when the lines do not fit.
bool kittiOrderRings(const PointCloud& cloud, int expectedRings, std::vector<std::uint16_t>& ring);

// Ring per point by the nearest beam elevation of the sensor (in its frame); invalid points get 0.
std::vector<std::uint16_t> elevationRings(const PointCloud& cloud, const SensorModel& sensor);
// The same into `ring` (its buffer reused).
void elevationRings(const PointCloud& cloud, const SensorModel& sensor, std::vector<std::uint16_t>& ring);

// How well the points' elevations (in the sensor frame, after undoing the preset extrinsic) sit on the
// preset's beams: the fraction within a quarter gap of a beam minus the fraction near the midpoints between
// beams. About 1 for a scan of that sensor, about 0 for a cloud with no ring structure.
double elevationFit(const PointCloud& cloud, const SensorModel& sensor);

// The scan's rings and the preset among `presets` it fits best, if any (detectSensorPreset's test).
ScanStructure analyseScanStructure(const PointCloud& cloud, const std::vector<SensorModel>& presets);

// For a cloud that no spinning sensor's preset fits: the static preset it takes and why, in a sentence. "als"
// for an airborne cloud (LAS scan angles that are not all zero, or nadir geometry: at least
// kMinAirborneWidth across, at most kMaxAirborneHeightRatio of that high, and evenly dense from above: the
// 99th percentile of points per 2 m cell at most kMaxAirborneDensityRatio times the median), else "tls" (a
// station or a plot: voxel columns at the terrestrial preset's resolution), also for fewer than
// kMinDistinctPoints valid points (too few to tell, and the columns take any cloud).
struct StaticPresetGuess {
  std::string preset;
  std::string reason;
};
inline constexpr double kMinAirborneWidth = 50.0;        // m: the narrower horizontal extent
inline constexpr double kMaxAirborneHeightRatio = 0.35;  // height range / the narrower horizontal extent
// Measured: airborne tiles 1.7-2.3 (real and simulated), terrestrial stations 350-1040.
inline constexpr double kMaxAirborneDensityRatio = 10.0;
StaticPresetGuess guessStaticPreset(const PointCloud& cloud);

// The preset a scan fits, loaded: the spinning sensor whose beams it has (its organisation or its elevations
// against each preset's), else the static preset guessStaticPreset gives, said on the log with the reason;
// none when nothing fits. `file` names the scan in the log. The caller applies the preset's tables as if it
// had been named (config.h presetSettings, parameters.h configureParameters).
std::optional<SensorModel> detectSensorPreset(const PointCloud& cloud, const std::string& file);

}  // namespace sieve

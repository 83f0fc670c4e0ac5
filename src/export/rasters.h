// Rasters of a map (docs/export.md): per cell of the ground plane the ground's elevation, its slope and the
// clearance under the lowest object return, and a traversability grid for planners. Computed here; written as
// GeoTIFF by geotiff.cpp (the one file that includes GDAL) and as PGM + YAML in the ROS map_server
// convention.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "../core/point_cloud.h"

namespace sieve {

struct RasterParams {
  double cellSize = 0.5;              // m, cell-size: the rasters' pixel edge
  std::uint64_t maxCells = 50000000;  // max-raster-cells: a map whose rasters would be larger is refused
  double robotHeight = 1.5;  // m, robot-height: a cell with an object return lower than this is blocked
  double maxStep = 0.3;  // m, max-step: object returns this near the ground are stepped over, not obstacles
  double maxSlopeDeg = 20;  // deg, max-slope: steeper ground is blocked
};

// Row 0 is the northern (largest y) row, as images and GeoTIFF store them; NaN where unknown.
struct MapRasters {
  int width = 0, height = 0;
  double cell = 0;
  std::array<double, 2> lowerLeft{0, 0};  // m, relative to the map's origin: the grid's south-west corner
  std::vector<float> elevation;           // m, absolute: mean z of the cell's ground points
  std::vector<float> slope;  // deg: of the elevation, Horn's 3 x 3 gradient where all 8 neighbours are known
  std::vector<float>
      clearance;  // m: lowest object (not ground, not noise) return above the ground; NaN: none
  std::vector<std::uint8_t> traversable;  // ROS map_server trinary: 254 free, 0 occupied, 205 unknown
};

// Throws InputError naming `mapName` when the map is empty or its rasters would exceed maxCells.
MapRasters computeRasters(const PointCloud& map, const RasterParams& params, const std::string& mapName);

// The PGM (P5) and its YAML: image, resolution, origin (the lower-left pixel's corner, relative to the map's
// origin, as map_server reads it while the PGM's row 0 is the top row), thresholds, trinary mode.
std::string traversabilityPgm(const MapRasters& rasters);
std::string traversabilityYaml(const MapRasters& rasters, const std::string& pgmName);

// Float32 GeoTIFF, one band, NoData NaN, north-up geotransform in absolute coordinates (origin added), the
// map's WKT when given. Written atomically.
void writeGeoTiff(const std::string& path, const MapRasters& rasters, const std::vector<float>& band,
                  const std::array<double, 3>& origin, const std::string& wkt,
                  const std::string& description);

}  // namespace sieve

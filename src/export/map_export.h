// Exports of a map folder (docs/export.md): the labelled points as LAS 1.4, PLY or PCD with every field, and
// the occupancy as OctoMap trees (.bt occupancy, .ot colour by class), for planners and GIS tools.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "../core/parameters.h"
#include "rasters.h"

namespace sieve {

// The OctoMap trees (.bt, .ot) of the map's occupied voxels.
struct OctomapParams {
  double resolution = 0.1;      // m, octomap-resolution: the leaves' edge
  bool carveFreeSpace = false;  // carve-free-space: free cells along each frame's rays from its sensor pose
  double maxRange = -1;         // m, octomap-max-range: rays longer than this are cut there (< 0: no limit)
};

// What `sieve export` writes, and how.
struct ExportParams {
  std::vector<std::string> targets{"all"};  // to: las, ply, pcd, octomap, raster, picture (all: every one)
  OctomapParams octomap;                    // octomap target
  RasterParams raster;  // raster target: elevation, slope, clearance, traversability (rasters.h)
  double pictureScale =
      0;  // m per pixel, picture-scale: of the top-down pictures (0: 0.1 m or extent / 2000)
};

// One file an export wrote.
struct ExportedFile {
  std::string name;  // in the output folder
  std::string what;  // what it holds, for the summary and export.json
};

// What an export wrote (export.json).
struct ExportSummary {
  std::array<double, 3> origin{0, 0, 0};           // what every file's coordinates are relative to (m)
  std::size_t points = 0;                          // the map's points exported
  std::size_t occupiedLeaves = 0, freeLeaves = 0;  // of the OctoMap, when written
  int rasterWidth = 0, rasterHeight = 0;           // of the rasters, when written
  bool hasCrs = false;              // the map carried a coordinate reference system (from its LAS inputs)
  std::vector<ExportedFile> files;  // in the order written
};

// `sieve export`'s parameters (core/parameters.h), each under its --help heading.
ParameterList exportParameters(ExportParams& params);

// The export targets there are, in the order `all` writes them.
const std::vector<std::string>& exportTargets();

// Throws UsageError when `dir` exists and is neither an export folder (export.json) nor empty.
void checkExportTarget(const std::string& dir);

// Reads the map folder and writes the targets into `outDir` as a whole (a partial folder renamed into place),
// with export.json (origin, CRS, resolution, files). Throws InputError naming a missing or malformed map
// folder.
ExportSummary exportMapFolder(const std::string& mapDir, const ExportParams& params,
                              const std::string& outDir);

// The summary as `sieve export` prints it: one line per file.
std::string toText(const ExportSummary& summary, const std::string& outDir);

}  // namespace sieve

// `sieve export`'s parameters as a list (core/parameters.h): the CLI's options and a config file's [export]
// table both set ExportParams through it.
#include "map_export.h"

namespace sieve {

ParameterList exportParameters(ExportParams& p) {
  ParameterList list;
  std::vector<std::string> targets = exportTargets();
  targets.push_back("all");
  list.addChoices("to", p.targets,
                  "What to write: las, ply, pcd, octomap, raster, picture or all (several allowed)", targets);
  list.heading("Rasters");
  list.add("cell-size", p.raster.cellSize, "m: the rasters' pixel edge", 0.01, 1000.0);
  list.add("max-raster-cells", p.raster.maxCells, "A map whose rasters would have more cells is refused", 1,
           std::uint64_t(1) << 40);
  list.add("robot-height", p.raster.robotHeight,
           "m: a cell with an object return between max-step and this above its ground is not traversable",
           0.0, 100.0);
  list.add("max-step", p.raster.maxStep,
           "m: object returns this near the ground are stepped over, not obstacles", 0.0, 100.0);
  list.add("max-slope", p.raster.maxSlopeDeg, "deg: steeper ground is not traversable", 0.0, 90.0);
  list.heading("Pictures");
  list.add("picture-scale", p.pictureScale,
           "m per pixel of the top-down pictures (0: 0.1 m, coarser for maps over 200 m)", 0.0, 100.0);
  list.heading("OctoMap");
  list.add("octomap-resolution", p.octomap.resolution, "m: the trees' leaf edge", 0.01, 10.0);
  list.addNegatableFlag("carve-free-space", p.octomap.carveFreeSpace,
                        "Carve free space along each frame's rays from its sensor pose (slower)");
  list.add("octomap-max-range", p.octomap.maxRange,
           "m: rays longer than this are cut there when carving (< 0: no limit)");
  return list;
}

}  // namespace sieve

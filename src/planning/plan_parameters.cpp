// `sieve plan`'s parameters as a list (core/parameters.h): the CLI's options and a config file's [plan] table
// both set PlanParams through it.
#include "plan_files.h"

namespace sieve {

ParameterList planParameters(PlanParams& p) {
  ParameterList list;
  list.heading("Planning");
  list.addChoice(
      "terrain",
      ChoiceAccess{[&p] { return std::string(planTerrainName(p.terrain)); },
                   [&p](const std::string& name) { p.terrain = planTerrainFromName(name); }},
      "overhang (clearance under canopies and ropes counts) or mean-map (anything above the ground "
      "raises the cell)",
      {"overhang", "mean-map"});
  list.add("cell-size", p.raster.cellSize, "m: the grid's cell edge", 0.01, 1000.0);
  list.add("robot-height", p.raster.robotHeight,
           "m: the robot passes under anything at least this high above the ground", 0.0, 100.0);
  list.add("max-slope", p.raster.maxSlopeDeg, "deg: steeper ground is not traversable", 0.0, 90.0);
  list.add("max-step", p.raster.maxStep,
           "m: object returns this near the ground are stepped over; mean-map cells whose mean stands higher "
           "above their ground are blocked",
           0.0, 100.0);
  list.add("driven-radius", p.drivenRadius,
           "m: unseen cells this near the trajectory are free (the platform drove there)", 0.0, 100.0);
  list.add("max-raster-cells", p.raster.maxCells, "A map whose grid would have more cells is refused", 1,
           std::uint64_t(1) << 40);
  return list;
}

}  // namespace sieve

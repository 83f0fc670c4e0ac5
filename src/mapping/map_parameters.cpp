// `sieve map`'s parameters as a list (core/parameters.h): the survey, the per-scan segmentation, the
// registration and the merged map's ground and segments, each under its --help heading.
#include "map_pipeline.h"

namespace sieve {

namespace {

// The per-scan segmentation, as `sieve segment` runs it on every scan.
void listScanSegmentation(ParameterList& list, ScanSegmentationParams& p) {
  list.heading("Per-scan segmentation (as sieve segment)");
  list.addChoice("ground-method", p.groundMethod,
                 "Ground of each scan: range (the range image's: spinning sensors), column (voxel "
                 "columns) or auto",
                 {"auto", "range", "column"});
  list.heading("Per-scan voxel columns and segments ([B], as sieve segment)");
  list.append(columnGroundParameters(p.columns, true));
  list.heading("Per-scan range-image ground ([A], as sieve segment)");
  list.append(rangeGroundParameters(p.rangeGround));
  list.heading("Per-scan ring links (as sieve segment)");
  list.append(ringLinkParameters(p.ringLinks));
}

void listRegistration(ParameterList& list, MapParams& p) {
  list.heading("Registration");
  list.addChoice(
      "register", p.pointSet,
      "Points each scan is registered on: segments ([B]: the large segments, and the ground thinned "
      "to --register-ground-spacing), all, or auto (segments for a sequence, all for stations)",
      {"auto", "segments", "all"});
  list.append(registrationParameters(p.registration));
  list.addChoice("deskew", p.deskew,
                 "Move each point to the scan's reference time by the motion estimate: auto (when the points "
                 "carry times) or off",
                 {"auto", "off"});
  list.add("scan-rate", p.scanRateHz, "Hz: scans per second where no log times tell it", 0.01, 1000.0);
  list.add("station-voxels", p.stationVoxels,
           "m: the coarse-to-fine stages of a station survey's registration", 0.01, 100.0);
}

void listMergedMap(ParameterList& list, MapParams& p) {
  list.heading("The merged map's ground and segments");
  list.add("map-point-spacing", p.accumulation.pointSpacing,
           "m: the map keeps one point per cell of this edge (0: every point; a divisor of 0.1 keeps the "
           "sharpness exact)",
           0.0, 10.0);
  list.append(columnGroundParameters(p.mapColumns, true, "map-"));
  list.add("scan-ground-vote", p.scanGroundVote,
           "A map segment whose points their own scans called ground, at least this fraction, is ground, as "
           "is an unsegmented point its scan called ground (0: off)",
           0.0, 1.0);
}

}  // namespace

ParameterList mapParameters(MapParams& p) {
  ParameterList list;
  list.addChoice("survey", p.survey,
                 "sequence (scan after scan), stations (each to all before, from its given pose) or auto "
                 "(stations for the tls preset or PTX inputs)",
                 {"auto", "sequence", "stations"});
  listScanSegmentation(list, p.segmentation);
  listRegistration(list, p);
  listMergedMap(list, p);
  return list;
}

MapParams mapParamsFor(const SensorModel* preset, const ConfigFile* config) {
  MapParams params;
  configureParameters(mapParameters(params), "map", preset, config);
  return params;
}

}  // namespace sieve

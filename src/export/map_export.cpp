#include "map_export.h"

#include <filesystem>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../core/partial_folder.h"
#include "../core/timing.h"
#include "../io/cloud_io.h"
#include "../mapping/map_folder.h"
#include "../report/map_picture.h"
#include "../report/png.h"
#include "octomap_tree.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

void writeFile(const fs::path& path, const std::string& bytes) {
  writeWholeFile(path.string(), bytes);
}

// crs.wkt without its final newline, or empty when the map has no coordinate reference.
std::string mapCrs(const std::string& mapDir) {
  const fs::path path = fs::path(mapDir) / "crs.wkt";
  if (!fs::exists(path)) return "";
  std::string wkt = readWholeFile(path.string());
  while (!wkt.empty() && (wkt.back() == '\n' || wkt.back() == '\r')) wkt.pop_back();
  return wkt;
}

// LAS 1.4 (point format 6): the classification as ASPRS codes, segment, frame and point as extra bytes, and
// the coordinate reference as the OGC WKT record (LASF_Projection 2112) that point formats 6-10 require.
void writeLas(const PointCloud& map, const std::string& wkt, const fs::path& path) {
  PointCloud cloud = map;
  if (!wkt.empty()) {
    VariableLengthRecord record;
    record.userId = "LASF_Projection";
    record.recordId = 2112;
    record.description = "OGC coordinate system WKT";
    record.data.assign(wkt.begin(), wkt.end());
    record.data.push_back(0);  // the specification's null-terminated string
    cloud.metadata.vlrs.push_back(std::move(record));
  }
  io::WriteOptions options;
  options.lasPointFormat = 6;
  io::writeCloud(cloud, path.string(), options);
}

std::vector<std::uint32_t> framesOfPoints(const PointCloud& map, const std::string& mapDir) {
  const ExtraField* frame = map.findExtra("frame");
  if (!frame) throw InputError(mapDir + "/map.ply", "no frame field: cannot carve free space from the poses");
  std::vector<std::uint32_t> out(frame->values.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = std::uint32_t(frame->values[i]);
  return out;
}

std::string exportJson(const ExportSummary& s, const std::string& mapDir, const ExportParams& params,
                       bool octomap, bool raster) {
  std::string json = "{\n  \"map\": \"" + jsonEscape(mapDir) + "\",\n  \"origin\": [" +
                     formatFixed(s.origin[0], 6) + ", " + formatFixed(s.origin[1], 6) + ", " +
                     formatFixed(s.origin[2], 6) + "],\n  \"crs\": " + (s.hasCrs ? "\"crs.wkt\"" : "null") +
                     ",\n  \"points\": " + std::to_string(s.points) + ",\n  \"files\": [";
  for (std::size_t k = 0; k < s.files.size(); ++k)
    json += std::string(k ? "," : "") + "\n    {\"name\": \"" + jsonEscape(s.files[k].name) +
            "\", \"what\": \"" + jsonEscape(s.files[k].what) + "\"}";
  json += "\n  ]";
  if (octomap)
    json += ",\n  \"octomap\": {\"resolution\": " + formatFixed(params.octomap.resolution, 4) +
            ", \"carve_free_space\": " + (params.octomap.carveFreeSpace ? "true" : "false") +
            ", \"max_range\": " + formatFixed(params.octomap.maxRange, 3) +
            ", \"occupied_leaves\": " + std::to_string(s.occupiedLeaves) +
            ", \"free_leaves\": " + std::to_string(s.freeLeaves) + "}";
  if (raster)
    json += ",\n  \"raster\": {\"cell_size\": " + formatFixed(params.raster.cellSize, 4) +
            ", \"width\": " + std::to_string(s.rasterWidth) +
            ", \"height\": " + std::to_string(s.rasterHeight) +
            ", \"robot_height\": " + formatFixed(params.raster.robotHeight, 3) +
            ", \"max_slope\": " + formatFixed(params.raster.maxSlopeDeg, 2) + "}";
  return json + "\n}\n";
}

bool wants(const std::vector<std::string>& targets, const std::string& t) {
  for (const auto& x : targets)
    if (x == t || x == "all") return true;
  return false;
}

// The OctoMap trees (.bt, .ot), carved from each frame's sensor position when asked.
void writeOctomaps(const MapFolder& map, const std::string& mapDir, const ExportParams& params,
                   const fs::path& out, ExportSummary& s) {
  std::vector<std::uint32_t> frames;
  std::vector<std::array<double, 3>> sensors;
  if (params.octomap.carveFreeSpace) {
    frames = framesOfPoints(map.map, mapDir);
    for (const auto& pose : map.poses.poses)
      sensors.push_back({pose(0, 3) - s.origin[0], pose(1, 3) - s.origin[1], pose(2, 3) - s.origin[2]});
  }
  const OctomapBytes trees = buildOctomaps(map.map, frames, sensors, params.octomap);
  writeFile(out / "map.bt", trees.occupancy);
  writeFile(out / "map.ot", trees.colour);
  s.occupiedLeaves = trees.occupiedLeaves;
  s.freeLeaves = trees.freeLeaves;
  s.files.push_back({"map.bt", "OctoMap OcTree (binary occupancy), coordinates relative to the origin"});
  s.files.push_back({"map.ot", "OctoMap ColorOcTree (colour by class), coordinates relative to the origin"});
}

// The GeoTIFFs and the ROS grid.
void writeRasters(const MapFolder& map, const std::string& mapDir, const std::string& wkt,
                  const ExportParams& params, const fs::path& out, ExportSummary& s) {
  const MapRasters r = computeRasters(map.map, params.raster, mapDir + "/map.ply");
  writeGeoTiff((out / "elevation.tif").string(), r, r.elevation, s.origin, wkt, "ground elevation (m)");
  writeGeoTiff((out / "slope.tif").string(), r, r.slope, s.origin, wkt, "ground slope (deg)");
  writeGeoTiff((out / "clearance.tif").string(), r, r.clearance, s.origin, wkt,
               "clearance under the lowest object return (m)");
  writeFile(out / "traversability.pgm", traversabilityPgm(r));
  writeFile(out / "traversability.yaml", traversabilityYaml(r, "traversability.pgm"));
  s.rasterWidth = r.width;
  s.rasterHeight = r.height;
  s.files.push_back({"elevation.tif", "GeoTIFF float32: mean ground z per cell (m), NoData NaN"});
  s.files.push_back({"slope.tif", "GeoTIFF float32: ground slope (deg, Horn 3 x 3), NoData NaN"});
  s.files.push_back(
      {"clearance.tif", "GeoTIFF float32: lowest object return above the ground (m), NaN none"});
  s.files.push_back({"traversability.pgm", "ROS map_server grid: 254 free, 0 occupied, 205 unknown"});
  s.files.push_back({"traversability.yaml", "its map_server YAML (origin relative to the map's origin)"});
}

// The top-down pictures by class and by height.
void writePictures(const MapFolder& map, const ExportParams& params, const fs::path& out, ExportSummary& s) {
  std::vector<std::array<double, 2>> trajectory;
  for (const auto& pose : map.poses.poses)
    trajectory.push_back({pose(0, 3) - s.origin[0], pose(1, 3) - s.origin[1]});
  writeFile(out / "map_classes.png",
            encodePng(drawMapPicture(map.map, trajectory, MapColouring::ByClass, params.pictureScale)));
  writeFile(out / "map_height.png",
            encodePng(drawMapPicture(map.map, trajectory, MapColouring::ByHeight, params.pictureScale)));
  const std::string scale = formatFixed(mapPictureScale(map.map, params.pictureScale), 3) + " m per pixel";
  s.files.push_back(
      {"map_classes.png", "top-down picture by class, trajectory, scale bar, legend; " + scale});
  s.files.push_back(
      {"map_height.png", "top-down picture by height, trajectory, scale bar, legend; " + scale});
}

}  // namespace

const std::vector<std::string>& exportTargets() {
  static const std::vector<std::string> targets{"las", "ply", "pcd", "octomap", "raster", "picture"};
  return targets;
}

void checkExportTarget(const std::string& dir) {
  if (!fs::exists(dir)) return;
  if (!fs::is_directory(dir)) throw UsageError(dir + ": exists and is not a folder");
  if (fs::exists(fs::path(dir) / "export.json") || fs::is_empty(dir)) return;
  throw UsageError(dir + ": not an export folder (no export.json); give a new or empty folder");
}

ExportSummary exportMapFolder(const std::string& mapDir, const ExportParams& params,
                              const std::string& outDir) {
  if (params.targets.empty()) throw UsageError("export needs at least one --to target");
  checkExportTarget(outDir);
  const MapFolder map = readMapFolder(mapDir);
  const std::string wkt = mapCrs(mapDir);
  ExportSummary s;
  s.origin = map.map.origin;
  s.hasCrs = !wkt.empty();
  s.points = map.map.size();
  PartialFolder folder(outDir);
  const fs::path out(folder.path());
  if (wants(params.targets, "las")) {
    writeLas(map.map, wkt, out / "map.las");
    s.files.push_back(
        {"map.las", "LAS 1.4 point format 6: classification, segment, frame and point (extra bytes)" +
                        std::string(s.hasCrs ? ", the map's WKT" : "")});
  }
  if (wants(params.targets, "ply")) {
    io::writeCloud(map.map, (out / "map.ply").string());
    s.files.push_back({"map.ply", "binary PLY, every field, coordinates relative to the origin comment"});
  }
  if (wants(params.targets, "pcd")) {
    io::writeCloud(map.map, (out / "map.pcd").string());
    s.files.push_back({"map.pcd", "binary PCD, every field, absolute coordinates (F8 x y z)"});
  }
  const bool octomap = wants(params.targets, "octomap"), raster = wants(params.targets, "raster");
  if (octomap) writeOctomaps(map, mapDir, params, out, s);
  if (raster) writeRasters(map, mapDir, wkt, params, out, s);
  if (wants(params.targets, "picture")) writePictures(map, params, out, s);
  if (s.hasCrs) {
    writeFile(out / "crs.wkt", wkt + "\n");
    s.files.push_back({"crs.wkt", "the map's coordinate reference (OGC WKT)"});
  }
  writeFile(out / "export.json", exportJson(s, mapDir, params, octomap, raster));
  folder.commit();
  return s;
}

std::string toText(const ExportSummary& s, const std::string& outDir) {
  std::string text = outDir + ": " + std::to_string(s.points) + " points;";
  for (const auto& f : s.files) text += " " + f.name;
  if (s.occupiedLeaves + s.freeLeaves > 0)
    text += "; octomap " + std::to_string(s.occupiedLeaves) + " occupied, " + std::to_string(s.freeLeaves) +
            " free leaves";
  return text;
}

}  // namespace sieve

#include "map_quality.h"

#include <cstdio>
#include <filesystem>

#include "../core/errors.h"
#include "../io/cloud_io.h"
#include "accumulated_map.h"
#include "map_folder.h"

namespace sieve {

namespace fs = std::filesystem;

std::vector<std::uint32_t> mapTruthLabels(const PointCloud& map, const std::vector<std::string>& frameNames,
                                          const std::string& labelsDir) {
  const ExtraField* frame = map.findExtra("frame");
  const ExtraField* point = map.findExtra("point");
  if (!frame || !point) throw InputError("map", "its points carry no frame and point fields");
  // The points of each scan, so that each label file is read once.
  std::vector<std::vector<std::size_t>> byFrame(frameNames.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    const double f = frame->values[i];
    if (!(f >= 0 && f < double(frameNames.size())))
      throw InputError("map", "point " + std::to_string(i) + " names scan " + std::to_string(f) + " of " +
                                  std::to_string(frameNames.size()));
    byFrame[std::size_t(f)].push_back(i);
  }
  std::vector<std::uint32_t> labels(map.size(), 0);
  for (std::size_t f = 0; f < byFrame.size(); ++f) {
    if (byFrame[f].empty()) continue;
    const std::string path = (fs::path(labelsDir) / (frameNames[f] + ".label")).string();
    const std::vector<std::uint32_t> scan = io::readSemanticKittiLabels(path, -1);
    for (std::size_t i : byFrame[f]) {
      const double p = point->values[i];
      if (!(p >= 0 && p < double(scan.size())))
        throw InputError(path, "holds " + std::to_string(scan.size()) + " labels; the map refers to point " +
                                   std::to_string(p));
      labels[i] = scan[std::size_t(p)];
    }
  }
  return labels;
}

eval::GroundReport evaluateMapGround(const std::string& mapDir, const std::string& truthDir) {
  const MapFolder folder = readMapFolder(mapDir);
  std::error_code ec;
  const std::string labelsDir = fs::is_directory(fs::path(truthDir) / "labels", ec)
                                    ? (fs::path(truthDir) / "labels").string()
                                    : truthDir;
  const auto labels = mapTruthLabels(folder.map, folder.frameNames, labelsDir);
  const auto truth = eval::groundTruthFromLabels(labels, eval::GroundProtocol::Exact);
  std::vector<bool> predicted(folder.map.size());
  for (std::size_t i = 0; i < predicted.size(); ++i)
    predicted[i] = !folder.map.classification.empty() && folder.map.classification[i] == 2;
  eval::GroundReport report;
  report.protocol = eval::GroundProtocol::Exact;
  report.frames.push_back({"map", eval::scoreGround(predicted, truth)});
  report.micro = report.frames.back().confusion;
  return report;
}

std::string poseFileOf(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    const fs::path poses = fs::path(path) / "poses.txt";
    if (!fs::exists(poses, ec)) throw InputError(path, "folder holds no poses.txt");
    return poses.string();
  }
  return path;
}

std::vector<Sharpness> evaluateSharpness(const std::vector<std::string>& inputs, double cell) {
  std::vector<Sharpness> out;
  for (const auto& input : inputs) {
    const std::string file = isMapFolder(input) ? (fs::path(input) / "map.ply").string() : input;
    const PointCloud cloud = io::readCloud(file);
    out.push_back({input, countPoints(cloud).valid, occupiedCells(cloud, cell)});
  }
  return out;
}

std::string toText(const std::vector<Sharpness>& s, double cell) {
  std::string text;
  char line[512];
  for (const auto& e : s) {
    std::snprintf(line, sizeof line, "%s: %zu occupied %.3f m cells (%zu points)", e.input.c_str(), e.cells,
                  cell, e.points);
    text += line;
    if (&e != &s.front() && s.front().cells > 0) {
      std::snprintf(line, sizeof line, ", %.2f %% %s than %s",
                    100.0 * std::abs(double(s.front().cells) - double(e.cells)) / double(s.front().cells),
                    e.cells <= s.front().cells ? "sharper" : "blurrier", s.front().input.c_str());
      text += line;
    }
    text += "\n";
  }
  return text;
}

std::string toJson(const std::vector<Sharpness>& s, double cell) {
  std::string json = "{\"cell_m\": " + std::to_string(cell) + ", \"inputs\": [";
  for (std::size_t k = 0; k < s.size(); ++k)
    json += std::string(k ? ", " : "") + "{\"input\": \"" + s[k].input +
            "\", \"points\": " + std::to_string(s[k].points) +
            ", \"occupied_cells\": " + std::to_string(s[k].cells) + "}";
  return json + "]}";
}

}  // namespace sieve

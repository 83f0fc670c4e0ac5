#include "segment_set.h"

#include <cstdio>
#include <filesystem>
#include <map>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "cloud_io.h"

namespace sieve::io {

namespace fs = std::filesystem;

namespace {

std::string number(double v, int decimals = 4) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

}  // namespace

std::string segmentSetClassName(std::uint8_t asprs) {
  switch (asprs) {
    case 64:
      return "car";
    case 65:
      return "pole";
    case 5:
      return "tree";
    case 6:
      return "wall";
    case 66:
      return "pedestrian";
    case 67:
      return "other";
    default:
      return "";
  }
}

std::string segmentTableCsv(const std::vector<SegmentSummary>& segments,
                            const std::vector<std::string>* classes) {
  std::string csv =
      std::string("segment,") + (classes ? "class," : "") +
      "points,centroid_x,centroid_y,centroid_z,eigen_1,eigen_2,eigen_3,min_x,min_y,min_z,max_x,max_y,"
      "max_z,ground_z,height_above_ground\n";
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const auto& s = segments[k];
    csv += std::to_string(s.id);
    if (classes) csv += "," + (k < classes->size() ? (*classes)[k] : std::string());
    csv += "," + std::to_string(s.points);
    for (double v : s.centroid) csv += "," + number(v);
    for (double v : s.eigenvalues) csv += "," + number(v, 6);
    for (double v : s.boundsMin) csv += "," + number(v);
    for (double v : s.boundsMax) csv += "," + number(v);
    csv += "," + number(s.groundZ) + "," + number(s.heightAboveGround) + "\n";
  }
  return csv;
}

std::string segmentTableJson(const std::array<double, 3>& origin,
                             const std::vector<SegmentSummary>& segments) {
  std::string json = "{\"origin\": [" + number(origin[0], 3) + ", " + number(origin[1], 3) + ", " +
                     number(origin[2], 3) + "], \"segments\": [";
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const auto& s = segments[k];
    json += std::string(k ? ", " : "") + "{\"segment\": " + std::to_string(s.id) +
            ", \"points\": " + std::to_string(s.points) + ", \"centroid\": [" + number(s.centroid[0]) + ", " +
            number(s.centroid[1]) + ", " + number(s.centroid[2]) + "], \"eigenvalues\": [" +
            number(s.eigenvalues[0], 6) + ", " + number(s.eigenvalues[1], 6) + ", " +
            number(s.eigenvalues[2], 6) + "], \"min\": [" + number(s.boundsMin[0]) + ", " +
            number(s.boundsMin[1]) + ", " + number(s.boundsMin[2]) + "], \"max\": [" +
            number(s.boundsMax[0]) + ", " + number(s.boundsMax[1]) + ", " + number(s.boundsMax[2]) +
            "], \"ground_z\": " + number(s.groundZ) +
            ", \"height_above_ground\": " + number(s.heightAboveGround) + "}";
  }
  return json + "]}\n";
}

std::vector<std::string> majorityClasses(const std::vector<std::uint32_t>& segmentOfPoint,
                                         const std::vector<SegmentSummary>& segments,
                                         const std::vector<std::uint8_t>& truthClasses) {
  std::vector<std::map<std::uint8_t, std::size_t>> votes(segments.size());
  for (std::size_t i = 0; i < segmentOfPoint.size() && i < truthClasses.size(); ++i) {
    const std::uint32_t id = segmentOfPoint[i];
    if (id && id <= segments.size()) ++votes[id - 1][truthClasses[i]];
  }
  std::vector<std::string> classes(segments.size());
  for (std::size_t k = 0; k < segments.size(); ++k) {
    std::size_t best = 0;
    for (const auto& [c, count] : votes[k])
      if (count > best) {
        best = count;
        classes[k] = segmentSetClassName(c);
      }
  }
  return classes;
}

void writeSegmentSet(const std::string& dir, const PointCloud& cloud,
                     const std::vector<std::uint32_t>& segmentOfPoint,
                     const std::vector<SegmentSummary>& segments, const std::vector<std::string>& classes) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!fs::is_directory(dir, ec)) throw InputError(dir, "cannot create the segment folder");
  std::vector<PointCloud> parts(segments.size());
  for (auto& p : parts) {
    p.origin = cloud.origin;
    if (!cloud.intensity.empty()) p.intensity.reserve(16);
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t id = segmentOfPoint[i];
    if (!id) continue;
    PointCloud& p = parts[id - 1];
    p.points.push_back(cloud.points[i]);
    if (!cloud.intensity.empty()) p.intensity.push_back(cloud.intensity[i]);
  }
  std::string csv = "file,class,segment,ground_z\n";
  for (std::size_t k = 0; k < parts.size(); ++k) {
    char name[32];
    std::snprintf(name, sizeof name, "segment_%06u.ply", segments[k].id);
    writeCloud(parts[k], (fs::path(dir) / name).string());
    csv += std::string(name) + "," + (k < classes.size() ? classes[k] : std::string()) + "," +
           std::to_string(segments[k].id) + "," + number(cloud.origin[2] + segments[k].groundZ) + "\n";
  }
  AtomicFile file((fs::path(dir) / "labels.csv").string());
  file.write(csv);
  file.commit();
}

}  // namespace sieve::io

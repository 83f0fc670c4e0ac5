#include "segment_set.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "../core/atomic_file.h"
#include "../core/csv.h"
#include "../core/errors.h"
#include "cloud_io.h"
#include "text.h"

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

void writeSegmentTables(const std::string& stem, const std::array<double, 3>& origin,
                        const std::vector<SegmentSummary>& segments) {
  writeWholeFile(stem + ".segments.csv", segmentTableCsv(segments, nullptr));
  writeWholeFile(stem + ".segments.json", segmentTableJson(origin, segments));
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
  for (std::size_t k = 0; k < parts.size(); ++k)
    writeCloud(parts[k], (fs::path(dir) / segmentFileName(segments[k].id)).string());
  AtomicFile file((fs::path(dir) / "labels.csv").string());
  file.write(segmentLabelsCsv(segments, classes, cloud.origin[2]));
  file.commit();
}

std::string segmentFileName(std::uint32_t id) {
  char name[32];
  std::snprintf(name, sizeof name, "segment_%06u.ply", id);
  return name;
}

std::string segmentLabelsCsv(const std::vector<SegmentSummary>& segments,
                             const std::vector<std::string>& classes, double originZ) {
  std::string csv = "file,class,segment,ground_z\n";
  for (std::size_t k = 0; k < segments.size(); ++k)
    csv += segmentFileName(segments[k].id) + "," + (k < classes.size() ? classes[k] : std::string()) + "," +
           std::to_string(segments[k].id) + "," + number(originZ + segments[k].groundZ) + "\n";
  return csv;
}

const std::vector<std::string>& segmentSetClasses() {
  static const std::vector<std::string> classes{"car", "pole", "tree", "wall", "pedestrian", "other"};
  return classes;
}

std::uint8_t segmentSetClassCode(const std::string& name) {
  static const std::map<std::string, std::uint8_t> codes{{"car", 64}, {"pole", 65},       {"tree", 5},
                                                         {"wall", 6}, {"pedestrian", 66}, {"other", 67}};
  const auto it = codes.find(name);
  return it == codes.end() ? std::uint8_t(1) : it->second;
}

std::vector<SetSegment> readSegmentSet(const std::string& dir, const std::string& labelsFile) {
  const fs::path labels = fs::path(dir) / labelsFile;
  std::error_code ec;
  if (!fs::is_directory(dir, ec))
    throw InputError(dir, "not a folder (a segment set is a folder with labels.csv)");
  if (!fs::exists(labels, ec)) throw InputError(dir, "holds no " + labelsFile + ": not a segment set");
  const std::string text = readWholeFile(labels.string());
  std::vector<SetSegment> set;
  std::size_t pos = 0, row = 0;
  while (pos < text.size()) {
    const std::size_t start = pos;
    const auto f = readCsvRecord(text, pos);
    if (row++ == 0) {
      if (text.compare(start, 18, "file,class,segment") != 0)
        throw InputError(labels.string(),
                         "header must begin file,class,segment (found '" +
                             text.substr(start, std::min<std::size_t>(40, text.find('\n', start) - start)) +
                             "')");
      continue;
    }
    if (f.size() == 1 && f[0].empty()) continue;  // a blank line
    const std::string where = "row " + std::to_string(row);
    if (f.size() < 3) throw InputError(labels.string(), where + ": expected file,class,segment[,ground_z]");
    SetSegment s;
    s.file = f[0];
    s.label = f[1];
    if (!s.label.empty()) {
      const auto& known = segmentSetClasses();
      if (std::find(known.begin(), known.end(), s.label) == known.end())
        throw InputError(labels.string(), where + ": unknown class '" + s.label +
                                              "' (car, pole, tree, wall, pedestrian, other, or empty)");
    }
    std::size_t id = 0;
    if (!f[2].empty() && !parseUnsigned(f[2], id))
      throw InputError(labels.string(), where + ": bad segment id '" + f[2] + "'");
    s.id = std::uint32_t(id);
    if (f.size() > 3 && !f[3].empty()) {
      if (!parseDouble(f[3], s.groundZ) || !std::isfinite(s.groundZ))
        throw InputError(labels.string(), where + ": bad ground_z '" + f[3] + "'");
      s.hasGroundZ = true;
    }
    const fs::path file = fs::path(dir) / s.file;
    if (!fs::is_regular_file(file, ec))
      throw InputError(labels.string(), where + ": names " + s.file + ", which is not a file in " + dir);
    s.cloud = readCloud(file.string());
    set.push_back(std::move(s));
  }
  return set;
}

}  // namespace sieve::io

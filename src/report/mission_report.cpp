#include "mission_report.h"

#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "../core/atomic_file.h"
#include "../core/classes.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../core/timing.h"
#include "../io/segment_set.h"
#include "../mapping/map_folder.h"
#include "html_page.h"
#include "map_picture.h"
#include "png.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

// The members of the flat JSON object after "key": in `json` (values kept as their JSON text), in order.
std::vector<std::pair<std::string, std::string>> objectMembers(const std::string& json,
                                                               const std::string& key) {
  std::vector<std::pair<std::string, std::string>> out;
  auto at = json.find("\"" + key + "\": {");
  if (at == std::string::npos) return out;
  at = json.find('{', at) + 1;
  while (at < json.size()) {
    const auto open = json.find('"', at);
    const auto close = json.find('"', open + 1);
    const auto end = json.find('}', at);
    if (open == std::string::npos || close == std::string::npos || end < open) break;
    std::size_t v = json.find(':', close) + 1, depth = 0, k = v;
    for (; k < json.size(); ++k) {
      const char c = json[k];
      if (c == '[' || c == '{') ++depth;
      if ((c == ']' || c == '}') && depth-- == 0) break;
      if (c == ',' && depth == 0) break;
    }
    std::string value = json.substr(v, k - v);
    value.erase(0, value.find_first_not_of(' '));
    out.emplace_back(json.substr(open + 1, close - open - 1), value);
    if (k >= json.size() || json[k] == '}') break;
    at = k + 1;
  }
  return out;
}

double numberAfter(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return std::nan("");
  try {
    return std::stod(json.substr(at + key.size() + 4));
  } catch (const std::exception&) {
    return std::nan("");
  }
}

// The strings of the JSON array after "key": (no escapes beyond \" and \\ expected in warnings).
std::vector<std::string> stringArray(const std::string& json, const std::string& key) {
  std::vector<std::string> out;
  auto at = json.find("\"" + key + "\": [");
  if (at == std::string::npos) return out;
  at = json.find('[', at) + 1;
  while (at < json.size() && json[at] != ']') {
    const auto open = json.find('"', at);
    if (open == std::string::npos || json.find(']', at) < open) break;
    std::string s;
    std::size_t k = open + 1;
    for (; k < json.size() && json[k] != '"'; ++k)
      s += json[k] == '\\' && k + 1 < json.size() ? json[++k] : json[k];
    out.push_back(s);
    at = k + 1;
  }
  return out;
}

std::string readIfThere(const fs::path& path) {
  return fs::exists(path) ? readWholeFile(path.string()) : "";
}

// segment id -> the class column of segments.csv (segment,class,...) or of a labels table
// (file,class,segment,...).
std::map<std::string, std::string> classColumn(const std::string& csv, bool labelsLayout) {
  std::map<std::string, std::string> out;
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream row(line);
    for (std::string cell; std::getline(row, cell, ',');) f.push_back(cell);
    if (f.size() >= 3) out[labelsLayout ? f[2] : f[0]] = f[1];
  }
  return out;
}

std::string fixedOrDash(double v, int decimals, const std::string& unit = "") {
  return std::isfinite(v) ? formatFixed(v, decimals) + unit : "-";
}

std::string row(const std::string& name, const std::string& value) {
  return "<tr><td class=l>" + htmlEscape(name) + "</td><td>" + htmlEscape(value) + "</td></tr>";
}

struct Section {
  std::string name, dir, summary, timings;
  double pathLength = 0;
  std::size_t poses = 0;
  std::map<std::string, std::size_t> classes;
  std::size_t scored = 0, correct = 0;
  std::string picture;                                          // data URI
  std::vector<std::pair<std::string, std::string>> thumbnails;  // caption, data URI
};

Section readSection(const std::string& dir, double pictureScale) {
  const MapFolder map = readMapFolder(dir);
  Section s;
  s.dir = dir;
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  s.name = p.filename().string();
  s.summary = map.summaryJson;
  s.timings = readIfThere(fs::path(dir) / "timings.json");
  s.poses = map.poses.poses.size();
  std::vector<std::array<double, 2>> trajectory;
  for (std::size_t k = 0; k < map.poses.poses.size(); ++k) {
    const auto& m = map.poses.poses[k];
    trajectory.push_back({m(0, 3) - map.map.origin[0], m(1, 3) - map.map.origin[1]});
    if (k) s.pathLength += (m.block<3, 1>(0, 3) - map.poses.poses[k - 1].block<3, 1>(0, 3)).norm();
  }
  const auto classes = classColumn(readIfThere(fs::path(dir) / "segments.csv"), false);
  for (const auto& [id, c] : classes) ++s.classes[c.empty() ? "unclassified" : c];
  const auto truth = classColumn(readIfThere(fs::path(dir) / "segments" / "truth.csv"), true);
  for (const auto& [id, t] : truth) {
    if (t.empty() || !classes.count(id) || classes.at(id).empty()) continue;
    ++s.scored;
    s.correct += classes.at(id) == t;
  }
  s.picture = pngDataUri(drawMapPicture(map.map, trajectory, MapColouring::ByClass, pictureScale));
  // A thumbnail per segment, in its class's colour.
  const fs::path segments = fs::path(dir) / "segments";
  if (fs::exists(segments / "labels.csv"))
    for (const auto& seg : io::readSegmentSet(segments.string())) {
      const std::string id = std::to_string(seg.id);
      const std::string cls = classes.count(id) && !classes.at(id).empty() ? classes.at(id) : "unclassified";
      const auto code = classCodeFromName(cls);
      s.thumbnails.emplace_back(
          id + " " + cls, pngDataUri(drawSegmentThumbnail(seg.cloud, code ? *code : std::uint8_t(1), 64)));
    }
  return s;
}

std::string sectionHtml(const Section& s) {
  const std::string& j = s.summary;
  std::string h = "<h2>" + htmlEscape(s.name) + "</h2><p><code>" + htmlEscape(s.dir) + "</code></p>\n";
  h += "<div class=row><div><h3>Mission</h3><table>";
  std::string inputs;
  for (const auto& in : stringArray(j, "inputs")) inputs += (inputs.empty() ? "" : ", ") + in;
  h += row("inputs", inputs);
  for (const char* k : {"frames", "frames_ok", "frames_all_points", "frames_prior", "frames_skipped",
                        "points_read", "map_points", "map_ground_points", "map_noise_points", "map_segments"})
    h += row(k, fixedOrDash(numberAfter(j, k), 0));
  h += row("trajectory", formatFixed(s.pathLength, 1) + " m over " + std::to_string(s.poses) + " poses");
  h += "</table></div><div><h3>Classes</h3><table><tr><th class=l>class</th><th>segments</th></tr>";
  for (const auto& [c, n] : s.classes)
    h += "<tr><td class=l>" + htmlEscape(c) + "</td><td>" + std::to_string(n) + "</td></tr>";
  h += "</table>";
  if (s.scored)
    h += "<p>classification against the truth: " +
         formatFixed(100.0 * double(s.correct) / double(s.scored), 1) + " % of " + std::to_string(s.scored) +
         " segments</p>";
  h += "</div><div><h3>Quality</h3><table>";
  h += row("ATE (m)", fixedOrDash(numberAfter(j, "ate_rmse_m"), 4));
  const auto ground = j.find("\"map_ground\"");
  h += row("map ground F1",
           ground == std::string::npos ? "-" : fixedOrDash(numberAfter(j.substr(ground), "f1"), 4));
  h += row("per-scan ground F1 (mean)", fixedOrDash(numberAfter(j, "mean_frame_ground_f1"), 4));
  h += "</table><h3>Timings</h3><table><tr><th class=l>stage</th><th>s</th></tr>";
  for (const auto& [stage, value] : objectMembers(s.timings, "stages_s"))
    h += "<tr><td class=l>" + htmlEscape(stage) + "</td><td>" + htmlEscape(value) + "</td></tr>";
  h += "</table></div></div>\n<h3>Map</h3><img class=map alt='map of " + htmlEscape(s.name) + "' src='" +
       s.picture + "'>\n";
  if (!s.thumbnails.empty()) {
    h += "<details><summary>Segments (" + std::to_string(s.thumbnails.size()) +
         ", seen from above)</summary><div class=row>";
    for (const auto& [caption, uri] : s.thumbnails)
      h += "<figure><img alt='segment " + htmlEscape(caption) + "' width=64 height=64 src='" + uri +
           "'><figcaption>" + htmlEscape(caption) + "</figcaption></figure>";
    h += "</div></details>\n";
  }
  const auto warnings = stringArray(j, "warnings");
  h += "<h3>Warnings</h3>" + std::string(warnings.empty() ? "<p>none</p>" : "<ul>");
  for (const auto& w : warnings) h += "<li>" + htmlEscape(w) + "</li>";
  if (!warnings.empty()) h += "</ul>";
  h += "\n<details><summary>Parameters</summary><table>";
  for (const auto& [k, v] : objectMembers(j, "parameters")) h += row(k, v);
  return h + "</table></details>\n";
}

std::string sectionJson(const Section& s) {
  const std::string& j = s.summary;
  std::string json = "{\"name\": \"" + jsonEscape(s.name) + "\", \"map\": \"" + jsonEscape(s.dir) + "\"";
  for (const char* k :
       {"frames", "frames_ok", "frames_skipped", "map_points", "map_segments", "ate_rmse_m"}) {
    const double v = numberAfter(j, k);
    json += std::string(", \"") + k +
            "\": " + (std::isfinite(v) ? formatFixed(v, v == std::floor(v) ? 0 : 6) : "null");
  }
  json += ", \"path_length_m\": " + formatFixed(s.pathLength, 3) + ", \"classes\": {";
  bool first = true;
  for (const auto& [c, n] : s.classes) {
    json += std::string(first ? "" : ", ") + "\"" + jsonEscape(c) + "\": " + std::to_string(n);
    first = false;
  }
  json += "}, \"classification_scored\": " + std::to_string(s.scored) +
          ", \"classification_correct\": " + std::to_string(s.correct) +
          ", \"warnings\": " + std::to_string(stringArray(j, "warnings").size()) + "}";
  return json;
}

}  // namespace

MissionReportFiles buildMissionReport(const std::vector<std::string>& mapDirs, double pictureScale) {
  if (mapDirs.empty()) throw UsageError("report needs at least one map folder");
  std::vector<Section> sections;
  for (const auto& dir : mapDirs) sections.push_back(readSection(dir, pictureScale));
  MissionReportFiles out;
  out.maps = sections.size();
  out.pictures = 0;
  for (const auto& s : sections) out.pictures += 1 + s.thumbnails.size();
  double points = 0, length = 0;
  std::size_t segments = 0, scored = 0, correct = 0;
  for (const auto& s : sections) {
    const double mapPoints = numberAfter(s.summary, "map_points");
    points += std::isfinite(mapPoints) ? mapPoints : 0;
    length += s.pathLength;
    for (const auto& [c, n] : s.classes) segments += n;
    scored += s.scored;
    correct += s.correct;
  }
  std::string h = htmlPageStart("Sieve mission report");
  h += "<h1>Sieve mission report</h1>\n<p>" + std::to_string(sections.size()) + " map folder(s). " +
       htmlImageCheckSpan() + ".</p>\n<h2>Totals</h2><table>" + row("maps", std::to_string(sections.size())) +
       row("map points", formatFixed(points, 0)) + row("segments", std::to_string(segments)) +
       row("trajectory", formatFixed(length, 1) + " m");
  if (scored)
    h += row("classification against the truth",
             formatFixed(100.0 * double(correct) / double(scored), 1) + " % of " + std::to_string(scored));
  h += "</table>\n";
  std::string json = "{\n  \"kind\": \"mission\",\n  \"maps\": [";
  for (std::size_t k = 0; k < sections.size(); ++k) {
    h += sectionHtml(sections[k]);
    json += std::string(k ? "," : "") + "\n    " + sectionJson(sections[k]);
  }
  json += "\n  ],\n  \"totals\": {\"maps\": " + std::to_string(sections.size()) +
          ", \"map_points\": " + formatFixed(points, 0) + ", \"segments\": " + std::to_string(segments) +
          ", \"path_length_m\": " + formatFixed(length, 3) +
          ", \"classification_scored\": " + std::to_string(scored) +
          ", \"classification_correct\": " + std::to_string(correct) + "}\n}\n";
  out.html = h + htmlPageEnd();
  out.json = json;
  return out;
}

void writeMissionReport(const MissionReportFiles& report, const std::string& htmlPath) {
  fs::path json = fs::path(htmlPath);
  json.replace_extension(".json");
  if (json == fs::path(htmlPath)) json += ".json";
  AtomicFile html(htmlPath), data(json.string());
  html.write(report.html);
  data.write(report.json);
  html.commit();
  data.commit();
}

}  // namespace sieve

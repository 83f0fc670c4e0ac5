#include "batch_classification.h"

#include <chrono>
#include <filesystem>
#include <map>
#include <set>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../io/cloud_io.h"
#include "../io/segment_set.h"
#include "segment_classification.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

bool isMapFolderPath(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p / "summary.json", ec) && fs::exists(p / "poses.txt", ec);
}

// The input's name for its output sub-folder, unique among the batch's.
std::string uniqueName(const std::string& input, std::set<std::string>& taken) {
  fs::path p(input);
  if (p.filename().empty()) p = p.parent_path();
  std::string base = p.filename().string();
  if (base.empty() || base == "." || base == "..") base = "input";
  std::string name = base;
  for (int k = 2; !taken.insert(name).second; ++k) name = base + "_" + std::to_string(k);
  return name;
}

// The classes a map folder's truth.csv gives its segments (by file), when it was mapped with --truth.
std::map<std::string, std::string> truthByFile(const fs::path& segmentsDir) {
  std::map<std::string, std::string> truth;
  std::error_code ec;
  if (!fs::exists(segmentsDir / "truth.csv", ec)) return truth;
  // Only the table is needed; readSegmentSet would read every cloud a second time.
  const std::string text = readWholeFile((segmentsDir / "truth.csv").string());
  std::size_t pos = text.find('\n');
  while (pos != std::string::npos && pos + 1 < text.size()) {
    const std::size_t end = text.find('\n', pos + 1);
    const std::string line = text.substr(pos + 1, (end == std::string::npos ? text.size() : end) - pos - 1);
    const std::size_t a = line.find(','), b = a == std::string::npos ? a : line.find(',', a + 1);
    if (b != std::string::npos) truth[line.substr(0, a)] = line.substr(a + 1, b - a - 1);
    pos = end;
  }
  return truth;
}

ClassifiedInput readInput(const std::string& input, const ClassifyParams& params, bool withSpin) {
  ClassifiedInput in;
  in.input = input;
  const fs::path p(input);
  std::error_code ec;
  if (!fs::is_directory(p, ec)) throw InputError(input, "not a folder: give a segment set or a map folder");
  in.mapFolder = isMapFolderPath(p);
  if (in.mapFolder) {
    if (!fs::is_directory(p / "segments", ec))
      throw InputError(input, "is a map folder without segments/ (map it again with this sieve)");
    in.dir = (p / "segments").string();
  } else {
    in.dir = input;
  }
  auto set = io::readSegmentSet(in.dir);
  // A map folder's labels.csv holds earlier predictions, not truth: its truth, if any, is truth.csv.
  std::map<std::string, std::string> truth;
  if (in.mapFolder) truth = truthByFile(in.dir);
  for (auto& s : set) {
    const std::string label = in.mapFolder ? (truth.count(s.file) ? truth[s.file] : std::string()) : s.label;
    in.objects.push_back(
        makeClassObject(s.file, label, s.cloud, s.hasGroundZ ? s.groundZ : NAN, params, withSpin));
    in.segments.push_back(s.id);
  }
  return in;
}

// Rewrites column `column` (0-based) of a CSV table by the first column's value (a segment id, or a file).
std::string replaceColumn(const std::string& text, std::size_t keyColumn, std::size_t column,
                          const std::map<std::string, std::string>& values, const std::string& path) {
  std::string out;
  std::size_t pos = 0, row = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(pos, end - pos);
    pos = end + 1;
    if (row++ > 0 && !line.empty()) {
      std::vector<std::string> fields(1);
      for (char c : line) {
        if (c == ',')
          fields.emplace_back();
        else
          fields.back().push_back(c);
      }
      if (fields.size() <= std::max(keyColumn, column))
        throw InputError(path, "row " + std::to_string(row) + " has too few columns");
      const auto it = values.find(fields[keyColumn]);
      if (it != values.end()) fields[column] = it->second;
      line.clear();
      for (std::size_t k = 0; k < fields.size(); ++k) line += (k ? "," : "") + fields[k];
    }
    out += line + "\n";
  }
  return out;
}

}  // namespace

ClassifyBatch classifyBatch(const std::vector<std::string>& inputs, const std::string& templatesDir,
                            ClassifyMethod method, const ClassifyParams& params) {
  if (inputs.empty()) throw UsageError("classify needs at least one input");
  ClassifyBatch batch;
  batch.method = method;
  batch.params = params;
  const bool withSpin = method == ClassifyMethod::SpinImages;
  const auto start = std::chrono::steady_clock::now();
  batch.templatesDir = templatesDir.empty() ? defaultTemplateDir() : templatesDir;
  batch.templates = loadTemplates(batch.templatesDir, params, withSpin);
  batch.templateSeconds = secondsSince(start);
  std::set<std::string> taken;
  for (const auto& input : inputs) {
    const auto t = std::chrono::steady_clock::now();
    ClassifiedInput in = readInput(input, params, withSpin);
    in.name = uniqueName(input, taken);
    in.predictions = classifyObjects(in.objects, batch.templates, method, params);
    in.seconds = secondsSince(t);
    batch.inputs.push_back(std::move(in));
  }
  return batch;
}

std::string resultsCsv(const ClassifyBatch& batch, const ClassifiedInput& in) {
  std::string csv = "file,segment,predicted,score,template,overlap,method\n";
  for (std::size_t k = 0; k < in.objects.size(); ++k) {
    const Prediction& p = in.predictions[k];
    const bool matched = p.reference >= 0;
    csv +=
        in.objects[k].name + "," + std::to_string(in.segments[k]) + "," + p.predicted + "," +
        (matched ? formatFixed(p.score, 4) : std::string()) + "," +
        (matched ? batch.templates[std::size_t(p.reference)].name : std::string()) + "," +
        (matched && batch.method == ClassifyMethod::TemplateIcp ? formatFixed(p.overlap, 3) : std::string()) +
        "," + classifyMethodName(batch.method) + "\n";
  }
  return csv;
}

void writeMapClasses(const std::string& mapDir, const std::vector<std::uint32_t>& segments,
                     const std::vector<std::string>& classes) {
  const fs::path dir(mapDir);
  std::map<std::uint32_t, std::uint8_t> codeOf;
  std::map<std::string, std::string> byId, byFile;
  for (std::size_t k = 0; k < segments.size() && k < classes.size(); ++k) {
    const std::string name = classes[k] == "unknown" ? std::string() : classes[k];
    codeOf[segments[k]] = name.empty() ? std::uint8_t(1) : io::segmentSetClassCode(name);
    byId[std::to_string(segments[k])] = classes[k];  // segments.csv says unknown; labels.csv leaves it empty
    byFile[io::segmentFileName(segments[k])] = name;
  }
  // map.ply: the object points of each classified segment take its class; ground and noise keep theirs.
  const std::string mapPly = (dir / "map.ply").string();
  PointCloud map = io::readCloud(mapPly);
  if (map.segment.size() != map.size() || map.classification.size() != map.size())
    throw InputError(mapPly, "has no classification and segment columns: not a map folder's map");
  for (std::size_t i = 0; i < map.size(); ++i) {
    const std::uint8_t c = map.classification[i];
    if (map.segment[i] == 0 || c == 2 || c == 7) continue;
    const auto it = codeOf.find(map.segment[i]);
    if (it != codeOf.end()) map.classification[i] = it->second;
  }
  const std::string segmentsCsv = (dir / "segments.csv").string();
  const std::string labelsCsv = (dir / "segments" / "labels.csv").string();
  const std::string table = replaceColumn(readWholeFile(segmentsCsv), 0, 1, byId, segmentsCsv);
  const std::string labels = replaceColumn(readWholeFile(labelsCsv), 0, 1, byFile, labelsCsv);
  // Every file complete beside its target before the first rename.
  const std::string mapTemp = mapPly + ".classified.ply";
  io::writeCloud(map, mapTemp);
  AtomicFile tableFile(segmentsCsv), labelsFile(labelsCsv);
  tableFile.write(table);
  labelsFile.write(labels);
  std::error_code ec;
  fs::rename(mapTemp, mapPly, ec);
  if (ec) {
    fs::remove(mapTemp, ec);
    throw InputError(mapPly, "cannot replace it: " + ec.message());
  }
  tableFile.commit();
  labelsFile.commit();
}

std::string classifyMapFolder(const std::string& mapDir, const std::string& templatesDir,
                              ClassifyMethod method, const ClassifyParams& params) {
  const ClassifyBatch batch = classifyBatch({mapDir}, templatesDir, method, params);
  const ClassifiedInput& in = batch.inputs.front();
  std::vector<std::string> classes;
  std::map<std::string, std::size_t> counts;
  for (const auto& p : in.predictions) {
    classes.push_back(p.predicted);
    ++counts[p.predicted];
  }
  writeMapClasses(mapDir, in.segments, classes);
  std::string text;
  auto order = io::segmentSetClasses();
  order.push_back("unknown");
  for (const auto& c : order)
    if (counts[c]) text += (text.empty() ? "" : ", ") + std::to_string(counts[c]) + " " + c;
  return text.empty() ? "no segments" : text;
}

}  // namespace sieve

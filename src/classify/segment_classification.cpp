#include "segment_classification.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>

#include "../core/errors.h"
#include "../core/format.h"
#include "../core/timing.h"
#include "../io/segment_set.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

std::string methodTitle(const Evaluation& e) {
  return e.k > 0 ? std::string(e.method) + " (K = " + std::to_string(e.k) + ")" : std::string(e.method);
}

}  // namespace

LabelledSetPath resolveLabelledSet(const std::string& path, const std::string& labels) {
  std::error_code ec;
  LabelledSetPath r{path, labels.empty() ? "labels.csv" : labels};
  const fs::path p(path);
  if (fs::exists(p / "summary.json", ec) && fs::is_directory(p / "segments", ec)) {
    // A map folder: its segment set, with the true classes when it was mapped with --truth.
    r.dir = (p / "segments").string();
    if (labels.empty() && fs::exists(p / "segments" / "truth.csv", ec)) r.labels = "truth.csv";
  }
  return r;
}

std::vector<ClassObject> loadSegmentSet(const std::string& dir, const ClassifyParams& params, bool withSpin,
                                        const std::string& labelsFile) {
  const auto set = io::readSegmentSet(dir, labelsFile);
  std::vector<ClassObject> objects(set.size());
  for (std::size_t k = 0; k < set.size(); ++k) {
    const auto& s = set[k];
    objects[k] = makeClassObject(s.file, s.label, s.cloud, s.hasGroundZ ? s.groundZ : NAN, params, withSpin);
  }
  return objects;
}

std::vector<ClassObject> loadTemplates(const std::string& dir, const ClassifyParams& params, bool withSpin) {
  auto templates = loadSegmentSet(dir, params, withSpin);
  if (templates.empty()) throw InputError(dir, "holds no templates");
  for (const auto& t : templates)
    if (t.label.empty())
      throw InputError(dir, "template " + t.name + " has no class (a library names every one)");
  return templates;
}

std::string defaultTemplateDir() {
  std::vector<std::string> folders;
  if (const char* env = std::getenv("SIEVE_TEMPLATE_DIR")) folders.emplace_back(env);
#ifdef SIEVE_SOURCE_TEMPLATE_DIR
  folders.emplace_back(SIEVE_SOURCE_TEMPLATE_DIR);
#endif
#ifdef SIEVE_INSTALL_TEMPLATE_DIR
  folders.emplace_back(SIEVE_INSTALL_TEMPLATE_DIR);
#endif
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) folders.push_back((self.parent_path().parent_path() / "share/sieve/templates/default").string());
  for (const auto& f : folders)
    if (fs::exists(fs::path(f) / "labels.csv", ec)) return f;
  throw UsageError("no default templates found (looked in " + std::to_string(folders.size()) +
                   " places); give --templates DIR");
}

LeaveOneOutReport evaluateClassification(const std::string& segmentsPath, const std::string& labelsFile,
                                         const std::string& method, const ClassifyParams& params,
                                         std::size_t minClassSegments, const std::vector<int>& ks) {
  if (method != "icp" && method != "spin" && method != "pca" && method != "all")
    throw UsageError("method must be icp, spin, pca or all, not '" + method + "'");
  LeaveOneOutReport report;
  const LabelledSetPath where = resolveLabelledSet(segmentsPath, labelsFile);
  const std::string& segmentsDir = where.dir;
  report.segments = segmentsDir;
  report.labels = where.labels;
  const bool spin = method == "spin" || method == "all";
  auto objects = loadSegmentSet(segmentsDir, params, spin, where.labels);
  // [B]'s protocol: only the classes with enough segments to leave one out of.
  std::map<std::string, std::size_t> counts;
  for (const auto& o : objects)
    if (!o.label.empty()) ++counts[o.label];
  for (const auto& c : io::segmentSetClasses())
    if (counts[c] >= minClassSegments) report.classes.push_back(c);
  for (auto& o : objects) {
    if (std::find(report.classes.begin(), report.classes.end(), o.label) != report.classes.end())
      report.objects.push_back(std::move(o));
    else
      ++report.leftOut;
  }
  if (report.objects.size() < 2)
    throw InputError(segmentsDir, "holds fewer than two labelled segments of classes with at least " +
                                      std::to_string(minClassSegments) + " segments");
  if (method == "icp" || method == "all")
    report.evaluations.push_back(leaveOneOut(report.objects, ClassifyMethod::TemplateIcp, params));
  if (spin)
    for (auto& e : leaveOneOutKnn(report.objects, ClassifyMethod::SpinImages, params, ks))
      report.evaluations.push_back(std::move(e));
  if (method == "pca" || method == "all")
    for (auto& e : leaveOneOutKnn(report.objects, ClassifyMethod::Pca, params, ks))
      report.evaluations.push_back(std::move(e));
  return report;
}

std::string toText(const LeaveOneOutReport& r) {
  std::string text =
      "leave-one-out over " + std::to_string(r.objects.size()) + " segments of " + r.segments + " (";
  for (std::size_t k = 0; k < r.classes.size(); ++k) text += (k ? ", " : "") + r.classes[k];
  text += "; " + std::to_string(r.leftOut) + " of other classes left out)\n";
  for (const auto& e : r.evaluations) {
    text += "\n" + methodTitle(e) + ": accuracy " + formatFixed(100 * e.accuracy, 1) + " % (" +
            formatFixed(e.seconds, 3) + " s)\n";
    text += "  class        precision  recall   segments\n";
    for (const auto& c : e.classes) {
      char line[160];
      std::snprintf(line, sizeof line, "  %-12s %-10s %-8s %zu\n", c.label.c_str(),
                    formatFixed(c.precision(), 3).c_str(), formatFixed(c.recall(), 3).c_str(), c.truth);
      text += line;
    }
    text += "  confusion (rows true, columns predicted):\n  " + std::string(12, ' ');
    for (const auto& l : e.labels) {
      char cell[32];
      std::snprintf(cell, sizeof cell, " %10s", l.c_str());
      text += cell;
    }
    text += "\n";
    for (std::size_t i = 0; i + 1 < e.labels.size(); ++i) {
      char head[32];
      std::snprintf(head, sizeof head, "  %-12s", e.labels[i].c_str());
      text += head;
      for (std::size_t j = 0; j < e.labels.size(); ++j) {
        char cell[32];
        std::snprintf(cell, sizeof cell, " %10zu", e.confusion[i][j]);
        text += cell;
      }
      text += "\n";
    }
  }
  return text;
}

namespace {
std::string quoted(const std::string& s) {
  return "\"" + jsonEscape(s) + "\"";
}
}  // namespace

std::string confusionJson(const Evaluation& e, int decimals) {
  std::string json = "\"labels\": [";
  for (std::size_t k = 0; k < e.labels.size(); ++k) json += (k ? ", " : "") + quoted(e.labels[k]);
  json += "], \"confusion\": [";
  for (std::size_t i = 0; i < e.confusion.size(); ++i) {
    json += i ? ", [" : "[";
    for (std::size_t j = 0; j < e.confusion[i].size(); ++j)
      json += (j ? ", " : "") + std::to_string(e.confusion[i][j]);
    json += "]";
  }
  json += "], \"per_class\": [";
  for (std::size_t k = 0; k < e.classes.size(); ++k) {
    const auto& c = e.classes[k];
    json += std::string(k ? ", " : "") + "{\"class\": " + quoted(c.label) +
            ", \"precision\": " + formatFixed(c.precision(), decimals) +
            ", \"recall\": " + formatFixed(c.recall(), decimals) +
            ", \"segments\": " + std::to_string(c.truth) + "}";
  }
  return json + "]";
}

std::string toJson(const LeaveOneOutReport& r) {
  std::string json = "{\"segments\": " + quoted(r.segments) +
                     ", \"scored\": " + std::to_string(r.objects.size()) +
                     ", \"left_out\": " + std::to_string(r.leftOut) + ", \"classes\": [";
  for (std::size_t k = 0; k < r.classes.size(); ++k) json += (k ? ", " : "") + quoted(r.classes[k]);
  json += "], \"methods\": [";
  for (std::size_t m = 0; m < r.evaluations.size(); ++m) {
    const auto& e = r.evaluations[m];
    json += std::string(m ? ", " : "") + "{\"method\": " + quoted(e.method) +
            ", \"k\": " + std::to_string(e.k) + ", \"accuracy\": " + formatFixed(e.accuracy, 6) +
            ", \"seconds\": " + formatFixed(e.seconds, 4) + ", " + confusionJson(e, 6);
    json += ", \"per_segment\": [";
    for (std::size_t i = 0; i < e.predictions.size(); ++i) {
      const auto& p = e.predictions[i];
      json += std::string(i ? ", " : "") + "{\"file\": " + quoted(r.objects[i].name) +
              ", \"true\": " + quoted(r.objects[i].label) + ", \"predicted\": " + quoted(p.predicted) +
              ", \"reference\": " + quoted(p.reference >= 0 ? r.objects[std::size_t(p.reference)].name : "") +
              ", \"score\": " + formatFixed(p.score, 6) + ", \"overlap\": " + formatFixed(p.overlap, 4) + "}";
    }
    json += "]}";
  }
  return json + "]}";
}

}  // namespace sieve

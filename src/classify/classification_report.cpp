#include "classification_report.h"

#include <cmath>
#include <filesystem>
#include <map>

#include "../core/atomic_file.h"
#include "../core/csv.h"
#include "../core/errors.h"
#include "../core/format.h"
#include "../core/partial_folder.h"
#include "../core/timing.h"
#include "../io/segment_set.h"
#include "../report/alignment_picture.h"
#include "../report/html_page.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

std::string quoted(const std::string& s) {
  return "\"" + jsonEscape(s) + "\"";
}

std::string methodTitle(const Evaluation& e) {
  return e.k > 0 ? e.method + " (K = " + std::to_string(e.k) + ")" : e.method;
}

bool anyLabelled(const std::vector<ClassObject>& objects) {
  for (const auto& o : objects)
    if (!o.label.empty()) return true;
  return false;
}

ReportMethod methodOf(const std::vector<ClassObject>& objects, Evaluation e) {
  ReportMethod m;
  m.scored = anyLabelled(objects);
  if (m.scored) scoreEvaluation(objects, e);
  m.evaluation = std::move(e);
  return m;
}

std::string referenceName(const ReportSection& s, const Prediction& p) {
  return p.reference >= 0 && s.references ? (*s.references)[std::size_t(p.reference)].name : std::string();
}

// The test over its reference in the reference's frame: the alignment template ICP found, or (KNN methods)
// both as prepared, centred over the ground.
RgbImage pictureOf(const ReportSection& s, std::size_t i, const ReportMethod& m, int size) {
  const ObjectCloud& test = (*s.objects)[i].cloud;
  const Prediction& p = m.evaluation.predictions[i];
  std::vector<Eigen::Vector3f> moved, reference;
  const bool aligned = m.evaluation.method == "icp" && p.reference >= 0;
  const double c = std::cos(p.yaw), sn = std::sin(p.yaw);
  for (const auto& q : test.points)
    moved.push_back(aligned ? Eigen::Vector3f(float(c * q.x() - sn * q.y() + p.translation.x()),
                                              float(sn * q.x() + c * q.y() + p.translation.y()), q.z())
                            : q);
  if (p.reference >= 0 && s.references) reference = (*s.references)[std::size_t(p.reference)].cloud.points;
  return drawAlignment(moved, reference, size);
}

std::map<std::string, std::size_t> countsOf(const std::vector<Prediction>& predictions) {
  std::map<std::string, std::size_t> counts;
  for (const auto& p : predictions) ++counts[p.predicted];
  return counts;
}

std::vector<std::string> reportClasses() {
  auto order = io::segmentSetClasses();
  order.push_back("unknown");
  return order;
}

std::string confusionHtml(const Evaluation& e) {
  std::string h = "<div><h4>" + htmlEscape(methodTitle(e)) + ": accuracy " +
                  formatFixed(100 * e.accuracy, 1) + " %</h4><table><tr><th class=l>true \\ predicted</th>";
  for (const auto& l : e.labels) h += "<th>" + htmlEscape(l) + "</th>";
  h += "<th>recall</th></tr>";
  for (std::size_t i = 0; i + 1 < e.labels.size(); ++i) {
    h += "<tr><th class=l>" + htmlEscape(e.labels[i]) + "</th>";
    for (std::size_t j = 0; j < e.labels.size(); ++j) {
      const std::size_t n = e.confusion[i][j];
      h += std::string("<td") + (n ? (i == j ? " class=diag" : " class=off") : "") + ">" + std::to_string(n) +
           "</td>";
    }
    h += "<td>" + formatFixed(e.classes[i].recall(), 3) + "</td></tr>";
  }
  h += "<tr><th class=l>precision</th>";
  for (std::size_t j = 0; j + 1 < e.labels.size(); ++j)
    h += "<td>" + formatFixed(e.classes[j].precision(), 3) + "</td>";
  return h + "<td></td><td></td></tr></table></div>";
}

}  // namespace

ClassificationReport reportOf(const ClassifyBatch& batch) {
  ClassificationReport r;
  r.kind = "classify";
  r.templates = batch.templatesDir;
  r.timings.emplace_back("templates", batch.templateSeconds);
  for (const auto& in : batch.inputs) {
    ReportSection s;
    s.name = in.name;
    s.input = in.input;
    s.objects = &in.objects;
    s.segments = in.segments;
    s.references = &batch.templates;
    s.seconds = in.seconds;
    Evaluation e;
    e.method = classifyMethodName(batch.method);
    e.k = batch.method == ClassifyMethod::TemplateIcp ? 0 : batch.params.k;
    e.predictions = in.predictions;
    e.seconds = in.seconds;
    s.methods.push_back(methodOf(in.objects, std::move(e)));
    r.timings.emplace_back(in.name, in.seconds);
    r.sections.push_back(std::move(s));
  }
  return r;
}

ClassificationReport reportOf(const LeaveOneOutReport& loo) {
  ClassificationReport r;
  r.kind = "leave-one-out";
  r.templates = loo.segments;
  ReportSection s;
  s.name = fs::path(loo.segments).filename().string();
  s.input = loo.segments;
  s.objects = &loo.objects;
  s.references = &loo.objects;
  for (const auto& o : loo.objects) (void)o, s.segments.push_back(0);
  for (const auto& e : loo.evaluations) {
    ReportMethod m;
    m.evaluation = e;
    m.scored = true;
    s.methods.push_back(std::move(m));
    r.timings.emplace_back(methodTitle(e), e.seconds);
  }
  r.sections.push_back(std::move(s));
  return r;
}

std::string reportJson(const ClassificationReport& r) {
  std::string json = "{\n  \"kind\": " + quoted(r.kind) + ",\n  \"templates\": " + quoted(r.templates) +
                     ",\n  \"sections\": [";
  std::map<std::string, std::size_t> totals;
  std::size_t segments = 0;
  for (std::size_t k = 0; k < r.sections.size(); ++k) {
    const ReportSection& s = r.sections[k];
    json += std::string(k ? "," : "") + "\n    {\"name\": " + quoted(s.name) +
            ", \"input\": " + quoted(s.input) + ", \"segments\": " + std::to_string(s.objects->size()) +
            ", \"methods\": [";
    for (std::size_t m = 0; m < s.methods.size(); ++m) {
      const Evaluation& e = s.methods[m].evaluation;
      json += std::string(m ? ", " : "") + "\n      {\"method\": " + quoted(e.method) +
              ", \"k\": " + std::to_string(e.k) + ", \"counts\": {";
      const auto counts = countsOf(e.predictions);
      bool first = true;
      for (const auto& c : reportClasses())
        if (counts.count(c)) {
          json += std::string(first ? "" : ", ") + quoted(c) + ": " + std::to_string(counts.at(c));
          first = false;
          if (m == 0) totals[c] += counts.at(c);
        }
      json += "}";
      if (s.methods[m].scored)
        json += ", \"accuracy\": " + formatFixed(e.accuracy, 4) + ", " + confusionJson(e, 4);
      json += ", \"per_segment\": [";
      for (std::size_t i = 0; i < e.predictions.size(); ++i) {
        const Prediction& p = e.predictions[i];
        const ClassObject& o = (*s.objects)[i];
        json += std::string(i ? "," : "") + "\n        {\"file\": " + quoted(o.name) +
                ", \"segment\": " + std::to_string(s.segments[i]) +
                ", \"points\": " + std::to_string(o.cloud.points.size()) + ", \"truth\": " + quoted(o.label) +
                ", \"predicted\": " + quoted(p.predicted) + ", \"template\": " + quoted(referenceName(s, p)) +
                ", \"score\": " + formatFixed(p.score, 4);
        if (e.method == "icp")
          json += ", \"error_sum\": " + formatFixed(p.errorSum, 3) +
                  ", \"overlap\": " + formatFixed(p.overlap, 3);
        json += "}";
      }
      json += "]}";
    }
    segments += s.objects->size();
    json += "]}";
  }
  json += "\n  ],\n  \"totals\": {\"inputs\": " + std::to_string(r.sections.size()) +
          ", \"segments\": " + std::to_string(segments) + ", \"counts\": {";
  bool first = true;
  for (const auto& c : reportClasses())
    if (totals.count(c)) {
      json += std::string(first ? "" : ", ") + quoted(c) + ": " + std::to_string(totals.at(c));
      first = false;
    }
  return json + "}}\n}\n";
}

std::string reportCsv(const ClassificationReport& r) {
  std::string csv = "input,file,segment,points,truth,method,k,predicted,template,score,overlap\n";
  for (const auto& s : r.sections)
    for (const auto& m : s.methods) {
      const Evaluation& e = m.evaluation;
      for (std::size_t i = 0; i < e.predictions.size(); ++i) {
        const Prediction& p = e.predictions[i];
        const ClassObject& o = (*s.objects)[i];
        csv += csvField(s.name) + "," + csvField(o.name) + "," + std::to_string(s.segments[i]) + "," +
               std::to_string(o.cloud.points.size()) + "," + o.label + "," + e.method + "," +
               std::to_string(e.k) + "," + p.predicted + "," + csvField(referenceName(s, p)) + "," +
               (p.reference >= 0 ? formatFixed(p.score, 4) : std::string()) + "," +
               (p.reference >= 0 && e.method == "icp" ? formatFixed(p.overlap, 3) : std::string()) + "\n";
      }
    }
  return csv;
}

std::string reportHtml(const ClassificationReport& r) {
  std::string h = htmlPageStart("Sieve classification report");
  h += "<h1>Sieve classification report</h1>\n<p>" +
       std::string(r.kind == "classify" ? "Classified against the templates in " : "Leave-one-out over ") +
       "<code>" + htmlEscape(r.templates) + "</code>. " + htmlImageCheckSpan() + ".</p>\n";
  h += "<p class=legend>Pictures: top view (x y) and side view (x z, ground grey) of each segment "
       "<span style='background:#e64628'></span>test over <span style='background:#3c6edc'></span>its "
       "template, "
       "in the template's frame after template ICP (for the KNN methods: the nearest reference, "
       "unaligned).</p>\n";
  // The batch at a glance: per input the classes found.
  h += "<h2>Summary</h2><table><tr><th class=l>input</th><th>segments</th>";
  for (const auto& c : reportClasses()) h += "<th>" + c + "</th>";
  h += "<th>accuracy</th></tr>";
  for (const auto& s : r.sections) {
    const Evaluation& e = s.methods.front().evaluation;
    const auto counts = countsOf(e.predictions);
    h += "<tr><td class=l>" + htmlEscape(s.name) + "</td><td>" + std::to_string(s.objects->size()) + "</td>";
    for (const auto& c : reportClasses())
      h += "<td>" + std::to_string(counts.count(c) ? counts.at(c) : 0) + "</td>";
    h += "<td>" + (s.methods.front().scored ? formatFixed(100 * e.accuracy, 1) + " %" : std::string("-")) +
         "</td></tr>";
  }
  h += "</table>\n<h3>Timings</h3><table><tr><th class=l>stage</th><th>s</th></tr>";
  for (const auto& [stage, seconds] : r.timings)
    h += "<tr><td class=l>" + htmlEscape(stage) + "</td><td>" + formatFixed(seconds, 3) + "</td></tr>";
  h += "</table>\n";
  for (const auto& s : r.sections) {
    h += "<h2>" + htmlEscape(s.name) + "</h2><p><code>" + htmlEscape(s.input) +
         "</code>: " + std::to_string(s.objects->size()) + " segments.</p>\n";
    bool scored = false;
    for (const auto& m : s.methods) scored = scored || m.scored;
    if (scored) {
      h += "<h3>Confusion matrices</h3><div class=row>";
      for (const auto& m : s.methods)
        if (m.scored) h += confusionHtml(m.evaluation);
      h += "</div>\n";
    }
    const ReportMethod& pictured = s.methods.front();
    h += "<h3>Segments (" + htmlEscape(methodTitle(pictured.evaluation)) +
         ")</h3><table><tr><th class=l>segment</th>"
         "<th>points</th><th class=l>true</th><th class=l>predicted</th>";
    for (std::size_t m = 1; m < s.methods.size(); ++m)
      h += "<th class=l>" + htmlEscape(methodTitle(s.methods[m].evaluation)) + "</th>";
    h += "<th class=l>template</th><th>error (m)</th><th>overlap</th><th class=l>alignment: top, "
         "side</th></tr>\n";
    for (std::size_t i = 0; i < s.objects->size(); ++i) {
      const ClassObject& o = (*s.objects)[i];
      const Prediction& p = pictured.evaluation.predictions[i];
      const bool wrong = !o.label.empty() && o.label != p.predicted;
      h += std::string(wrong ? "<tr class=wrong>" : "<tr>") + "<td class=l>" + htmlEscape(o.name) +
           "</td><td>" + std::to_string(o.cloud.points.size()) + "</td><td class=l>" + htmlEscape(o.label) +
           "</td><td class=l>" + htmlEscape(p.predicted) + "</td>";
      for (std::size_t m = 1; m < s.methods.size(); ++m)
        h += "<td class=l>" + htmlEscape(s.methods[m].evaluation.predictions[i].predicted) + "</td>";
      const bool matched = p.reference >= 0;
      h += "<td class=l>" + htmlEscape(referenceName(s, p)) + "</td><td>" +
           (matched ? formatFixed(p.score, 3) : std::string()) + "</td><td>" +
           (matched && pictured.evaluation.method == "icp" ? formatFixed(p.overlap, 2) : std::string()) +
           "</td>";
      h += "<td class=l><img alt='" + htmlEscape(o.name) + "' width=" + std::to_string(2 * r.pictureSize) +
           " height=" + std::to_string(r.pictureSize) + " src='" +
           pngDataUri(pictureOf(s, i, pictured, r.pictureSize)) + "'></td></tr>\n";
    }
    h += "</table>\n";
  }
  return h + htmlPageEnd();
}

std::string timingsJson(const ClassificationReport& r) {
  std::string json = "{\"stages\": {";
  for (std::size_t k = 0; k < r.timings.size(); ++k)
    json += (k ? ", " : "") + quoted(r.timings[k].first) + ": " + formatFixed(r.timings[k].second, 4);
  return json + "}}\n";
}

void writeReportFiles(const ClassificationReport& report, const std::string& dir) {
  const std::pair<const char*, std::string> files[] = {{"report.json", reportJson(report)},
                                                       {"report.csv", reportCsv(report)},
                                                       {"report.html", reportHtml(report)},
                                                       {"timings.json", timingsJson(report)}};
  for (const auto& [name, text] : files) {
    AtomicFile f((fs::path(dir) / name).string());
    f.write(text);
    f.commit();
  }
}

void checkClassifyOutputTarget(const std::string& dir, const std::vector<std::string>& inputs) {
  std::error_code ec;
  for (const auto& in : inputs)
    if (fs::exists(in, ec) && fs::exists(dir, ec) && fs::equivalent(in, dir, ec))
      throw UsageError(dir + ": is an input; give another output folder");
  if (!fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw UsageError(dir + ": exists and is not a folder; give a new output folder");
  if (!fs::exists(fs::path(dir) / "report.json", ec) && !fs::is_empty(dir, ec))
    throw UsageError(dir +
                     ": exists and is not a classify output (no report.json); give a new or an empty folder");
}

void writeClassifyOutput(const ClassifyBatch& batch, const std::string& dir) {
  PartialFolder folder(dir);
  for (const auto& in : batch.inputs) {
    const fs::path sub = fs::path(folder.path()) / in.name;
    std::error_code ec;
    fs::create_directories(sub, ec);
    if (ec) throw InputError(sub.string(), "cannot create the folder: " + ec.message());
    AtomicFile results((sub / "results.csv").string());
    results.write(resultsCsv(batch, in));
    results.commit();
  }
  writeReportFiles(reportOf(batch), folder.path());
  for (const auto& in : batch.inputs) {
    if (!in.mapFolder) continue;
    std::vector<std::string> classes;
    for (const auto& p : in.predictions) classes.push_back(p.predicted);
    writeMapClasses(in.input, in.segments, classes);
  }
  folder.commit();
}

std::string classCountsText(const std::vector<Prediction>& predictions) {
  const auto counts = countsOf(predictions);
  std::string text;
  for (const auto& c : reportClasses())
    if (counts.count(c)) text += (text.empty() ? "" : ", ") + std::to_string(counts.at(c)) + " " + c;
  return std::to_string(predictions.size()) + " segments" + (text.empty() ? "" : ": " + text);
}

}  // namespace sieve

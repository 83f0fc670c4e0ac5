// The classification report (docs/classification.md): report.json, report.csv and a self-contained
// report.html (pictures embedded as PNG data URIs) for a `sieve classify` batch or a leave-one-out
// evaluation: per input the classes found, for labelled inputs each method's confusion matrix side by side
// with precision and recall, and per segment its best alignment pictured from above and from the side ([B]
// Fig. 4). report.json and report.csv are deterministic; timings go to timings.json and to the page.
#pragma once

#include <string>
#include <vector>

#include "batch_classification.h"
#include "segment_classification.h"

namespace sieve {

// One method's part of a report section.
struct ReportMethod {
  Evaluation evaluation;  // predictions, and when the input is labelled its scores (scored = true)
  bool scored = false;    // the input carried labels
};

// One input of the report (an input of a batch, or the set of a leave-one-out run).
struct ReportSection {
  std::string name, input;                               // its name in the report; the path given
  const std::vector<ClassObject>* objects = nullptr;     // the tests
  std::vector<std::uint32_t> segments;                   // their segment ids
  const std::vector<ClassObject>* references = nullptr;  // what they were matched to (templates, or the set)
  std::vector<ReportMethod> methods;                     // the first with alignments (icp) is pictured
  double seconds = 0;                                    // s, classifying it
};

// The batch classification report (report.json, report.csv, report.html; docs/report.md).
struct ClassificationReport {
  std::string kind;                     // classify | leave-one-out
  std::string templates;                // the library's folder (classify), or the set's (leave-one-out)
  std::vector<ReportSection> sections;  // one per input
  std::vector<std::pair<std::string, double>> timings;  // stage -> s
  int pictureSize = 120;                                // px: each of the two views of a segment
};

// The report of a batch, or of a leave-one-out run (which scores every method it ran).
ClassificationReport reportOf(const ClassifyBatch& batch);
ClassificationReport reportOf(const LeaveOneOutReport& loo);

// The report's files' texts (their formats: docs/report.md).
std::string reportJson(const ClassificationReport& report);   // every prediction and score
std::string reportCsv(const ClassificationReport& report);    // one row per object and method
std::string reportHtml(const ClassificationReport& report);   // one page, pictures inline
std::string timingsJson(const ClassificationReport& report);  // s per stage
// report.json, report.csv, report.html, timings.json into `dir` (which exists).
void writeReportFiles(const ClassificationReport& report, const std::string& dir);

// Fails (UsageError) when `dir` exists and is neither empty nor an earlier classify output (report.json), or
// is one of the inputs.
void checkClassifyOutputTarget(const std::string& dir, const std::vector<std::string>& inputs);
// OUT/NAME/results.csv per input and the batch report, as a whole (a partial folder renamed into place); map
// folders among the inputs updated in place (writeMapClasses) before it is.
void writeClassifyOutput(const ClassifyBatch& batch, const std::string& dir);

// "3 car, 1 pole, 2 unknown".
std::string classCountsText(const std::vector<Prediction>& predictions);

}  // namespace sieve

// Classification as the commands run it: segment sets and map folders read, prepared and classified against
// a template library, leave-one-out over a labelled set with every method, and their tables (text, JSON,
// CSV).
#pragma once

#include <string>
#include <vector>

#include "classifier.h"

namespace sieve {

// Where a labelled set is: a segment set folder as given, or a map folder's segments/ (its truth.csv when it
// was mapped with --truth and no other table is named). labels: the table's file name, empty for the default.
struct LabelledSetPath {
  std::string dir, labels;
};
LabelledSetPath resolveLabelledSet(const std::string& path, const std::string& labels = "");

// The objects of a segment set (io::readSegmentSet), prepared; spin images when `withSpin`.
std::vector<ClassObject> loadSegmentSet(const std::string& dir, const ClassifyParams& params, bool withSpin,
                                        const std::string& labelsFile = "labels.csv");

// A template library: a segment set with every class filled. Throws InputError for an empty library or a
// template without a class.
std::vector<ClassObject> loadTemplates(const std::string& dir, const ClassifyParams& params, bool withSpin);
// Where the default templates are: $SIEVE_TEMPLATE_DIR, the source tree's templates/default, the installed
// share/sieve/templates/default, share/sieve/templates/default beside the binary.
std::string defaultTemplateDir();

struct LeaveOneOutReport {
  std::string segments;                 // the set's folder
  std::string labels;                   // the table read in it (labels.csv, truth.csv)
  std::vector<std::string> classes;     // kept: those with at least min-class-segments segments
  std::size_t leftOut = 0;              // segments of the other classes (or unlabelled), not scored
  std::vector<ClassObject> objects;     // the scored ones
  std::vector<Evaluation> evaluations;  // icp, spin at each K, pca at each K
};

// `sieve evaluate classify`: methods icp, spin, pca or all; the KNN methods at K in ks.
// segmentsPath: a segment set or a map folder (resolveLabelledSet); labelsFile: empty for the default.
LeaveOneOutReport evaluateClassification(const std::string& segmentsPath, const std::string& labelsFile,
                                         const std::string& method, const ClassifyParams& params,
                                         std::size_t minClassSegments, const std::vector<int>& ks);
std::string toText(const LeaveOneOutReport& report);
// An evaluation's "labels", "confusion" (rows true, columns predicted) and "per_class" JSON members, the
// scores at `decimals`: what evaluate classify's JSON and the classify report share.
std::string confusionJson(const Evaluation& e, int decimals);
std::string toJson(const LeaveOneOutReport& report);

}  // namespace sieve

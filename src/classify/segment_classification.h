// Classification as the commands run it: segment sets and map folders read, prepared and classified against
// a template library, leave-one-out over a labelled set with every method, and their tables (text, JSON, CSV).
#pragma once

#include <string>
#include <vector>

#include "classifier.h"

namespace sieve {

// The objects of a segment set (io::readSegmentSet), prepared; spin images when `withSpin`.
std::vector<ClassObject> loadSegmentSet(const std::string& dir, const ClassifyParams& params, bool withSpin);

// A template library: a segment set with every class filled. Throws InputError for an empty library or a
// template without a class.
std::vector<ClassObject> loadTemplates(const std::string& dir, const ClassifyParams& params, bool withSpin);
// Where the default templates are: $SIEVE_TEMPLATE_DIR, the source tree's templates/default, the installed
// share/sieve/templates/default, share/sieve/templates/default beside the binary.
std::string defaultTemplateDir();

struct LeaveOneOutReport {
  std::string segments;                 // the set's folder
  std::vector<std::string> classes;     // kept: those with at least min-class-segments segments
  std::size_t leftOut = 0;              // segments of the other classes (or unlabelled), not scored
  std::vector<ClassObject> objects;     // the scored ones
  std::vector<Evaluation> evaluations;  // icp, spin at each K, pca at each K
};

// `sieve evaluate classify`: methods icp, spin, pca or all; the KNN methods at K in ks.
LeaveOneOutReport evaluateClassification(const std::string& segmentsDir, const std::string& method,
                                         const ClassifyParams& params, std::size_t minClassSegments,
                                         const std::vector<int>& ks);
std::string toText(const LeaveOneOutReport& report);
std::string toJson(const LeaveOneOutReport& report);

}  // namespace sieve

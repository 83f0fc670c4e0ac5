// Classification of segments ([B] §3-4, docs/classification.md): each test segment against a template library
// by ground-constrained template ICP (the best accepted template's class, `unknown` when none is accepted),
// or by K nearest neighbours over spin images or over the covariance's eigenvalues (PCA); and leave-one-out
// over a labelled set with a cache of the pairwise matches (each pair once, pairs in parallel).
#pragma once

#include <string>
#include <vector>

#include "../core/parameters.h"
#include "object_cloud.h"
#include "spin_images.h"
#include "template_icp.h"

namespace sieve {

// Paper [A]'s template ICP (2D, ground-constrained), or KNN over spin images or PCA shape features.
enum class ClassifyMethod { TemplateIcp, SpinImages, Pca };
ClassifyMethod classifyMethodFromName(const std::string& name);  // icp | spin | pca
const char* classifyMethodName(ClassifyMethod method);           // the name classifyMethodFromName takes

// Every classification parameter (classifyParameters lists them for configuration).
struct ClassifyParams {
  ObjectCloudParams object;  // how a segment's points are prepared (object_cloud.h)
  TemplateIcpParams icp;     // template ICP (template_icp.h)
  SpinImageParams spin;      // spin images (spin_image.h)
  int k = 1;                 // knn-k: neighbours of the KNN methods (capped at the number of references)
  // height-tolerance (m) and height-ratio: a template is matched only when its height differs from the
  // test's by at most the larger of the tolerance and the ratio of the taller (a pole is not tried against a
  // wall's worth of templates; a far, partly seen object keeps its chance)
  double heightTolerance = 1.0;
  double heightRatio = 0.5;
  // candidates-per-class: template ICP tries, of each class, this many templates nearest in shape (0: all)
  int candidatesPerClass = 12;
  // icp-refine-templates: of a test's candidates, this many with the lowest coarse error run the fine stage
  // of template ICP (0: all; leave-one-out always runs all of them)
  int refineTemplates = 4;
  // min-object-points: a segment with fewer valid points is unknown by every method (an empty or one-point
  // segment has no shape), and a smaller reference is never matched
  int minObjectPoints = 3;
  int threads = 2;  // threads: tests classified at once (results do not depend on it)
};

// Classification's parameters (core/parameters.h): template ICP's, the choice of templates, the spin images'
// (each under its --help heading) and the seed; not knn-k nor threads, which the commands offer themselves.
ParameterList classifyParameters(ClassifyParams& params);

// A segment ready to classify: its points prepared, its spin images and label (may be empty).
struct ClassObject {
  std::string name;   // the file or segment it came from
  std::string label;  // car, pole, tree, wall, pedestrian, other, or empty
  ObjectCloud cloud;
  SpinImageSet spin;  // empty unless the spin-image method asked for them
};

// Prepares a segment cloud: ground under it (NaN: its lowest points), spin images when `withSpin`.
ClassObject makeClassObject(const std::string& name, const std::string& label, const PointCloud& cloud,
                            double groundZ, const ClassifyParams& params, bool withSpin);

// The class given to one test object, and the match behind it.
struct Prediction {
  std::string predicted = "unknown";  // a reference's label, or unknown (no match accepted)
  int reference = -1;                 // the template (or nearest neighbour) it was matched to, -1 none
  double score = 0;  // icp: eq. 1's mean error (m); spin: the mean descriptor distance; pca: feature distance
  double errorSum = 0;                                    // icp: eq. 1's sum (m)
  double overlap = 0;                                     // icp: the accepted overlap fraction
  double yaw = 0;                                         // icp: rad, test -> template
  Eigen::Vector2d translation = Eigen::Vector2d::Zero();  // icp: m, test -> template
};

// Each test against the references (templates), the given method. Deterministic with any thread count.
std::vector<Prediction> classifyObjects(const std::vector<ClassObject>& tests,
                                        const std::vector<ClassObject>& references, ClassifyMethod method,
                                        const ClassifyParams& params);

// One class's counts in an evaluation.
struct ClassScores {
  std::string label;
  std::size_t truth = 0, predicted = 0, correct = 0;  // objects of the class; called it; both
  double precision() const {
    return predicted ? double(correct) / double(predicted) : 0;
  }                                                                              // correct/predicted
  double recall() const { return truth ? double(correct) / double(truth) : 0; }  // correct / truth
};

// A leave-one-out run of one method: its predictions, confusion matrix and scores.
struct Evaluation {
  std::string method;                   // icp, spin (K), pca (K)
  int k = 0;                            // KNN's K (0 for icp)
  std::vector<Prediction> predictions;  // one per object of the set
  std::vector<std::string> labels;  // the confusion matrix's rows and columns (true classes, then unknown)
  std::vector<std::vector<std::size_t>> confusion;  // [true][predicted]
  std::vector<ClassScores> classes;                 // per true class, in the order of labels
  double accuracy = 0;                              // correct / objects
  double seconds = 0;                               // s, wall clock of the run
};

// Leave-one-out over a labelled set: each object classified against all the others.
Evaluation leaveOneOut(const std::vector<ClassObject>& set, ClassifyMethod method,
                       const ClassifyParams& params);
// The KNN methods at several K at once (the distances computed once; K capped at the set's size - 1).
std::vector<Evaluation> leaveOneOutKnn(const std::vector<ClassObject>& set, ClassifyMethod method,
                                       const ClassifyParams& params, const std::vector<int>& ks);
// The confusion matrix and scores of given predictions against the set's labels.
void scoreEvaluation(const std::vector<ClassObject>& set, Evaluation& e);

}  // namespace sieve

#include "classifier.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <thread>

#include "../core/errors.h"
#include "../io/segment_set.h"

namespace sieve {

ClassifyMethod classifyMethodFromName(const std::string& name) {
  if (name == "icp") return ClassifyMethod::TemplateIcp;
  if (name == "spin") return ClassifyMethod::SpinImages;
  if (name == "pca") return ClassifyMethod::Pca;
  throw UsageError("method must be icp, spin or pca, not '" + name + "'");
}

const char* classifyMethodName(ClassifyMethod method) {
  switch (method) {
    case ClassifyMethod::TemplateIcp:
      return "icp";
    case ClassifyMethod::SpinImages:
      return "spin";
    case ClassifyMethod::Pca:
      return "pca";
  }
  return "?";
}

namespace {

// Runs f(k) for k in [0, n) on `threads` threads; each k's work writes only its own result.
template <class F>
void parallelFor(std::size_t n, int threads, F&& f) {
  std::atomic<std::size_t> next{0};
  auto work = [&] {
    for (std::size_t k = next++; k < n; k = next++) f(k);
  };
  std::vector<std::thread> helpers;
  for (int t = 1; t < std::min<int>(threads, int(n)); ++t) helpers.emplace_back(work);
  work();
  for (auto& h : helpers) h.join();
}

bool heightsCompatible(const ObjectCloud& a, const ObjectCloud& b, const ClassifyParams& p) {
  const double tolerance = std::max(p.heightTolerance, p.heightRatio * std::max(a.height, b.height));
  return std::abs(a.height - b.height) <= tolerance;
}

double pcaDistance(const ObjectCloud& a, const ObjectCloud& b) {
  // The covariance's eigenvalues as spreads (m), so a distance weighs size in metres on every axis.
  return (a.eigenvalues.cwiseSqrt() - b.eigenvalues.cwiseSqrt()).norm();
}

bool hasShape(const ClassObject& o, const ClassifyParams& params) {
  return o.cloud.points.size() >= std::size_t(std::max(1, params.minObjectPoints));
}

// The references template ICP tries for a test: those of a compatible height and, of each class, the
// candidates-per-class nearest in shape (the spreads along the covariance's axes and the height), so that a
// large library costs a bounded number of alignments per segment. `skip`: the test itself (leave-one-out).
std::vector<std::uint32_t> candidateReferences(const ClassObject& test, const std::vector<ClassObject>& refs,
                                               const ClassifyParams& params, int skip) {
  std::map<std::string, std::vector<std::pair<double, std::uint32_t>>> byClass;
  if (!hasShape(test, params)) return {};
  for (std::size_t j = 0; j < refs.size(); ++j) {
    if (int(j) == skip || refs[j].label.empty() || !hasShape(refs[j], params) ||
        !heightsCompatible(test.cloud, refs[j].cloud, params))
      continue;
    const double d =
        std::hypot(pcaDistance(test.cloud, refs[j].cloud), test.cloud.height - refs[j].cloud.height);
    byClass[refs[j].label].emplace_back(d, std::uint32_t(j));
  }
  std::vector<std::uint32_t> out;
  for (auto& [label, ranked] : byClass) {
    std::sort(ranked.begin(), ranked.end());
    const std::size_t n = params.candidatesPerClass > 0
                              ? std::min<std::size_t>(ranked.size(), std::size_t(params.candidatesPerClass))
                              : ranked.size();
    for (std::size_t k = 0; k < n; ++k) out.push_back(ranked[k].second);
  }
  std::sort(out.begin(), out.end());
  return out;
}

Prediction fromMatch(const TemplateMatch& m, int reference, const std::string& label) {
  Prediction p;
  p.predicted = label;
  p.reference = reference;
  p.score = m.errorMean;
  p.errorSum = m.errorSum;
  p.overlap = m.overlap;
  p.yaw = m.yaw;
  p.translation = m.translation;
  return p;
}

// The same alignment seen from the template: test and template swapped, the motion inverted.
TemplateMatch swapped(const TemplateMatch& m) {
  TemplateMatch s = m;
  s.yaw = -m.yaw;
  const double c = std::cos(s.yaw), sn = std::sin(s.yaw);
  s.translation = Eigen::Vector2d(-(c * m.translation.x() - sn * m.translation.y()),
                                  -(sn * m.translation.x() + c * m.translation.y()));
  return s;
}

// The class most of the k nearest references hold (ties: the class of the nearest among them).
Prediction vote(const std::vector<std::pair<double, int>>& ranked, const std::vector<ClassObject>& refs,
                int k) {
  Prediction p;
  if (ranked.empty()) return p;
  const std::size_t n = std::min<std::size_t>(std::size_t(std::max(1, k)), ranked.size());
  std::map<std::string, std::pair<std::size_t, std::size_t>> votes;  // label -> (count, rank of its nearest)
  for (std::size_t r = 0; r < n; ++r) {
    auto& v = votes.emplace(refs[std::size_t(ranked[r].second)].label, std::make_pair(0, r)).first->second;
    ++v.first;
  }
  std::string best;
  std::pair<std::size_t, std::size_t> bestVote{0, 0};
  for (const auto& [label, v] : votes)
    if (v.first > bestVote.first || (v.first == bestVote.first && v.second < bestVote.second)) {
      best = label;
      bestVote = v;
    }
  p.predicted = best;
  p.reference = ranked[bestVote.second].second;
  p.score = ranked[bestVote.second].first;
  return p;
}

// references[j] -> distance from test i, for the KNN methods.
std::vector<std::pair<double, int>> rankReferences(const ClassObject& test,
                                                   const std::vector<ClassObject>& refs,
                                                   const std::vector<SpinImageIndex>* indices,
                                                   const ClassifyParams& params, ClassifyMethod method,
                                                   int skip) {
  std::vector<std::pair<double, int>> ranked;
  if (!hasShape(test, params)) return ranked;
  for (std::size_t j = 0; j < refs.size(); ++j) {
    if (int(j) == skip || refs[j].label.empty() || !hasShape(refs[j], params)) continue;
    const double d = method == ClassifyMethod::Pca ? pcaDistance(test.cloud, refs[j].cloud)
                                                   : (*indices)[j].meanNearestDistance(test.spin);
    ranked.emplace_back(d, int(j));
  }
  std::sort(ranked.begin(), ranked.end());
  return ranked;
}

}  // namespace

ClassObject makeClassObject(const std::string& name, const std::string& label, const PointCloud& cloud,
                            double groundZ, const ClassifyParams& params, bool withSpin) {
  ClassObject o;
  o.name = name;
  o.label = label;
  o.cloud = prepareObject(cloud, groundZ, params.object);
  if (withSpin) o.spin = computeSpinImages(o.cloud, params.spin);
  return o;
}

std::vector<Prediction> classifyObjects(const std::vector<ClassObject>& tests,
                                        const std::vector<ClassObject>& refs, ClassifyMethod method,
                                        const ClassifyParams& params) {
  std::vector<Prediction> out(tests.size());
  std::vector<SpinImageIndex> indices;
  if (method == ClassifyMethod::SpinImages)
    for (const auto& r : refs) indices.emplace_back(r.spin);
  parallelFor(tests.size(), params.threads, [&](std::size_t i) {
    if (method != ClassifyMethod::TemplateIcp) {
      out[i] = vote(rankReferences(tests[i], refs, &indices, params, method, -1), refs, params.k);
      return;
    }
    // The best accepted template by eq. 1's mean error; unknown when none is accepted. A cascade: every
    // candidate gets the coarse stage, the icp-refine-templates best of them by its coarse error the rest.
    const std::vector<std::uint32_t> candidates = candidateReferences(tests[i], refs, params, -1);
    std::vector<CoarseAlignment> coarse(candidates.size());
    std::vector<std::size_t> order(candidates.size());
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      coarse[k] = coarseAlign(tests[i].cloud, refs[candidates[k]].cloud, params.icp);
      order[k] = k;
    }
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return coarse[a].error < coarse[b].error; });
    if (params.refineTemplates > 0 && order.size() > std::size_t(params.refineTemplates))
      order.resize(std::size_t(params.refineTemplates));
    std::sort(order.begin(), order.end());  // ties go to the first candidate, as without the cascade
    Prediction best;
    double bestError = 1e300;
    for (const std::size_t k : order) {
      const std::uint32_t j = candidates[k];
      const TemplateMatch m = refineAlignment(tests[i].cloud, refs[j].cloud, params.icp, coarse[k]);
      if (m.accepted && m.errorMean < bestError) {
        bestError = m.errorMean;
        best = fromMatch(m, int(j), refs[j].label);
      }
    }
    out[i] = best;
  });
  return out;
}

void scoreEvaluation(const std::vector<ClassObject>& set, Evaluation& e) {
  std::vector<std::string> labels;
  for (const auto& c : io::segmentSetClasses())
    if (std::any_of(set.begin(), set.end(), [&](const ClassObject& o) { return o.label == c; }))
      labels.push_back(c);
  labels.push_back("unknown");
  const auto indexOf = [&](const std::string& l) {
    const auto it = std::find(labels.begin(), labels.end(), l);
    return it == labels.end() ? labels.size() - 1 : std::size_t(it - labels.begin());
  };
  e.labels = labels;
  e.confusion.assign(labels.size(), std::vector<std::size_t>(labels.size(), 0));
  std::size_t correct = 0, scored = 0;
  for (std::size_t i = 0; i < set.size(); ++i) {
    if (set[i].label.empty()) continue;
    ++e.confusion[indexOf(set[i].label)][indexOf(e.predictions[i].predicted)];
    correct += set[i].label == e.predictions[i].predicted;
    ++scored;
  }
  e.accuracy = scored ? double(correct) / double(scored) : 0;
  e.classes.clear();
  for (std::size_t c = 0; c + 1 < labels.size(); ++c) {
    ClassScores s;
    s.label = labels[c];
    for (std::size_t k = 0; k < labels.size(); ++k)
      s.truth += e.confusion[c][k], s.predicted += e.confusion[k][c];
    s.correct = e.confusion[c][c];
    e.classes.push_back(s);
  }
}

Evaluation leaveOneOut(const std::vector<ClassObject>& set, ClassifyMethod method,
                       const ClassifyParams& params) {
  const auto start = std::chrono::steady_clock::now();
  Evaluation e;
  e.method = classifyMethodName(method);
  e.k = method == ClassifyMethod::TemplateIcp ? 0 : params.k;
  e.predictions.assign(set.size(), Prediction{});
  const std::size_t n = set.size();
  if (method == ClassifyMethod::TemplateIcp) {
    // The cache of pairwise matches: each unordered pair once (eq. 1 and the overlap test are symmetric; the
    // motion of the other order is the inverse), the pairs in parallel.
    // Each test's candidates as classifyObjects would choose them among the others; a pair is matched once
    // when either side is a candidate of the other.
    std::vector<std::vector<std::uint32_t>> candidates(n);
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    for (std::size_t i = 0; i < n; ++i) {
      candidates[i] = candidateReferences(set[i], set, params, int(i));
      for (const std::uint32_t j : candidates[i])
        pairs.emplace_back(std::min(std::uint32_t(i), j), std::max(std::uint32_t(i), j));
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    std::vector<TemplateMatch> matches(pairs.size());
    parallelFor(pairs.size(), params.threads, [&](std::size_t k) {
      matches[k] = matchTemplate(set[pairs[k].first].cloud, set[pairs[k].second].cloud, params.icp);
    });
    std::vector<double> bestError(n, 1e300);
    auto offer = [&](std::size_t test, std::size_t ref, const TemplateMatch& m) {
      if (set[ref].label.empty() || !m.accepted || m.errorMean >= bestError[test]) return;
      if (!std::binary_search(candidates[test].begin(), candidates[test].end(), std::uint32_t(ref))) return;
      bestError[test] = m.errorMean;
      e.predictions[test] = fromMatch(m, int(ref), set[ref].label);
    };
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      offer(pairs[k].first, pairs[k].second, matches[k]);
      offer(pairs[k].second, pairs[k].first, swapped(matches[k]));
    }
  } else {
    e = leaveOneOutKnn(set, method, params, {params.k}).front();
  }
  scoreEvaluation(set, e);
  e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return e;
}

std::vector<Evaluation> leaveOneOutKnn(const std::vector<ClassObject>& set, ClassifyMethod method,
                                       const ClassifyParams& params, const std::vector<int>& ks) {
  const auto start = std::chrono::steady_clock::now();
  const std::size_t n = set.size();
  std::vector<SpinImageIndex> indices;
  if (method == ClassifyMethod::SpinImages)
    for (const auto& o : set) indices.emplace_back(o.spin);
  std::vector<std::vector<std::pair<double, int>>> ranked(n);
  parallelFor(n, params.threads, [&](std::size_t i) {
    ranked[i] = rankReferences(set[i], set, &indices, params, method, int(i));
  });
  const double rankingSeconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::vector<Evaluation> out;
  std::vector<int> capped;  // K capped at the references there are, each K once
  for (int k : ks) {
    const int c = std::max(1, std::min<int>(k, int(n > 1 ? n - 1 : 1)));
    if (std::find(capped.begin(), capped.end(), c) == capped.end()) capped.push_back(c);
  }
  for (int k : capped) {
    Evaluation e;
    e.method = classifyMethodName(method);
    e.k = k;
    e.predictions.resize(n);
    for (std::size_t i = 0; i < n; ++i) e.predictions[i] = vote(ranked[i], set, e.k);
    scoreEvaluation(set, e);
    e.seconds = rankingSeconds;
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace sieve

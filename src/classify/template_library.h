// Template libraries (docs/classification.md): `sieve templates build` turns labelled segment sets (or map
// folders mapped with --truth) into the segment set template ICP and the KNN methods match against; each
// template recentred (its centroid at x = y = 0, the ground under it at z = 0) and thinned, so that a library
// is small and independent of where its objects stood.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace sieve {

struct TemplateLibraryParams {
  std::size_t minPoints = 50;   // min-template-points: smaller segments are left out (too sparse to match)
  double voxel = 0.1;           // m, template-voxel: one point per voxel is kept (0: all)
  std::size_t maxPoints = 800;  // max-template-points: larger ones are thinned further (0: no limit)
  std::size_t maxPerClass = 0;  // max-per-class: at most this many of a class, spread over sizes (0: all)
};

struct TemplateLibrarySummary {
  std::vector<std::pair<std::string, std::size_t>> perClass;  // class -> templates kept
  std::size_t read = 0, unlabelled = 0, tooSmall = 0, overCap = 0;
  std::size_t points = 0;  // kept after thinning
};

// inputs: segment sets or map folders (resolveLabelledSet); labelsFile: empty for each input's default.
// Writes the library to `outDir` as a whole (a partial folder renamed into place). Throws InputError when the
// inputs hold no labelled segment large enough.
TemplateLibrarySummary buildTemplateLibrary(const std::vector<std::string>& inputs,
                                            const std::string& labelsFile,
                                            const TemplateLibraryParams& params, const std::string& outDir);

std::string toText(const TemplateLibrarySummary& summary, const std::string& outDir);

}  // namespace sieve

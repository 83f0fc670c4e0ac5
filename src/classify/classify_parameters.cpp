// Classification's parameters as a list (core/parameters.h): what `classify`, `evaluate classify` and `map`
// offer as options and what config files set.
#include "classifier.h"

namespace sieve {

namespace {

// Template ICP's own parameters ([B] section 4, eq. 1).
void listTemplateIcpParameters(ParameterList& list, ClassifyParams& p) {
  list.add("icp-samples", p.icp.samples, "Template ICP: test points drawn per iteration", 3, 100000);
  list.add("icp-iterations", p.icp.iterations, "Template ICP: iterations from each initial yaw", 1, 1000);
  // The nearest-neighbour search of a prepared segment reaches as far as the pairs eq. 1 counts.
  list.add("icp-cutoff", p.icp.cutoff, "m: template ICP pairs farther apart are left out; eq. 1's cap", 0.01,
           10.0)
      .onSet = [&p] { p.object.searchRadius = p.icp.cutoff; };
  list.add(
      "icp-robust-scale", p.icp.robustScale,
      "m: 0 plain least squares; else template ICP pairs weighted by a Geman-McClure kernel of this scale",
      0.0, 10.0);
  list.add("sweep-yaws", p.icp.sweepYaws, "Initial yaws of the coarse sweep besides the principal axes", 0,
           360);
  list.add("icp-coarse-iterations", p.icp.coarseIterations,
           "Template ICP iterations from every initial yaw before only the best go on", 1, 1000);
  list.add("icp-refine-yaws", p.icp.refineYaws, "Initial yaws that go on after the coarse iterations", 1,
           1000);
  list.add("icp-coarse-samples", p.icp.coarseSamples, "Test points drawn per coarse iteration", 3, 100000);
  list.add("match-voxel", p.object.matchVoxel,
           "m: nearest neighbours are searched among one point per voxel of this (0: every point)", 0.0,
           10.0);
  list.add("min-overlap", p.icp.minOverlap,
           "Fraction of the larger cloud's points in the overlap for a template to be accepted", 0.0, 1.0);
  list.add("error-voxel", p.object.errorVoxel, "m: eq. 1 sums over one random point per voxel of this", 0.01,
           10.0);
}

// Which templates a segment is matched against.
void listTemplateChoiceParameters(ParameterList& list, ClassifyParams& p) {
  list.add("height-tolerance", p.heightTolerance,
           "m: templates whose height differs more than this (or height-ratio of the taller) are not tried",
           0.0, 1000.0);
  list.add("height-ratio", p.heightRatio, "... or than this fraction of the taller one's height", 0.0, 10.0);
  list.add("candidates-per-class", p.candidatesPerClass,
           "Template ICP tries, of each class, this many templates nearest in shape and height (0: all)", 0,
           1000000);
  list.add("icp-refine-templates", p.refineTemplates,
           "Of a segment's candidates, this many with the lowest coarse error are refined (0: all)", 0,
           1000000);
  list.add("min-object-points", p.minObjectPoints,
           "Segments with fewer valid points are unknown (no shape to match); smaller references are skipped",
           1, 1000000);
}

void listSpinImageParameters(ParameterList& list, ClassifyParams& p) {
  list.add("spin-voxel", p.spin.voxel, "m: spin images at the centroids of voxels of this; their bin size",
           0.01, 10.0);
  list.add("spin-width", p.spin.imageWidth, "Spin image width in bins ((w+1) x (2w+1) bins)", 1, 64);
  list.add("spin-support-angle", p.spin.supportAngleDeg,
           "deg: spin images count points whose normal is within this", 0.0, 180.0);
}

}  // namespace

ParameterList classifyParameters(ClassifyParams& p) {
  ParameterList list;
  list.heading("Template ICP ([B] section 4, eq. 1)");
  listTemplateIcpParameters(list, p);
  list.heading("Templates tried per segment");
  listTemplateChoiceParameters(list, p);
  list.heading("Spin images (--method spin)");
  listSpinImageParameters(list, p);
  list.heading("");
  // A prepared segment's random choices follow the same seed as the ICP samples.
  list.add("seed", p.icp.seed, "Seed of the random choices (error points, ICP samples)").onSet = [&p] {
    p.object.seed = p.icp.seed;
  };
  return list;
}

}  // namespace sieve

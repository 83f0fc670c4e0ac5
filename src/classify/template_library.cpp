#include "template_library.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "../core/atomic_file.h"
#include "../core/errors.h"
#include "../core/partial_folder.h"
#include "../io/cloud_io.h"
#include "../io/segment_set.h"
#include "../voxel/voxel_hash.h"
#include "object_cloud.h"
#include "segment_classification.h"

namespace sieve {

namespace fs = std::filesystem;

namespace {

struct Candidate {
  std::string source;  // the input's name/file, for the library's source column
  std::string label;
  PointCloud cloud;  // recentred: centroid x y at 0, the ground at z = 0
};

// The segment moved so that its centroid is at x = y = 0 and the ground under it at z = 0 (the lowest points'
// 2nd percentile without a ground_z), and thinned to the first point of each voxel in file order. Only x y z
// are kept: no method reads a template's other attributes, and the shipped library stays small.
// The points of `indices`.
std::vector<Point3f> pick(const std::vector<Eigen::Vector3f>& points,
                          const std::vector<std::uint32_t>& indices) {
  std::vector<Point3f> out;
  out.reserve(indices.size());
  for (const std::uint32_t i : indices) out.push_back({points[i].x(), points[i].y(), points[i].z()});
  return out;
}

PointCloud recentred(const io::SetSegment& s, double voxel, std::size_t maxPoints) {
  std::vector<std::array<double, 3>> absolute;
  for (std::size_t i = 0; i < s.cloud.size(); ++i) {
    const Point3f& p = s.cloud.points[i];
    if (!isValidPoint(p)) continue;
    absolute.push_back({s.cloud.origin[0] + p.x, s.cloud.origin[1] + p.y, s.cloud.origin[2] + p.z});
  }
  PointCloud out;
  if (absolute.empty()) return out;
  double cx = 0, cy = 0;
  for (const auto& p : absolute) cx += p[0], cy += p[1];
  cx /= double(absolute.size());
  cy /= double(absolute.size());
  double ground = s.groundZ;
  if (!s.hasGroundZ) {
    std::vector<double> z;
    for (const auto& p : absolute) z.push_back(p[2]);
    const std::size_t k = std::size_t(0.02 * double(z.size() - 1));
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(k), z.end());
    ground = z[k];
  }
  std::vector<Eigen::Vector3f> moved;
  moved.reserve(absolute.size());
  for (const auto& p : absolute) moved.emplace_back(float(p[0] - cx), float(p[1] - cy), float(p[2] - ground));
  out.points = pick(moved, firstPerVoxel(moved, voxel));
  // A large template (a long wall, a big crown) is thinned further, in steps of 1.25 x the voxel, until it
  // has at most maxPoints: it is then still far denser than the overlap test's voxels, and the library stays
  // small.
  for (double coarser = voxel * 1.25; maxPoints > 0 && voxel > 0 && out.points.size() > maxPoints;
       coarser *= 1.25)
    out.points = pick(moved, firstPerVoxel(moved, coarser));
  return out;
}

// At most `cap` of a class, spread evenly over its size order, so small, far and large ones all stay.
std::vector<std::size_t> spreadOverSizes(const std::vector<Candidate>& all,
                                         const std::vector<std::size_t>& ofClass, std::size_t cap) {
  std::vector<std::size_t> order = ofClass;
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return all[a].cloud.size() < all[b].cloud.size(); });
  if (cap == 0 || order.size() <= cap) return order;
  std::vector<std::size_t> kept;
  for (std::size_t k = 0; k < cap; ++k) {
    const std::size_t at = cap == 1 ? order.size() / 2 : k * (order.size() - 1) / (cap - 1);
    kept.push_back(order[at]);
  }
  return kept;
}

}  // namespace

TemplateLibrarySummary buildTemplateLibrary(const std::vector<std::string>& inputs,
                                            const std::string& labelsFile,
                                            const TemplateLibraryParams& params, const std::string& outDir) {
  if (inputs.empty()) throw UsageError("templates build needs at least one --segments input");
  TemplateLibrarySummary summary;
  std::vector<Candidate> all;
  for (const auto& input : inputs) {
    const LabelledSetPath where = resolveLabelledSet(input, labelsFile);
    // The input's own name, not where it was: the library's bytes do not depend on the build's folders.
    fs::path inputName = fs::path(input).lexically_normal();
    if (inputName.filename().empty()) inputName = inputName.parent_path();
    inputName = inputName.filename();
    for (auto& s : io::readSegmentSet(where.dir, where.labels)) {
      ++summary.read;
      if (s.label.empty()) {
        ++summary.unlabelled;
        continue;
      }
      PointCloud cloud = recentred(s, params.voxel, params.maxPoints);
      if (cloud.size() < params.minPoints) {
        ++summary.tooSmall;
        continue;
      }
      all.push_back({(inputName / s.file).string(), s.label, std::move(cloud)});
    }
  }
  if (all.empty())
    throw InputError(inputs.front(), "no labelled segment of at least " + std::to_string(params.minPoints) +
                                         " points (after thinning) to make templates of");
  PartialFolder folder(outDir);
  std::string csv = "file,class,segment,ground_z,source\n";
  for (const auto& label : io::segmentSetClasses()) {
    std::vector<std::size_t> ofClass;
    for (std::size_t k = 0; k < all.size(); ++k)
      if (all[k].label == label) ofClass.push_back(k);
    if (ofClass.empty()) continue;
    const auto kept = spreadOverSizes(all, ofClass, params.maxPerClass);
    summary.overCap += ofClass.size() - kept.size();
    summary.perClass.emplace_back(label, kept.size());
    for (std::size_t n = 0; n < kept.size(); ++n) {
      const Candidate& c = all[kept[n]];
      char name[64];
      std::snprintf(name, sizeof name, "%s_%04zu.ply", label.c_str(), n);
      io::writeCloud(c.cloud, (fs::path(folder.path()) / name).string());
      summary.points += c.cloud.size();
      std::string source = c.source;
      std::replace(source.begin(), source.end(), '"', '\'');
      csv += std::string(name) + "," + label + ",0,0,\"" + source + "\"\n";
    }
  }
  AtomicFile labels((fs::path(folder.path()) / "labels.csv").string());
  labels.write(csv);
  labels.commit();
  folder.commit();
  return summary;
}

std::string toText(const TemplateLibrarySummary& s, const std::string& outDir) {
  std::size_t total = 0;
  std::string classes;
  for (const auto& [label, count] : s.perClass) {
    total += count;
    classes += (classes.empty() ? "" : ", ") + std::to_string(count) + " " + label;
  }
  return std::to_string(total) + " templates (" + classes + "; " + std::to_string(s.points) + " points) in " +
         outDir + " from " + std::to_string(s.read) + " segments (" + std::to_string(s.unlabelled) +
         " unlabelled, " + std::to_string(s.tooSmall) + " too small, " + std::to_string(s.overCap) +
         " over max-per-class)\n";
}

}  // namespace sieve

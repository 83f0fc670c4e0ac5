#include "octomap_tree.h"

#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <exception>
#include <iostream>
#include <sstream>
#include <thread>

#include "../core/classes.h"
#include "../report/class_colours.h"

namespace sieve {

namespace {

bool insertable(const PointCloud& map, std::size_t i) {
  return isValidPoint(map.points[i]) &&
         (map.classification.empty() || map.classification[i] != code(PointClass::Noise));
}

// Occupancy into any OctoMap tree: each frame's points as one scan from its sensor (free cells carved along
// the rays, [Hornung et al. 2013] §4), or every point as a hit without rays.
template <class Tree>
void insertOccupancy(Tree& tree, const PointCloud& map, const std::vector<std::uint32_t>& frameOfPoint,
                     const std::vector<std::array<double, 3>>& sensorOrigins, const OctomapParams& params) {
  if (!params.carveFreeSpace) {
    for (std::size_t i = 0; i < map.size(); ++i)
      if (insertable(map, i)) tree.updateNode(map.points[i].x, map.points[i].y, map.points[i].z, true, true);
    tree.updateInnerOccupancy();
    return;
  }
  std::vector<octomap::Pointcloud> scans(sensorOrigins.size());
  for (std::size_t i = 0; i < map.size(); ++i) {
    const std::uint32_t f = frameOfPoint[i];
    if (f < scans.size() && insertable(map, i))
      scans[f].push_back(map.points[i].x, map.points[i].y, map.points[i].z);
  }
  for (std::size_t f = 0; f < scans.size(); ++f) {
    if (scans[f].size() == 0) continue;
    const auto& o = sensorOrigins[f];
    tree.insertPointCloud(scans[f], octomap::point3d(float(o[0]), float(o[1]), float(o[2])), params.maxRange,
                          true, true);
  }
  tree.updateInnerOccupancy();
}

template <class Tree>
void countLeaves(Tree& tree, std::size_t& occupied, std::size_t& free) {
  occupied = free = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it)
    (tree.isNodeOccupied(*it) ? occupied : free) += 1;
}

// OctoMap's library reports progress on the process's stderr (fprintf: "... done.") and std::cout; a
// command's output and its one-line messages are its own, so both go to /dev/null while the trees are built
// and written (export is single-threaded: nothing else writes meanwhile).
class QuietStreams {
 public:
  QuietStreams() : out_(std::cout.rdbuf(sink_.rdbuf())) {
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    if (null >= 0) {
      ::dup2(null, STDERR_FILENO);
      ::close(null);
    }
  }
  ~QuietStreams() {
    std::cout.rdbuf(out_);
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
    }
  }
  QuietStreams(const QuietStreams&) = delete;
  QuietStreams& operator=(const QuietStreams&) = delete;

 private:
  std::ostringstream sink_;
  std::streambuf* out_;
  int saved_ = -1;
};

}  // namespace

OctomapBytes buildOctomaps(const PointCloud& map, const std::vector<std::uint32_t>& frameOfPoint,
                           const std::vector<std::array<double, 3>>& sensorOrigins,
                           const OctomapParams& params) {
  const QuietStreams quiet;
  OctomapBytes out;
  // The two trees are independent: the colour tree is built on a second thread (the same bytes either way).
  std::exception_ptr failed;
  std::thread colour([&] {
    try {
      octomap::ColorOcTree tree(params.resolution);
      insertOccupancy(tree, map, frameOfPoint, sensorOrigins, params);
      // A leaf's colour: the mean of its points' class colours (a leaf between a car and the ground is
      // mixed).
      for (std::size_t i = 0; i < map.size(); ++i) {
        if (!insertable(map, i)) continue;
        const auto c = classColour(map.classification.empty() ? std::uint8_t(1) : map.classification[i]);
        tree.integrateNodeColor(map.points[i].x, map.points[i].y, map.points[i].z, c[0], c[1], c[2]);
      }
      tree.updateInnerOccupancy();
      std::ostringstream bytes;
      tree.write(bytes);
      out.colour = bytes.str();
    } catch (...) {
      failed = std::current_exception();
    }
  });
  octomap::OcTree tree(params.resolution);
  insertOccupancy(tree, map, frameOfPoint, sensorOrigins, params);
  tree.toMaxLikelihood();
  tree.prune();
  countLeaves(tree, out.occupiedLeaves, out.freeLeaves);
  std::ostringstream bytes;
  tree.writeBinary(bytes);
  out.occupancy = bytes.str();
  colour.join();
  if (failed) std::rethrow_exception(failed);
  return out;
}

}  // namespace sieve

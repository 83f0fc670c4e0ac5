// Spin images (Johnson & Hebert 1999), [B] §4's feature baseline: at each vertex (a voxel's centroid) with
// its normal, the points around it binned by their distance from the normal's line (alpha) and along it
// (beta), bilinearly, in an image of (width + 1) x (2 width + 1) bins of the voxel's size, counting only
// points whose normal is within the support angle of the vertex's. A segment's distance to another is the
// mean over its images of the distance to the nearest image of the other (FLANN, exact k-d tree).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "object_cloud.h"

namespace sieve {

struct SpinImageParams {
  double voxel = 0.2;  // m, spin-voxel: vertices at the centroids of voxels of this edge; the bin size
  int imageWidth = 8;  // spin-width: 9 x 17 = 153 bins
  double supportAngleDeg = 60;  // deg, spin-support-angle
  double normalRadius = 0.4;    // m: a vertex's normal from the points within this
};

struct SpinImageSet {
  std::size_t dims = 0;       // bins per image
  std::vector<float> images;  // images one after another, each of unit length (L2)
  std::size_t count() const { return dims ? images.size() / dims : 0; }
};

SpinImageSet computeSpinImages(const ObjectCloud& object, const SpinImageParams& params);

// A nearest-image index over one segment's images (FLANN, exact).
class SpinImageIndex {
 public:
  explicit SpinImageIndex(const SpinImageSet& set);
  ~SpinImageIndex();
  SpinImageIndex(SpinImageIndex&&) noexcept;
  SpinImageIndex& operator=(SpinImageIndex&&) noexcept;
  // Mean over `query`'s images of the distance (L2) to the nearest image here; +inf when either is empty.
  double meanNearestDistance(const SpinImageSet& query) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sieve

#include "spin_images.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
#include <flann/flann.hpp>
#pragma GCC diagnostic pop

#include "../core/angles.h"

namespace sieve {

namespace {

// The normal of the points within `radius` of p, oriented outwards from the segment's vertical axis (up on
// horizontal surfaces), so that beta's sign means the same on every segment.
Eigen::Vector3f orientedNormal(const PointGrid& grid, const Eigen::Vector3f& p, float radius2) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  std::size_t n = 0;
  grid.forEachAround(p, [&](std::uint32_t j) {
    const Eigen::Vector3f& q = grid.points()[j];
    if ((q - p).squaredNorm() <= radius2) mean += q.cast<double>(), ++n;
  });
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();
  if (n >= 3) {
    mean /= double(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    grid.forEachAround(p, [&](std::uint32_t j) {
      const Eigen::Vector3f& q = grid.points()[j];
      if ((q - p).squaredNorm() > radius2) return;
      const Eigen::Vector3d d = q.cast<double>() - mean;
      cov += d * d.transpose();
    });
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
    solver.computeDirect(cov);
    normal = solver.eigenvectors().col(0).cast<float>();
  }
  if (std::abs(normal.z()) > 0.7f) {
    if (normal.z() < 0) normal = -normal;
  } else if (normal.x() * p.x() + normal.y() * p.y() < 0) {
    normal = -normal;
  }
  return normal;
}

}  // namespace

SpinImageSet computeSpinImages(const ObjectCloud& object, const SpinImageParams& params) {
  SpinImageSet set;
  const int w = params.imageWidth;
  const int rows = 2 * w + 1, columns = w + 1;  // beta in [-w, w] bins, alpha in [0, w] bins
  set.dims = std::size_t(rows * columns);
  if (object.points.empty()) return set;
  // Vertices: the centroids of the spin voxels; every point's normal is its voxel's.
  const double inverse = 1.0 / params.voxel;
  VoxelHash voxels;
  std::vector<Eigen::Vector3d> sums;
  std::vector<std::size_t> counts;
  std::vector<std::uint32_t> voxelOf(object.points.size());
  for (std::size_t i = 0; i < object.points.size(); ++i) {
    const Eigen::Vector3f& p = object.points[i];
    const std::uint32_t v =
        voxels.insert(packVoxelKey(voxelCoordinate(p.x(), inverse), voxelCoordinate(p.y(), inverse),
                                   voxelCoordinate(p.z(), inverse)),
                      std::uint32_t(sums.size()));
    if (v == sums.size()) sums.emplace_back(Eigen::Vector3d::Zero()), counts.push_back(0);
    sums[v] += p.cast<double>();
    ++counts[v];
    voxelOf[i] = v;
  }
  PointGrid grid;
  grid.build(object.points, std::max(params.normalRadius, params.voxel * w));
  const float normalRadius2 = float(params.normalRadius * params.normalRadius);
  std::vector<Eigen::Vector3f> vertices(sums.size()), normals(sums.size());
  for (std::size_t v = 0; v < sums.size(); ++v) {
    vertices[v] = (sums[v] / double(counts[v])).cast<float>();
    normals[v] = orientedNormal(grid, vertices[v], normalRadius2);
  }
  const float support = float(params.voxel * w), support2 = support * support;
  const float cosine = float(std::cos(params.supportAngleDeg * kDegToRad));
  const float bin = float(params.voxel);
  set.images.assign(sums.size() * set.dims, 0.0f);
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    float* image = &set.images[v * set.dims];
    const Eigen::Vector3f& p = vertices[v];
    const Eigen::Vector3f& n = normals[v];
    grid.forEachAround(p, [&](std::uint32_t j) {
      const Eigen::Vector3f d = grid.points()[j] - p;
      const float r2 = d.squaredNorm();
      if (r2 > support2 || normals[voxelOf[j]].dot(n) < cosine) return;
      const float beta = n.dot(d);
      const float alpha = std::sqrt(std::max(0.0f, r2 - beta * beta));
      // Bilinear: the point's weight shared among the four bins around (alpha, beta).
      const float a = alpha / bin, b = beta / bin + float(w);
      const int a0 = int(std::floor(a)), b0 = int(std::floor(b));
      const float fa = a - float(a0), fb = b - float(b0);
      for (int da = 0; da < 2; ++da)
        for (int db = 0; db < 2; ++db) {
          const int ai = a0 + da, bi = b0 + db;
          if (ai < 0 || ai >= columns || bi < 0 || bi >= rows) continue;
          image[bi * columns + ai] += (da ? fa : 1 - fa) * (db ? fb : 1 - fb);
        }
    });
    double norm = 0;
    for (std::size_t k = 0; k < set.dims; ++k) norm += double(image[k]) * image[k];
    if (norm > 0) {
      const float scale = float(1.0 / std::sqrt(norm));
      for (std::size_t k = 0; k < set.dims; ++k) image[k] *= scale;
    }
  }
  return set;
}

struct SpinImageIndex::Impl {
  std::vector<float> data;
  std::size_t dims = 0;
  std::unique_ptr<flann::Index<flann::L2<float>>> index;
};

SpinImageIndex::SpinImageIndex(const SpinImageSet& set) : impl_(std::make_unique<Impl>()) {
  impl_->data = set.images;
  impl_->dims = set.dims;
  if (set.count() == 0) return;
  flann::Matrix<float> matrix(impl_->data.data(), set.count(), set.dims);
  // A single exact k-d tree: the same neighbours every run, with any thread count.
  impl_->index = std::make_unique<flann::Index<flann::L2<float>>>(matrix, flann::KDTreeSingleIndexParams(10));
  impl_->index->buildIndex();
}

SpinImageIndex::~SpinImageIndex() = default;
SpinImageIndex::SpinImageIndex(SpinImageIndex&&) noexcept = default;
SpinImageIndex& SpinImageIndex::operator=(SpinImageIndex&&) noexcept = default;

double SpinImageIndex::meanNearestDistance(const SpinImageSet& query) const {
  if (!impl_->index || query.count() == 0 || query.dims != impl_->dims)
    return std::numeric_limits<double>::infinity();
  std::vector<float> images = query.images;
  flann::Matrix<float> q(images.data(), query.count(), query.dims);
  std::vector<int> indices(query.count());
  std::vector<float> distances(query.count());
  flann::Matrix<int> mi(indices.data(), query.count(), 1);
  flann::Matrix<float> md(distances.data(), query.count(), 1);
  flann::SearchParams search(flann::FLANN_CHECKS_UNLIMITED);
  search.cores = 1;
  impl_->index->knnSearch(q, mi, md, 1, search);
  double sum = 0;
  for (float d2 : distances) sum += std::sqrt(double(std::max(0.0f, d2)));
  return sum / double(query.count());
}

}  // namespace sieve

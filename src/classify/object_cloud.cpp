#include "object_cloud.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace sieve {

namespace {

// splitmix64: the seeded choices, identical on every platform.
std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t keyOf(const std::vector<Eigen::Vector3f>& points) {
  std::uint64_t h = 1469598103934665603ULL;
  const auto* bytes = reinterpret_cast<const unsigned char*>(points.data());
  for (std::size_t i = 0, n = points.size() * sizeof(Eigen::Vector3f); i < n; ++i)
    h = (h ^ bytes[i]) * 1099511628211ULL;
  return h;
}

std::uint64_t voxelKey(const Eigen::Vector3f& p, double inverse) {
  return packVoxelKey(voxelCoordinate(p.x(), inverse), voxelCoordinate(p.y(), inverse),
                      voxelCoordinate(p.z(), inverse));
}

// One point per voxel, the one with the smallest seeded hash: a uniform random choice that does not depend on
// the order of the points' voxels.
std::vector<std::uint32_t> randomPerVoxel(const std::vector<Eigen::Vector3f>& points, double voxel,
                                          std::uint64_t seed) {
  VoxelHash index;
  index.reserve(points.size() / 2 + 16);
  std::vector<std::uint32_t> chosen;
  std::vector<std::uint64_t> best;
  const double inverse = 1.0 / voxel;
  for (std::uint32_t i = 0; i < points.size(); ++i) {
    const std::uint64_t draw = mix(seed ^ (std::uint64_t(i) * 0x2545F4914F6CDD1DULL));
    const std::uint32_t slot = index.insert(voxelKey(points[i], inverse), std::uint32_t(chosen.size()));
    if (slot == chosen.size()) {
      chosen.push_back(i);
      best.push_back(draw);
    } else if (draw < best[slot]) {
      chosen[slot] = i;
      best[slot] = draw;
    }
  }
  return chosen;
}

// Normal of the points around p (at least 5 of them, else the vertical).
Eigen::Vector3f normalOf(const std::vector<Eigen::Vector3f>& points, const std::vector<std::uint32_t>& around) {
  if (around.size() < 5) return Eigen::Vector3f::UnitZ();
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (auto i : around) mean += points[i].cast<double>();
  mean /= double(around.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (auto i : around) {
    const Eigen::Vector3d d = points[i].cast<double>() - mean;
    cov += d * d.transpose();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  return solver.eigenvectors().col(0).cast<float>();
}

}  // namespace

void PointGrid::build(const std::vector<Eigen::Vector3f>& points, double cell) {
  points_ = points;
  cell_ = cell;
  inverse_ = 1.0 / cell;
  index_.clear();
  std::vector<std::uint32_t> cellOf(points.size()), counts;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::uint32_t c = index_.insert(voxelKey(points[i], inverse_), std::uint32_t(counts.size()));
    if (c == counts.size()) counts.push_back(0);
    ++counts[c];
    cellOf[i] = c;
  }
  start_.assign(counts.size() + 1, 0);
  for (std::size_t c = 0; c < counts.size(); ++c) start_[c + 1] = start_[c] + counts[c];
  items_.resize(points.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) items_[fill[cellOf[i]]++] = std::uint32_t(i);
}

int PointGrid::nearest(const Eigen::Vector3f& q, float maxDistance2, float* distance2) const {
  int best = -1;
  float bestDistance2 = maxDistance2;
  forEachAround(q, [&](std::uint32_t i) {
    const float d2 = (points_[i] - q).squaredNorm();
    if (d2 < bestDistance2) {
      bestDistance2 = d2;
      best = int(i);
    }
  });
  if (distance2) *distance2 = bestDistance2;
  return best;
}

ObjectCloud prepareObject(const PointCloud& cloud, double groundZ, const ObjectCloudParams& params) {
  ObjectCloud o;
  std::vector<Eigen::Vector3d> absolute;
  absolute.reserve(cloud.size());
  for (const Point3f& p : cloud.points)
    if (isValidPoint(p))
      absolute.emplace_back(cloud.origin[0] + p.x, cloud.origin[1] + p.y, cloud.origin[2] + p.z);
  if (absolute.empty()) return o;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : absolute) mean += p;
  mean /= double(absolute.size());
  if (!std::isfinite(groundZ)) {
    // The segment's lowest points stand for the ground under it: the 2nd percentile of z, not the minimum, so
    // one stray low return does not lift the object.
    std::vector<double> z;
    for (const auto& p : absolute) z.push_back(p.z());
    const std::size_t k = std::size_t(0.02 * double(z.size() - 1));
    std::nth_element(z.begin(), z.begin() + std::ptrdiff_t(k), z.end());
    groundZ = z[k];
  }
  o.offset = Eigen::Vector3d(mean.x(), mean.y(), groundZ);
  o.points.reserve(absolute.size());
  for (const auto& p : absolute) o.points.push_back((p - o.offset).cast<float>());
  o.key = mix(params.seed ^ keyOf(o.points));
  o.grid.build(o.points, params.searchRadius);
  o.errorSample = randomPerVoxel(o.points, params.errorVoxel, o.key);
  // Shape: the covariance's eigenvalues, the x y spread's major axis, the height.
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  const Eigen::Vector3d centre(0, 0, mean.z() - groundZ);
  for (const auto& p : o.points) {
    const Eigen::Vector3d d = p.cast<double>() - centre;
    cov += d * d.transpose();
    o.height = std::max(o.height, double(p.z()));
  }
  cov /= double(o.points.size());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(cov);
  o.eigenvalues = solver.eigenvalues().reverse().cwiseMax(0.0);
  const double xx = cov(0, 0), yy = cov(1, 1), xy = cov(0, 1);
  o.principalYaw = 0.5 * std::atan2(2 * xy, xx - yy);
  const double mid = 0.5 * (xx + yy), half = std::sqrt(0.25 * (xx - yy) * (xx - yy) + xy * xy);
  o.extent = Eigen::Vector2d(2 * std::sqrt(std::max(0.0, mid + half)), 2 * std::sqrt(std::max(0.0, mid - half)));
  // The overlap test's planes, one per overlap voxel from the points of the 27 around it.
  o.overlapInverse = 1.0 / params.overlapVoxel;
  PointGrid planes;
  planes.build(o.points, params.overlapVoxel);
  std::vector<std::uint32_t> around;
  for (std::size_t i = 0; i < o.points.size(); ++i) {
    const std::uint64_t key = voxelKey(o.points[i], o.overlapInverse);
    if (o.overlapIndex.find(key) != VoxelHash::kAbsent) continue;
    around.clear();
    planes.forEachAround(o.points[i], [&](std::uint32_t j) { around.push_back(j); });
    o.overlapIndex.insert(key, std::uint32_t(o.overlapNormals.size()));
    o.overlapNormals.push_back(normalOf(o.points, around));
  }
  return o;
}

}  // namespace sieve

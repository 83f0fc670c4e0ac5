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
Eigen::Vector3f normalOf(const std::vector<Eigen::Vector3f>& points,
                         const std::vector<std::uint32_t>& around) {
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

std::vector<std::uint32_t> firstPerVoxel(const std::vector<Eigen::Vector3f>& points, double voxel) {
  std::vector<std::uint32_t> chosen;
  if (voxel <= 0) {
    for (std::uint32_t i = 0; i < points.size(); ++i) chosen.push_back(i);
    return chosen;
  }
  VoxelHash seen;
  seen.reserve(points.size() / 2 + 16);
  const double inverse = 1.0 / voxel;
  for (std::uint32_t i = 0; i < points.size(); ++i)
    if (seen.insert(voxelKey(points[i], inverse), std::uint32_t(chosen.size())) == chosen.size())
      chosen.push_back(i);
  return chosen;
}

void PointGrid::build(const std::vector<Eigen::Vector3f>& points, double cell) {
  points_ = points;
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(0), hi = Eigen::Vector3d::Constant(0);
  if (!points.empty()) {
    lo = hi = points.front().cast<double>();
    for (const auto& p : points) lo = lo.cwiseMin(p.cast<double>()), hi = hi.cwiseMax(p.cast<double>());
  }
  // A cell at least the search radius; larger for a huge object, so the grid stays within kMaxCells.
  constexpr double kMaxCells = 4e6;
  cell_ = cell;
  while (((hi - lo).array() / cell_ + 3).prod() > kMaxCells) cell_ *= 1.5;
  inverse_ = 1.0 / cell_;
  lower_ = lo - Eigen::Vector3d::Constant(cell_);  // one empty layer around: every query cell is in range
  for (int a = 0; a < 3; ++a) dims_[a] = std::int64_t(std::floor((hi[a] - lower_[a]) * inverse_)) + 2;
  const std::size_t cells = std::size_t(dims_[0] * dims_[1] * dims_[2]);
  std::vector<std::uint32_t> cellOfPoint(points.size());
  start_.assign(cells + 1, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    std::int64_t c[3];
    cellOf(points[i], c);
    cellOfPoint[i] = std::uint32_t((c[0] * dims_[1] + c[1]) * dims_[2] + c[2]);
    ++start_[cellOfPoint[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) start_[c + 1] += start_[c];
  items_.resize(points.size());
  std::vector<std::uint32_t> fill(start_.begin(), start_.end() - 1);
  for (std::size_t i = 0; i < points.size(); ++i) items_[fill[cellOfPoint[i]]++] = std::uint32_t(i);
  sorted_.resize(points.size());
  for (std::size_t k = 0; k < items_.size(); ++k) sorted_[k] = points_[items_[k]];
}

bool PointGrid::cellOf(const Eigen::Vector3f& q, std::int64_t c[3]) const {
  for (int a = 0; a < 3; ++a) {
    const double v = std::floor((double(q[a]) - lower_[a]) * inverse_);
    if (!(v >= -1 && v <= double(dims_[a]))) return false;  // NaN too
    c[a] = std::int64_t(v);
  }
  return true;
}

int PointGrid::nearest(const Eigen::Vector3f& q, float maxDistance2, float* distance2) const {
  int best = -1;
  float bestDistance2 = maxDistance2;
  std::int64_t c[3];
  if (cellOf(q, c)) {
    // q's distance to the lower and upper face of its cell on each axis: a neighbouring cell lies at least
    // that far, so once a nearer point is known it is not read.
    float below[3], above[3];
    for (int a = 0; a < 3; ++a) {
      below[a] = float(double(q[a]) - (lower_[a] + double(c[a]) * cell_));
      above[a] = float(cell_) - below[a];
    }
    const auto scan = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
      if (x < 0 || y < 0 || z < 0 || x >= dims_[0] || y >= dims_[1] || z >= dims_[2]) return;
      const std::size_t cell = std::size_t((x * dims_[1] + y) * dims_[2] + z);
      for (std::uint32_t k = start_[cell]; k < start_[cell + 1]; ++k) {
        const float d2 = (sorted_[k] - q).squaredNorm();
        if (d2 < bestDistance2) {
          bestDistance2 = d2;
          best = int(items_[k]);
        }
      }
    };
    scan(c[0], c[1], c[2]);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy)
        for (std::int64_t dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && dy == 0 && dz == 0) continue;
          const std::int64_t d[3] = {dx, dy, dz};
          float bound = 0;
          for (int a = 0; a < 3; ++a) {
            const float gap = d[a] < 0 ? below[a] : d[a] > 0 ? above[a] : 0.0f;
            bound += gap * gap;
          }
          if (bound < bestDistance2) scan(c[0] + dx, c[1] + dy, c[2] + dz);
        }
  }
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
  {
    std::vector<Eigen::Vector3f> match;
    for (std::uint32_t i : firstPerVoxel(o.points, params.matchVoxel)) match.push_back(o.points[i]);
    o.grid.build(match, params.searchRadius);
  }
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
  o.extent =
      Eigen::Vector2d(2 * std::sqrt(std::max(0.0, mid + half)), 2 * std::sqrt(std::max(0.0, mid - half)));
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

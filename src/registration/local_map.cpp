#include "local_map.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace sieve {

namespace {

Point3f toPoint(const Eigen::Vector3d& v) {
  return {float(v.x()), float(v.y()), float(v.z())};
}

// R C R^T of an upper-triangle covariance.
std::array<float, 6> rotateCovariance(const std::array<float, 6>& c, const Eigen::Matrix3d& r) {
  Eigen::Matrix3d m;
  m << c[0], c[1], c[2], c[1], c[3], c[4], c[2], c[4], c[5];
  const Eigen::Matrix3d t = r * m * r.transpose();
  return {float(t(0, 0)), float(t(0, 1)), float(t(0, 2)), float(t(1, 1)), float(t(1, 2)), float(t(2, 2))};
}

}  // namespace

LocalMap::LocalMap(LocalMapParams params) : params_(params), inverse_(1.0 / params.voxel) {
  params_.pointsPerVoxel = std::clamp(params_.pointsPerVoxel, 1, 255);
}

void LocalMap::clear() {
  index_.clear();
  points_.clear();
  counts_.clear();
  keys_.clear();
  freeSlots_.clear();
  stored_ = 0;
}

std::uint32_t LocalMap::voxelSlot(std::uint64_t key) {
  std::uint32_t slot = index_.find(key);
  if (slot != VoxelHash::kAbsent) return slot;
  if (!freeSlots_.empty()) {
    slot = freeSlots_.back();
    freeSlots_.pop_back();
  } else {
    slot = std::uint32_t(counts_.size());
    counts_.push_back(0);
    keys_.push_back(0);
    points_.resize(points_.size() + std::size_t(params_.pointsPerVoxel));
  }
  counts_[slot] = 0;
  keys_[slot] = key;
  index_.insert(key, slot);
  return slot;
}

void LocalMap::add(const std::vector<SurfacePoint>& points, const RigidTransform& pose,
                   const SurfaceParams* refit) {
  const float spacing2 = float(params_.minSpacing * params_.minSpacing);
  const std::size_t capacity = std::size_t(params_.pointsPerVoxel);
  added_.clear();
  for (const SurfacePoint& s : points) {
    const Eigen::Vector3d p = pose * Eigen::Vector3d(s.position.x, s.position.y, s.position.z);
    const std::uint64_t key = packVoxelKey(voxelCoordinate(p.x(), inverse_), voxelCoordinate(p.y(), inverse_),
                                           voxelCoordinate(p.z(), inverse_));
    const std::uint32_t slot = voxelSlot(key);
    const std::size_t count = counts_[slot];
    if (count >= capacity) continue;
    SurfacePoint* stored = &points_[std::size_t(slot) * capacity];
    const Point3f q = toPoint(p);
    bool near = false;
    for (std::size_t j = 0; j < count && !near; ++j) {
      const float dx = stored[j].position.x - q.x, dy = stored[j].position.y - q.y,
                  dz = stored[j].position.z - q.z;
      near = dx * dx + dy * dy + dz * dz < spacing2;
    }
    if (near) continue;
    SurfacePoint& out = stored[count];
    out.position = q;
    out.normal = toPoint(pose.rotation * Eigen::Vector3d(s.normal.x, s.normal.y, s.normal.z));
    out.covariance = rotateCovariance(s.covariance, pose.rotation);
    out.information = rotateCovariance(s.information, pose.rotation);
    out.ground = s.ground;
    added_.emplace_back(slot, std::uint8_t(count));
    ++counts_[slot];
    ++stored_;
  }
  if (!refit) return;
  for (const auto& [slot, index] : added_) {
    SurfacePoint& point = points_[std::size_t(slot) * capacity + index];
    if (!point.ground) refitSurface(point, *refit);
  }
}

void LocalMap::refitSurface(SurfacePoint& point, const SurfaceParams& params) {
  const Point3f p = point.position;
  const float radius2 =
      float(std::min(params.radius, params_.voxel) * std::min(params.radius, params_.voxel));
  const std::int64_t cx = voxelCoordinate(p.x, inverse_), cy = voxelCoordinate(p.y, inverse_),
                     cz = voxelCoordinate(p.z, inverse_);
  const std::size_t capacity = std::size_t(params_.pointsPerVoxel);
  candidates_.clear();
  for (std::int64_t dx = -1; dx <= 1; ++dx)
    for (std::int64_t dy = -1; dy <= 1; ++dy)
      for (std::int64_t dz = -1; dz <= 1; ++dz) {
        const std::uint32_t slot = index_.find(packVoxelKey(cx + dx, cy + dy, cz + dz));
        if (slot == VoxelHash::kAbsent) continue;
        const SurfacePoint* stored = &points_[std::size_t(slot) * capacity];
        for (std::size_t j = 0, n = counts_[slot]; j < n; ++j) {
          const float ex = stored[j].position.x - p.x, ey = stored[j].position.y - p.y,
                      ez = stored[j].position.z - p.z;
          const float d2 = ex * ex + ey * ey + ez * ez;
          if (d2 <= radius2) candidates_.emplace_back(d2, &stored[j]);
        }
      }
  const std::size_t k = std::size_t(std::max(3, params.neighbours));
  if (candidates_.size() > k) {
    // Ties broken by the stored order, so the fit does not depend on pointer values.
    std::nth_element(candidates_.begin(), candidates_.begin() + std::ptrdiff_t(k), candidates_.end(),
                     [](const auto& a, const auto& b) {
                       return a.first < b.first || (a.first == b.first && a.second < b.second);
                     });
    candidates_.resize(k);
  }
  offsets_.clear();
  for (const auto& c : candidates_)
    offsets_.push_back({c.second->position.x - p.x, c.second->position.y - p.y, c.second->position.z - p.z});
  fitSurface(offsets_, params, point);
}

void LocalMap::removeFarFrom(const Eigen::Vector3d& position) {
  const double r2 = params_.radius * params_.radius;
  std::vector<std::uint64_t> far;
  index_.forEach([&](std::uint64_t key, std::uint32_t slot) {
    const SurfacePoint& first = points_[std::size_t(slot) * std::size_t(params_.pointsPerVoxel)];
    if (counts_[slot] == 0) return;
    const Eigen::Vector3d p(first.position.x, first.position.y, first.position.z);
    if ((p - position).squaredNorm() > r2) far.push_back(key);
  });
  for (std::uint64_t key : far) {
    const std::uint32_t slot = index_.find(key);
    stored_ -= counts_[slot];
    counts_[slot] = 0;
    freeSlots_.push_back(slot);
    index_.erase(key);
  }
}

namespace {

// Voxel offsets (dx, dy, dz) within Chebyshev distance kMaxRing of a voxel, ring by ring (ring r: max |d| =
// r).
constexpr int kMaxRing = 8;
struct Offset {
  std::int8_t d[3];
};
struct RingTable {
  std::vector<Offset> offsets;
  std::size_t end[kMaxRing + 1];  // ring r is offsets[end[r - 1] .. end[r])
  RingTable() {
    for (int r = 0; r <= kMaxRing; ++r) {
      for (int x = -r; x <= r; ++x)
        for (int y = -r; y <= r; ++y)
          for (int z = -r; z <= r; ++z)
            if (std::max({std::abs(x), std::abs(y), std::abs(z)}) == r)
              offsets.push_back({{std::int8_t(x), std::int8_t(y), std::int8_t(z)}});
      end[r] = offsets.size();
    }
  }
};
const RingTable& rings() {
  static const RingTable table;
  return table;
}

// How far (in voxels) a point at fraction f of its voxel is from the voxel d along one axis.
inline double gap(int d, double f) {
  return d > 0 ? double(d) - f : d < 0 ? double(-d) - 1.0 + f : 0.0;
}

}  // namespace

const SurfacePoint* LocalMap::nearest(const Eigen::Vector3f& q, float maxDistance2) const {
  const double x = q.x() * inverse_, y = q.y() * inverse_, z = q.z() * inverse_;
  const std::int64_t c[3] = {std::int64_t(std::floor(x)), std::int64_t(std::floor(y)),
                             std::int64_t(std::floor(z))};
  const double f[3] = {x - double(c[0]), y - double(c[1]), z - double(c[2])};
  // The voxels the search ball touches, visited ring by ring outwards: a ring whose nearest face lies beyond
  // the best point found so far, and every ring after it, hold nothing nearer. Within half a voxel that is
  // the 2 x 2 x 2 block towards q's nearest corner, within a voxel at most 3 x 3 x 3.
  const double reach = std::sqrt(double(maxDistance2)) * inverse_;
  const int lastRing = std::min(kMaxRing, int(std::ceil(reach)) + 1);
  const double face = std::min({f[0], 1 - f[0], f[1], 1 - f[1], f[2], 1 - f[2]});
  const double v2 = 1.0 / (inverse_ * inverse_);
  const std::size_t capacity = std::size_t(params_.pointsPerVoxel);
  const RingTable& table = rings();
  const SurfacePoint* best = nullptr;
  float bestDistance2 = maxDistance2;
  std::size_t begin = 0;
  for (int ring = 0; ring <= lastRing; ++ring) {
    if (ring > 0) {
      const double bound = double(ring - 1) + face;
      if (bound * bound * v2 >= double(bestDistance2)) break;
    }
    for (std::size_t k = begin; k < table.end[ring]; ++k) {
      const Offset& o = table.offsets[k];
      const double gx = gap(o.d[0], f[0]), gy = gap(o.d[1], f[1]), gz = gap(o.d[2], f[2]);
      if ((gx * gx + gy * gy + gz * gz) * v2 >= double(bestDistance2)) continue;
      const std::uint32_t slot = index_.find(packVoxelKey(c[0] + o.d[0], c[1] + o.d[1], c[2] + o.d[2]));
      if (slot == VoxelHash::kAbsent) continue;
      const SurfacePoint* stored = &points_[std::size_t(slot) * capacity];
      for (std::size_t j = 0, n = counts_[slot]; j < n; ++j) {
        const float dx = stored[j].position.x - q.x(), dy = stored[j].position.y - q.y(),
                    dz = stored[j].position.z - q.z();
        const float d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < bestDistance2) {
          bestDistance2 = d2;
          best = &stored[j];
        }
      }
    }
    begin = table.end[ring];
  }
  return best;
}

}  // namespace sieve

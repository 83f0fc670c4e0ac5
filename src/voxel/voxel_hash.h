// A flat open-addressing hash from a voxel's integer coordinates to a 32-bit value (the index of what the
// caller keeps for that voxel): the neighbour structure of registration's local map and of the accumulated
// map's thinning. Linear probing in a power-of-two table, deletion by backward shift (no tombstones), so a
// lookup is a few loads where std::unordered_map chases a node per probe.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

namespace sieve {

// Voxel coordinates packed 21 bits an axis (+-2^20 voxels: 200 km at 0.2 m).
inline std::uint64_t packVoxelKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kOffset = std::int64_t(1) << 20;
  constexpr std::uint64_t kMask = (std::uint64_t(1) << 21) - 1;
  return (std::uint64_t(x + kOffset) & kMask) | ((std::uint64_t(y + kOffset) & kMask) << 21) |
         ((std::uint64_t(z + kOffset) & kMask) << 42);
}

// The voxel index along one axis of coordinate v (m), with inverseSize = 1 / voxel edge.
inline std::int64_t voxelCoordinate(double v, double inverseSize) {
  return std::int64_t(std::floor(v * inverseSize));
}

// An open-addressing hash from packed voxel keys (packVoxelKey) to 32-bit values (a voxel's index), linear
// probing; cleared without freeing, so a stream of frames allocates once.
class VoxelHash {
 public:
  static constexpr std::uint32_t kAbsent = 0xFFFFFFFFu;  // find's answer for a key not stored

  std::size_t size() const { return size_; }  // keys stored
  void clear() {                              // no key, the table kept
    keys_.assign(keys_.size(), kEmpty);
    size_ = 0;
  }
  void reserve(std::size_t n) {  // room for n keys without rehashing
    if (n * 2 > keys_.size()) rehash(capacityFor(n));
  }

  std::uint32_t find(std::uint64_t key) const {  // the key's value, or kAbsent
    if (keys_.empty()) return kAbsent;
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) return kAbsent;
    }
  }
  // The value stored for key, or `value` stored and returned when the key is new.
  std::uint32_t insert(std::uint64_t key, std::uint32_t value) {
    if ((size_ + 1) * 2 > keys_.size()) rehash(capacityFor(size_ + 1));
    for (std::size_t i = slot(key);; i = (i + 1) & mask_) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) {
        keys_[i] = key;
        values_[i] = value;
        ++size_;
        return value;
      }
    }
  }
  void erase(std::uint64_t key) {
    if (keys_.empty()) return;
    std::size_t i = slot(key);
    while (keys_[i] != key) {
      if (keys_[i] == kEmpty) return;
      i = (i + 1) & mask_;
    }
    // Backward shift: move later entries of the probe run into the hole when their home slot allows it.
    for (std::size_t j = (i + 1) & mask_; keys_[j] != kEmpty; j = (j + 1) & mask_) {
      const std::size_t home = slot(keys_[j]);
      if (((j - home) & mask_) >= ((j - i) & mask_)) {
        keys_[i] = keys_[j];
        values_[i] = values_[j];
        i = j;
      }
    }
    keys_[i] = kEmpty;
    --size_;
  }
  // Calls f(key, value) for every entry, in table order (deterministic for a given insertion history).
  template <class F>
  void forEach(F&& f) const {
    for (std::size_t i = 0; i < keys_.size(); ++i)
      if (keys_[i] != kEmpty) f(keys_[i], values_[i]);
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t(0);  // no packed key has all 64 bits set
  static std::size_t capacityFor(std::size_t n) {
    std::size_t c = 16;
    while (c < n * 2) c <<= 1;
    return c;
  }
  std::size_t slot(std::uint64_t key) const {
    // Fibonacci hashing of the packed key: neighbouring voxels land far apart.
    return std::size_t((key * 0x9E3779B97F4A7C15ULL) >> shift_) & mask_;
  }
  void rehash(std::size_t capacity) {
    std::vector<std::uint64_t> oldKeys = std::move(keys_);
    std::vector<std::uint32_t> oldValues = std::move(values_);
    keys_.assign(capacity, kEmpty);
    values_.assign(capacity, 0);
    mask_ = capacity - 1;
    shift_ = 64;
    for (std::size_t c = capacity; c > 1; c >>= 1) --shift_;
    size_ = 0;
    for (std::size_t i = 0; i < oldKeys.size(); ++i)
      if (oldKeys[i] != kEmpty) insert(oldKeys[i], oldValues[i]);
  }

  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> values_;
  std::size_t mask_ = 0;
  int shift_ = 64;
  std::size_t size_ = 0;
};

}  // namespace sieve

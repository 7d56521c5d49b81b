// Integer voxel coordinates and their hash (spatial hashing with three large primes, as in
// Teschner et al. 2003), shared by the plane extractor and the ICP's nearest-neighbour map.
#pragma once

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace lasercam::ws::detail {

struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;
  bool operator==(const VoxelKey&) const = default;
};

struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const {
    return (static_cast<std::size_t>(static_cast<std::uint32_t>(k.x)) * 73856093u) ^
           (static_cast<std::size_t>(static_cast<std::uint32_t>(k.y)) * 19349669u) ^
           (static_cast<std::size_t>(static_cast<std::uint32_t>(k.z)) * 83492791u);
  }
};

[[nodiscard]] inline VoxelKey voxel_key(const Eigen::Vector3f& p, float size) {
  return {static_cast<std::int32_t>(std::floor(p.x() / size)),
          static_cast<std::int32_t>(std::floor(p.y() / size)),
          static_cast<std::int32_t>(std::floor(p.z() / size))};
}

// 21 bits per axis (cells within +-2^20 of the origin), for flat open-addressing tables.
[[nodiscard]] inline std::uint64_t pack_key(const VoxelKey& k) {
  auto f = [](std::int32_t v) {
    const std::int64_t u = std::int64_t{v} + (1 << 20);
    return static_cast<std::uint64_t>(u < 0 ? 0 : (u > (1 << 21) - 1 ? (1 << 21) - 1 : u));
  };
  return (f(k.x) << 42) | (f(k.y) << 21) | f(k.z);
}

// Slot of a packed key in a table of mask + 1 slots (a power of two, at least 2): the top
// bits of the Fibonacci product, which depend on every bit of the key. (Bits from the middle
// of the product ignore the high field, x: cells that differ only in x then share a slot,
// and their probe chains grow long.)
[[nodiscard]] inline std::size_t table_slot(std::uint64_t key, std::size_t mask) {
  return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> (64 - std::popcount(mask)));
}

// Dense ids of occupied voxels in order of first appearance (open addressing, linear
// probing, doubling at half load): for accumulating per-voxel sums in plain vectors.
class VoxelIds {
 public:
  // expected: how many distinct voxels at most are likely (a hint; the table starts small,
  // so that it stays in cache when the points share voxels, and grows).
  explicit VoxelIds(std::size_t expected) {
    std::size_t cap = 64;
    while (cap < 2 * std::min<std::size_t>(expected, std::size_t{1} << 14)) cap <<= 1;
    slots_.assign(cap, Slot{kEmpty, 0});
    mask_ = cap - 1;
  }
  // The voxel's id: an existing one, or size() before the call for a new voxel.
  std::uint32_t id(std::uint64_t key) {
    if (key == last_key_) return last_id_;
    std::size_t s = table_slot(key, mask_);
    while (slots_[s].key != kEmpty && slots_[s].key != key) s = (s + 1) & mask_;
    if (slots_[s].key == kEmpty) {
      if (2 * (size_ + 1) > slots_.size()) [[unlikely]] {
        grow();
        s = table_slot(key, mask_);
        while (slots_[s].key != kEmpty) s = (s + 1) & mask_;
      }
      slots_[s] = Slot{key, static_cast<std::uint32_t>(size_++)};
    }
    last_key_ = key;
    last_id_ = slots_[s].id;
    return last_id_;
  }
  [[nodiscard]] std::size_t size() const { return size_; }

 private:
  struct Slot {
    std::uint64_t key;
    std::uint32_t id;
  };
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  [[gnu::noinline]] void grow() {
    std::vector<Slot> old(2 * slots_.size(), Slot{kEmpty, 0});
    old.swap(slots_);
    mask_ = slots_.size() - 1;
    for (const Slot& o : old)
      if (o.key != kEmpty) {
        std::size_t s = table_slot(o.key, mask_);
        while (slots_[s].key != kEmpty) s = (s + 1) & mask_;
        slots_[s] = o;
      }
  }
  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  std::size_t size_ = 0;
  std::uint64_t last_key_ = kEmpty;
  std::uint32_t last_id_ = 0;
};

// A set of occupied voxels: one point per voxel thinning. The last key inserted or found is
// remembered (by VoxelIds), because consecutive points of a scan often fall in the same voxel.
class VoxelSet {
 public:
  // expected: how many distinct voxels at most are likely (a hint; the table grows).
  explicit VoxelSet(std::size_t expected) : ids_(expected) {}
  // True when the voxel was not in the set (and is now).
  bool insert(std::uint64_t key) {
    const std::size_t before = ids_.size();
    return ids_.id(key) == before;
  }

 private:
  VoxelIds ids_;
};

}  // namespace lasercam::ws::detail

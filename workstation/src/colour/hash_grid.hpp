// A spatial hash grid for fixed-radius neighbour search: points bucketed by integer cell
// (floor(p / cell)), stored cell by cell, with an open-addressing table from cell to range.
// Built in O(n) (count, prefix sum, scatter); queries visit the cells within a ring.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace lasercam::ws::detail {

class HashGrid {
 public:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  HashGrid(const std::vector<Eigen::Vector3f>& xyz, float cell) : inv_cell_(1.0f / cell) {
    const std::size_t n = xyz.size();
    std::size_t cap = 64;
    while (cap < 2 * n) cap <<= 1;
    keys_.assign(cap, kEmpty);
    ids_.assign(cap, 0);
    mask_ = cap - 1;
    point_cell_.assign(n, kNone);
    std::vector<std::uint32_t> counts;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3f& p = xyz[i];
      if (!p.allFinite()) continue;
      const Eigen::Vector3i c = coord(p);
      const std::uint64_t key = pack(c);
      std::size_t slot = hash(key);
      while (keys_[slot] != kEmpty && keys_[slot] != key) slot = (slot + 1) & mask_;
      if (keys_[slot] == kEmpty) {
        keys_[slot] = key;
        ids_[slot] = static_cast<std::uint32_t>(cell_coord_.size());
        cell_coord_.push_back(c);
        counts.push_back(0);
      }
      const std::uint32_t id = ids_[slot];
      point_cell_[i] = id;
      ++counts[id];
    }
    cell_start_.assign(counts.size() + 1, 0);
    for (std::size_t c = 0; c < counts.size(); ++c) cell_start_[c + 1] = cell_start_[c] + counts[c];
    std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    order_.assign(cell_start_.back(), 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (point_cell_[i] != kNone) order_[fill[point_cell_[i]]++] = static_cast<std::uint32_t>(i);
    }
  }

  [[nodiscard]] Eigen::Vector3i coord(const Eigen::Vector3f& p) const {
    return {static_cast<int>(std::floor(p.x() * inv_cell_)),
            static_cast<int>(std::floor(p.y() * inv_cell_)),
            static_cast<int>(std::floor(p.z() * inv_cell_))};
  }
  // Cell id of integer coordinates, or kNone.
  [[nodiscard]] std::uint32_t find(const Eigen::Vector3i& c) const {
    const std::uint64_t key = pack(c);
    std::size_t slot = hash(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return ids_[slot];
      slot = (slot + 1) & mask_;
    }
    return kNone;
  }

  [[nodiscard]] std::size_t cells() const { return cell_coord_.size(); }
  [[nodiscard]] const Eigen::Vector3i& cell_coord(std::size_t c) const { return cell_coord_[c]; }
  // Points of cell c are order()[cell_begin(c) .. cell_end(c)).
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return cell_start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return cell_start_[c + 1]; }
  [[nodiscard]] const std::vector<std::uint32_t>& order() const { return order_; }
  [[nodiscard]] std::uint32_t point_cell(std::size_t i) const { return point_cell_[i]; }

 private:
  static constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
  static std::uint64_t pack(const Eigen::Vector3i& c) {
    constexpr std::int64_t kOff = 1 << 20;
    constexpr std::uint64_t kMask = (1u << 21) - 1;
    return ((static_cast<std::uint64_t>(c.x() + kOff) & kMask) << 42) |
           ((static_cast<std::uint64_t>(c.y() + kOff) & kMask) << 21) |
           (static_cast<std::uint64_t>(c.z() + kOff) & kMask);
  }
  [[nodiscard]] std::size_t hash(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask_;
  }

  float inv_cell_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> ids_;
  std::size_t mask_ = 0;
  std::vector<Eigen::Vector3i> cell_coord_;
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint32_t> point_cell_;
};

}  // namespace lasercam::ws::detail

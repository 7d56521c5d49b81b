// A spatial hash grid for fixed-radius neighbour search: points bucketed by integer cell
// (floor(p / cell)), stored cell by cell in lexicographic cell order (x, then y, then z), with
// an open-addressing table from cell to its range. Cells consecutive in z are consecutive in
// memory, so a query over a (2k+1)^3 block visits (2k+1)^2 contiguous runs.
#pragma once

#include <algorithm>
#include <atomic>
#include <climits>
#include <cmath>
#include <cstdint>
#include <limits>
#include <thread>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "colour/parallel.hpp"

namespace lasercam::ws::detail {

class HashGrid {
 public:
  static constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

  struct Run {
    std::uint32_t begin, end;  // in order()
  };

  // with_table = false: no cell lookup table (find() and block() unusable; BlockCursor works).
  HashGrid(const std::vector<Eigen::Vector3f>& xyz, float cell, int threads = 0,
           bool with_table = true)
      : inv_cell_(1.0f / cell) {
    const std::size_t n = xyz.size();
    // Cell coordinates, and their bounds.
    std::vector<Eigen::Vector3i> cc(n);
    std::vector<std::uint8_t> finite(n);
    const int t = thread_count(threads);
    std::vector<Eigen::Vector3i> lo(static_cast<std::size_t>(t), Eigen::Vector3i::Constant(INT32_MAX));
    std::vector<Eigen::Vector3i> hi(static_cast<std::size_t>(t), Eigen::Vector3i::Constant(INT32_MIN));
    parallel_chunks(n, 16384, t, [&](std::size_t b, std::size_t e, int ti) {
      // Bounds kept locally: the threads' entries share a cache line.
      Eigen::Vector3i l = lo[static_cast<std::size_t>(ti)], h = hi[static_cast<std::size_t>(ti)];
      for (std::size_t i = b; i < e; ++i) {
        finite[i] = xyz[i].allFinite() ? 1 : 0;
        if (!finite[i]) continue;
        cc[i] = coord(xyz[i]);
        l = l.cwiseMin(cc[i]);
        h = h.cwiseMax(cc[i]);
      }
      lo[static_cast<std::size_t>(ti)] = l;
      hi[static_cast<std::size_t>(ti)] = h;
    });
    Eigen::Vector3i mn = lo[0], mx = hi[0];
    for (int i = 1; i < t; ++i) {
      mn = mn.cwiseMin(lo[static_cast<std::size_t>(i)]);
      mx = mx.cwiseMax(hi[static_cast<std::size_t>(i)]);
    }
    // A dense key in the same (x, y, z) lexicographic order, as few bits as the extent needs,
    // sorted by LSD radix sort (11-bit digits). Key and point index share one 64-bit word
    // when the key fits in 32 bits (any extent up to 2^32 cells: half the bytes to move).
    if ((mn.array() <= mx.array()).all()) {
      const std::uint64_t ny = static_cast<std::uint64_t>(mx.y() - mn.y() + 1);
      const std::uint64_t nz = static_cast<std::uint64_t>(mx.z() - mn.z() + 1);
      const std::uint64_t max_key = static_cast<std::uint64_t>(mx.x() - mn.x() + 1) * ny * nz;
      auto key_of = [&](std::size_t i) {
        const Eigen::Vector3i d = cc[i] - mn;
        return (static_cast<std::uint64_t>(d.x()) * ny + static_cast<std::uint64_t>(d.y())) * nz +
               static_cast<std::uint64_t>(d.z());
      };
      if (max_key <= std::numeric_limits<std::uint32_t>::max()) {
        std::vector<std::uint64_t> packed;
        packed.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
          if (finite[i]) packed.push_back(key_of(i) << 32 | i);
        }
        radix_sort(packed, max_key, [](std::uint64_t e) { return e >> 32; });
        index_cells(packed.size(), cc, [&](std::size_t s) { return packed[s] >> 32; },
                    [&](std::size_t s) { return static_cast<std::uint32_t>(packed[s]); });
      } else {
        std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed;
        keyed.reserve(n);
        for (std::size_t i = 0; i < n; ++i) {
          if (finite[i]) keyed.emplace_back(key_of(i), static_cast<std::uint32_t>(i));
        }
        radix_sort(keyed, max_key, [](const auto& e) { return e.first; });
        index_cells(keyed.size(), cc, [&](std::size_t s) { return keyed[s].first; },
                    [&](std::size_t s) { return keyed[s].second; });
      }
    }
    cell_start_.push_back(static_cast<std::uint32_t>(order_.size()));
    if (!with_table) return;
    std::size_t cap = 64;
    while (cap < 2 * cell_key_.size()) cap <<= 1;
    keys_.assign(cap, kEmpty);
    ids_.assign(cap, 0);
    mask_ = cap - 1;
    for (std::size_t c = 0; c < cell_key_.size(); ++c) {
      std::size_t slot = hash(cell_key_[c]);
      while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
      keys_[slot] = cell_key_[c];
      ids_[slot] = static_cast<std::uint32_t>(c);
    }
  }

  // Integer cell of a point, clamped to the key's range (+-2^20 cells).
  [[nodiscard]] Eigen::Vector3i coord(const Eigen::Vector3f& p) const {
    auto c = [this](float v) {
      constexpr float kLim = static_cast<float>(kOff);
      // floor by truncation (std::floor is a libm call without SSE4.1, and this runs for
      // every point of every grid).
      const float x = std::clamp(v * inv_cell_, -kLim, kLim - 1.0f);
      const int t = static_cast<int>(x);
      return t - (x < static_cast<float>(t) ? 1 : 0);
    };
    return {c(p.x()), c(p.y()), c(p.z())};
  }
  [[nodiscard]] Eigen::Vector3i cell_coord(std::size_t c) const { return unpack(cell_key_[c]); }
  // Cell id of integer coordinates, or kNone.
  [[nodiscard]] std::uint32_t find(const Eigen::Vector3i& c) const {
    if (keys_.empty()) return kNone;
    const std::uint64_t key = pack(c);
    std::size_t slot = hash(key);
    while (keys_[slot] != kEmpty) {
      if (keys_[slot] == key) return ids_[slot];
      slot = (slot + 1) & mask_;
    }
    return kNone;
  }

  [[nodiscard]] std::size_t cells() const { return cell_key_.size(); }
  // Points of cell c are order()[cell_begin(c) .. cell_end(c)).
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return cell_start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return cell_start_[c + 1]; }
  [[nodiscard]] const std::vector<std::uint32_t>& order() const { return order_; }

  // The runs of points in the cells within `ring` cells of cell c (a (2 ring + 1)^3 block),
  // by hashing each cell.
  void block(std::size_t c, int ring, std::vector<Run>& out) const {
    out.clear();
    const Eigen::Vector3i cc = cell_coord(c);
    for (int dx = -ring; dx <= ring; ++dx) {
      for (int dy = -ring; dy <= ring; ++dy) {
        for (int dz = -ring; dz <= ring; ++dz) {
          const std::uint32_t id = find(cc + Eigen::Vector3i(dx, dy, dz));
          if (id == kNone) continue;
          add_run(out, {cell_start_[id], cell_start_[id + 1]});
        }
      }
    }
  }

  // The same blocks for cells visited in increasing order, without hashing: cells are sorted
  // by key, and for a fixed (dx, dy) column offset the keys of (x+dx, y+dy, z-ring) grow with
  // the cell's key, so one cursor per column only moves forward through the sorted keys.
  class BlockCursor {
   public:
    BlockCursor(const HashGrid& g, int ring) : g_(g), ring_(ring) {}
    void block(std::size_t c, std::vector<Run>& out) {
      out.clear();
      const Eigen::Vector3i cc = g_.cell_coord(c);
      const int side = 2 * ring_ + 1;
      if (cur_.empty()) {
        cur_.resize(static_cast<std::size_t>(side) * side);
        for (int k = 0; k < side * side; ++k) {
          const std::uint64_t lo = pack(cc + offset(k, -ring_));
          cur_[static_cast<std::size_t>(k)] = static_cast<std::size_t>(
              std::lower_bound(g_.cell_key_.begin(), g_.cell_key_.end(), lo) -
              g_.cell_key_.begin());
        }
      }
      const std::size_t n = g_.cell_key_.size();
      for (int k = 0; k < side * side; ++k) {
        const std::uint64_t lo = pack(cc + offset(k, -ring_));
        const std::uint64_t hi = pack(cc + offset(k, ring_));
        std::size_t& i = cur_[static_cast<std::size_t>(k)];
        while (i < n && g_.cell_key_[i] < lo) ++i;
        std::size_t j = i;
        while (j < n && g_.cell_key_[j] <= hi) ++j;
        // Cells i..j-1 are the column's cells in [z - ring, z + ring]: one run of points.
        if (j > i) add_run(out, {g_.cell_start_[i], g_.cell_start_[j]});
      }
    }

   private:
    [[nodiscard]] Eigen::Vector3i offset(int k, int dz) const {
      const int side = 2 * ring_ + 1;
      return {k / side - ring_, k % side - ring_, dz};
    }
    const HashGrid& g_;
    int ring_;
    std::vector<std::size_t> cur_;
  };

 private:
  static void add_run(std::vector<Run>& out, Run r) {
    if (!out.empty() && out.back().end == r.begin) {
      out.back().end = r.end;  // adjacent in memory: one run
    } else {
      out.push_back(r);
    }
  }

  static constexpr std::uint64_t kEmpty = std::numeric_limits<std::uint64_t>::max();
  static constexpr std::int64_t kOff = 1 << 20;
  static constexpr std::uint64_t kMask = (1u << 21) - 1;

  static std::uint64_t pack(const Eigen::Vector3i& c) {
    auto field = [](int v) {
      return static_cast<std::uint64_t>(std::clamp<std::int64_t>(v + kOff, 0, kMask));
    };
    return (field(c.x()) << 42) | (field(c.y()) << 21) | field(c.z());
  }
  static Eigen::Vector3i unpack(std::uint64_t k) {
    return {static_cast<int>(static_cast<std::int64_t>((k >> 42) & kMask) - kOff),
            static_cast<int>(static_cast<std::int64_t>((k >> 21) & kMask) - kOff),
            static_cast<int>(static_cast<std::int64_t>(k & kMask) - kOff)};
  }
  [[nodiscard]] std::size_t hash(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> 20) & mask_;
  }

  template <typename T, typename KeyOf>
  static void radix_sort(std::vector<T>& v, std::uint64_t max_key, KeyOf key_of) {
    constexpr int kBits = 11;
    constexpr std::size_t kBuckets = std::size_t{1} << kBits;
    std::vector<T> tmp(v.size());
    std::vector<std::size_t> count(kBuckets);
    for (int shift = 0; shift < 64 && (max_key >> shift) > 0; shift += kBits) {
      std::fill(count.begin(), count.end(), 0);
      for (const auto& e : v) ++count[(key_of(e) >> shift) & (kBuckets - 1)];
      std::size_t sum = 0;
      for (auto& c : count) {
        const std::size_t k = c;
        c = sum;
        sum += k;
      }
      for (const auto& e : v) tmp[count[(key_of(e) >> shift) & (kBuckets - 1)]++] = e;
      v.swap(tmp);
    }
  }

  // order_, cell_key_ and cell_start_ (without its end) from the sorted keys.
  template <typename Key, typename Index>
  void index_cells(std::size_t m, const std::vector<Eigen::Vector3i>& cc, Key key, Index index) {
    order_.resize(m);
    for (std::size_t s = 0; s < m; ++s) {
      order_[s] = index(s);
      if (s == 0 || key(s) != key(s - 1)) {
        cell_key_.push_back(pack(cc[order_[s]]));
        cell_start_.push_back(static_cast<std::uint32_t>(s));
      }
    }
  }

  float inv_cell_;
  std::vector<std::uint64_t> cell_key_;
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> order_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::uint32_t> ids_;
  std::size_t mask_ = 0;
};

}  // namespace lasercam::ws::detail

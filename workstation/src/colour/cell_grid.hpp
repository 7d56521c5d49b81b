// A sorted cell grid for fixed-radius neighbour search: points bucketed by integer cell
// (floor(p / cell)) and stored cell by cell in lexicographic cell order (x, then y, then z).
// A cell is named by a dense key over the occupied box padded by one cell on every side,
//     key = ((x - x0) * ny + (y - y0)) * nz + (z - z0),
// so cells consecutive in z are consecutive in memory (a 3x3x3 block is 9 contiguous runs),
// the column at offset (dx, dy) is the key plus a constant, and the padding keeps every
// neighbour of an occupied cell inside the box (no wrap from one column into the next).
// No hash table: cells are found by binary search in the sorted keys, or, for cells visited
// in order, by forward-only cursors.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "core/parallel.hpp"

namespace lasercam::ws::detail {

// A fixed-size array left uninitialised (std::vector zero-fills, and every array here is
// written in full right after: the fill would be a second pass over memory).
template <typename T>
class Array {
 public:
  Array() = default;
  explicit Array(std::size_t n) : p_(n > 0 ? new T[n] : nullptr), n_(n) {}
  [[nodiscard]] std::size_t size() const { return n_; }
  [[nodiscard]] T* data() { return p_.get(); }
  [[nodiscard]] const T* data() const { return p_.get(); }
  T& operator[](std::size_t i) { return p_[i]; }
  const T& operator[](std::size_t i) const { return p_[i]; }
  void swap(Array& o) noexcept {
    p_.swap(o.p_);
    std::swap(n_, o.n_);
  }

 private:
  std::unique_ptr<T[]> p_;
  std::size_t n_ = 0;
};

// One stable counting pass over the elements 0 .. n - 1: place(i, pos) puts element i at
// pos, grouped by bucket_of(i) in 0 .. buckets - 1, in order. Every thread counts its own
// contiguous slice, the slices' offsets follow from the counts (slice by slice within a
// bucket: stable), then each thread places its slice. Returns the first position of every
// bucket, and n at the end (buckets + 1 entries).
template <typename BucketOf, typename Place>
std::vector<std::size_t> bucket_pass(std::size_t n, std::size_t buckets, BucketOf bucket_of,
                                     Place place, int threads) {
  const std::size_t slice = std::max<std::size_t>(65536, (n + threads - 1) / std::max(threads, 1));
  const std::size_t n_slices = std::max<std::size_t>(1, (n + slice - 1) / slice);
  std::vector<std::size_t> count(n_slices * buckets, 0);
  parallel_chunks(n, slice, threads, [&](std::size_t b, std::size_t e, int) {
    std::size_t* c = count.data() + (b / slice) * buckets;
    for (std::size_t i = b; i < e; ++i) ++c[bucket_of(i)];
  });
  std::vector<std::size_t> start(buckets + 1);
  std::size_t sum = 0;
  for (std::size_t d = 0; d < buckets; ++d) {
    start[d] = sum;
    for (std::size_t s = 0; s < n_slices; ++s) {
      const std::size_t k = count[s * buckets + d];
      count[s * buckets + d] = sum;
      sum += k;
    }
  }
  start[buckets] = sum;
  parallel_chunks(n, slice, threads, [&](std::size_t b, std::size_t e, int) {
    std::size_t* c = count.data() + (b / slice) * buckets;
    for (std::size_t i = b; i < e; ++i) place(i, c[bucket_of(i)]++);
  });
  return start;
}

// The integer cells of a cloud's finite points and their dense keys over the occupied box
// padded by one cell (see the top of this file); non-finite points take the key none().
class CellKeys {
 public:
  CellKeys(const std::vector<Eigen::Vector3f>& xyz, float cell, int threads) : inv_cell_(1.0f / cell) {
    const std::size_t n = xyz.size();
    // The box of the finite points in metres (each chunk its own, merged after), then its
    // cells: floor is monotone, so the cells' bounds are the bounds' cells.
    const std::size_t chunk = std::max<std::size_t>(16384, (n + threads - 1) / std::max(threads, 1));
    const std::size_t n_chunks = std::max<std::size_t>(1, (n + chunk - 1) / chunk);
    constexpr float kInf = std::numeric_limits<float>::infinity();
    std::vector<Eigen::Vector3f> lo(n_chunks, Eigen::Vector3f::Constant(kInf));
    std::vector<Eigen::Vector3f> hi(n_chunks, Eigen::Vector3f::Constant(-kInf));
    parallel_chunks(n, chunk, threads, [&](std::size_t b, std::size_t e, int) {
      Eigen::Vector3f l = lo[b / chunk], h = hi[b / chunk];
      for (std::size_t i = b; i < e; ++i) {
        if (!finite(xyz[i])) continue;
        l = l.cwiseMin(xyz[i]);
        h = h.cwiseMax(xyz[i]);
      }
      lo[b / chunk] = l;
      hi[b / chunk] = h;
    });
    Eigen::Vector3f l = lo[0], h = hi[0];
    for (std::size_t k = 1; k < n_chunks; ++k) {
      l = l.cwiseMin(lo[k]);
      h = h.cwiseMax(hi[k]);
    }
    if (!(l.array() <= h.array()).all()) return;  // no finite point
    const Eigen::Vector3i mn = coord(l), mx = coord(h);
    origin_ = mn - Eigen::Vector3i::Ones();
    nx_ = static_cast<std::uint64_t>(mx.x() - mn.x()) + 3;
    ny_ = static_cast<std::uint64_t>(mx.y() - mn.y()) + 3;
    nz_ = static_cast<std::uint64_t>(mx.z() - mn.z()) + 3;
    none_ = nx_ * ny_ * nz_;  // at most (2^21 + 2)^3 < 2^64
  }

  static bool finite(const Eigen::Vector3f& p) {
    return p.x() - p.x() == 0.0f && p.y() - p.y() == 0.0f && p.z() - p.z() == 0.0f;
  }
  // Integer cell of a point, clamped to +-2^20 cells.
  [[nodiscard]] Eigen::Vector3i coord(const Eigen::Vector3f& p) const {
    auto c = [this](float v) {
      constexpr float kLim = static_cast<float>(1 << 20);
      // floor by truncation (std::floor is a libm call without SSE4.1, and this runs for
      // every point of every grid).
      const float x = std::clamp(v * inv_cell_, -kLim, kLim - 1.0f);
      const int t = static_cast<int>(x);
      return t - (x < static_cast<float>(t) ? 1 : 0);
    };
    return {c(p.x()), c(p.y()), c(p.z())};
  }
  [[nodiscard]] std::uint64_t key(const Eigen::Vector3f& p) const {
    if (!finite(p)) return none_;
    const Eigen::Vector3i d = coord(p) - origin_;
    return (static_cast<std::uint64_t>(d.x()) * ny_ + static_cast<std::uint64_t>(d.y())) * nz_ +
           static_cast<std::uint64_t>(d.z());
  }
  // Keys are 0 .. none() - 1; none() is also the key of every non-finite point (0 when the
  // cloud has no finite point).
  [[nodiscard]] std::uint64_t none() const { return none_; }
  [[nodiscard]] std::uint64_t nx() const { return nx_; }
  [[nodiscard]] std::uint64_t ny() const { return ny_; }
  [[nodiscard]] std::uint64_t nz() const { return nz_; }

 private:
  float inv_cell_;
  Eigen::Vector3i origin_ = Eigen::Vector3i::Zero();  // cell of key 0
  std::uint64_t nx_ = 0, ny_ = 0, nz_ = 0;             // padded box, in cells
  std::uint64_t none_ = 0;
};

// Bits of the keys 0 .. max_key.
inline int key_bits(std::uint64_t max_key) {
  int bits = 0;
  while (bits < 64 && (max_key >> bits) > 0) ++bits;
  return bits;
}

class CellGrid {
 public:
  struct Run {
    std::uint32_t begin, end;  // in order()
  };

  CellGrid(const std::vector<Eigen::Vector3f>& xyz, float cell, int threads = 0)
      : CellGrid(xyz, CellKeys(xyz, cell, thread_count(threads)), thread_count(threads)) {}

  CellGrid(const std::vector<Eigen::Vector3f>& xyz, const CellKeys& keys, int t)
      : nx_(keys.nx()), ny_(keys.ny()), nz_(keys.nz()) {
    const std::size_t n = xyz.size();
    const std::size_t chunk = std::max<std::size_t>(16384, (n + t - 1) / std::max(t, 1));
    const std::uint64_t none = keys.none();
    if (none > 0) {
      auto key_of = [&](std::size_t i) { return keys.key(xyz[i]); };
      if (none <= std::numeric_limits<std::uint32_t>::max()) {
        // Key and point index in one 64-bit word: half the bytes to move.
        Array<std::uint64_t> packed(n);
        parallel_chunks(n, chunk, t, [&](std::size_t b, std::size_t e, int) {
          for (std::size_t i = b; i < e; ++i) packed[i] = key_of(i) << 32 | i;
        });
        radix_sort(packed, none, [](std::uint64_t e) { return e >> 32; }, t);
        index_cells(packed, none, [](std::uint64_t e) { return e >> 32; },
                    [](std::uint64_t e) { return static_cast<std::uint32_t>(e); });
      } else {
        struct Keyed {
          std::uint64_t key;
          std::uint32_t index;
        };
        Array<Keyed> keyed(n);
        parallel_chunks(n, chunk, t, [&](std::size_t b, std::size_t e, int) {
          for (std::size_t i = b; i < e; ++i) keyed[i] = {key_of(i), static_cast<std::uint32_t>(i)};
        });
        radix_sort(keyed, none, [](const Keyed& e) { return e.key; }, t);
        index_cells(keyed, none, [](const Keyed& e) { return e.key; },
                    [](const Keyed& e) { return e.index; });
      }
    }
    cell_start_.push_back(static_cast<std::uint32_t>(order_.size()));
  }

  [[nodiscard]] std::size_t cells() const { return cell_key_.size(); }
  // Points of cell c are order()[cell_begin(c) .. cell_end(c)).
  [[nodiscard]] std::uint32_t cell_begin(std::size_t c) const { return cell_start_[c]; }
  [[nodiscard]] std::uint32_t cell_end(std::size_t c) const { return cell_start_[c + 1]; }
  [[nodiscard]] const Array<std::uint32_t>& order() const { return order_; }

  // The runs of points in the cells within `ring` cells of cell c (a (2 ring + 1)^3 block,
  // clipped to the box): one binary search per column.
  void block(std::size_t c, int ring, std::vector<Run>& out) const {
    out.clear();
    const std::uint64_t k = cell_key_[c];
    const auto z = static_cast<std::int64_t>(k % nz_);
    const auto y = static_cast<std::int64_t>((k / nz_) % ny_);
    const auto x = static_cast<std::int64_t>(k / (nz_ * ny_));
    const std::int64_t z0 = std::max<std::int64_t>(0, z - ring);
    const std::int64_t z1 = std::min<std::int64_t>(static_cast<std::int64_t>(nz_) - 1, z + ring);
    for (std::int64_t X = std::max<std::int64_t>(0, x - ring);
         X <= std::min<std::int64_t>(static_cast<std::int64_t>(nx_) - 1, x + ring); ++X) {
      for (std::int64_t Y = std::max<std::int64_t>(0, y - ring);
           Y <= std::min<std::int64_t>(static_cast<std::int64_t>(ny_) - 1, y + ring); ++Y) {
        const std::uint64_t col = (static_cast<std::uint64_t>(X) * ny_ + static_cast<std::uint64_t>(Y)) * nz_;
        const auto i = std::lower_bound(cell_key_.begin(), cell_key_.end(), col + static_cast<std::uint64_t>(z0));
        const auto j = std::upper_bound(i, cell_key_.end(), col + static_cast<std::uint64_t>(z1));
        if (j > i) {
          add_run(out, {cell_start_[static_cast<std::size_t>(i - cell_key_.begin())],
                        cell_start_[static_cast<std::size_t>(j - cell_key_.begin())]});
        }
      }
    }
  }

  // The 3x3x3 block of cells visited in increasing order, without searching: for a fixed
  // (dx, dy) the keys of the column's cells z-1 .. z+1 are the cell's key plus a constant,
  // so they grow with the cell's key, and one cursor per column only moves forward through
  // the sorted keys (each cursor crosses every key once over a whole traversal).
  class NeighbourCursor {
   public:
    explicit NeighbourCursor(const CellGrid& g) : g_(g) {
      for (int k = 0; k < 9; ++k) {
        const auto dx = static_cast<std::int64_t>(k / 3 - 1), dy = static_cast<std::int64_t>(k % 3 - 1);
        off_[k] = (dx * static_cast<std::int64_t>(g.ny_) + dy) * static_cast<std::int64_t>(g.nz_) - 1;
      }
    }
    void block(std::size_t c, std::vector<Run>& out) {
      out.clear();
      const std::uint64_t key = g_.cell_key_[c];
      const std::uint64_t* keys = g_.cell_key_.data();
      const std::size_t n = g_.cell_key_.size();
      if (!started_) {
        for (int k = 0; k < 9; ++k) {
          cur_[k] = static_cast<std::size_t>(
              std::lower_bound(keys, keys + n, key + static_cast<std::uint64_t>(off_[k])) - keys);
        }
        started_ = true;
      }
      for (int k = 0; k < 9; ++k) {
        // Padding: key + off_[k] >= 0 and the column's three cells are its own.
        const std::uint64_t lo = key + static_cast<std::uint64_t>(off_[k]), hi = lo + 2;
        std::size_t i = cur_[k];
        while (i < n && keys[i] < lo) ++i;
        cur_[k] = i;
        std::size_t j = i;
        while (j < n && keys[j] <= hi) ++j;
        if (j > i) add_run(out, {g_.cell_start_[i], g_.cell_start_[j]});
      }
    }

   private:
    const CellGrid& g_;
    std::int64_t off_[9];
    std::size_t cur_[9] = {};
    bool started_ = false;
  };

 private:
  static void add_run(std::vector<Run>& out, Run r) {
    if (!out.empty() && out.back().end == r.begin) {
      out.back().end = r.end;  // adjacent in memory: one run
    } else {
      out.push_back(r);
    }
  }

  // LSD radix sort on key_of(e) in [0, max_key], stable: digits of at most 11 bits.
  template <typename T, typename KeyOf>
  static void radix_sort(Array<T>& v, std::uint64_t max_key, KeyOf key_of, int threads) {
    const int bits = key_bits(max_key);
    if (bits == 0) return;
    const int passes = (bits + 10) / 11;
    const int digit = (bits + passes - 1) / passes;
    const std::uint64_t mask = (std::uint64_t{1} << digit) - 1;
    Array<T> tmp(v.size());
    for (int p = 0; p < passes; ++p) {
      const int shift = p * digit;
      bucket_pass(
          v.size(), std::size_t{1} << digit,
          [&](std::size_t i) { return static_cast<std::size_t>((key_of(v[i]) >> shift) & mask); },
          [&](std::size_t i, std::size_t pos) { tmp[pos] = v[i]; }, threads);
      v.swap(tmp);
    }
  }

  // order_, cell_key_ and cell_start_ (without its end) from the sorted elements; elements
  // with key `none` (non-finite points) are at the end and left out.
  template <typename T, typename Key, typename Index>
  void index_cells(const Array<T>& v, std::uint64_t none, Key key, Index index) {
    std::size_t m = v.size();
    while (m > 0 && key(v[m - 1]) == none) --m;
    Array<std::uint32_t>(m).swap(order_);
    for (std::size_t s = 0; s < m; ++s) {
      order_[s] = index(v[s]);
      const std::uint64_t k = key(v[s]);
      if (s == 0 || k != cell_key_.back()) {
        cell_key_.push_back(k);
        cell_start_.push_back(static_cast<std::uint32_t>(s));
      }
    }
  }

  std::uint64_t nx_ = 0, ny_ = 0, nz_ = 0;  // padded box, in cells
  std::vector<std::uint64_t> cell_key_;
  std::vector<std::uint32_t> cell_start_;
  Array<std::uint32_t> order_;
};

}  // namespace lasercam::ws::detail

// Colour fusion and gain compensation (ws/fusion.hpp). Pure: no files, no PCL.
#include "lasercam/ws/fusion.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>

#include <Eigen/Dense>
#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

#include "colour/cell_grid.hpp"
#include "core/parallel.hpp"

namespace lasercam::ws {
namespace {

// Weights below this count as this, so that a neighbourhood seen only at an image border
// (weight 0) keeps its plain mean instead of losing its colour.
constexpr float kMinWeight = 1e-6f;

using Run = detail::CellGrid::Run;

// The cloud's attributes of point i, fetched ahead of a read in random order.
void prefetch_point(const Cloud& cl, std::uint32_t i) {
  __builtin_prefetch(&cl.xyz[i]);
  if (cl.has_colour()) {
    __builtin_prefetch(&cl.weight[i]);
    __builtin_prefetch(&cl.rgb[i]);
  }
  if (cl.has_intensity()) __builtin_prefetch(&cl.intensity[i]);
}
// SIMD width of the widest distance kernel: the point arrays hold this many floats of
// slack after their last point, so a kernel may load a whole block at a run's end.
constexpr std::size_t kLanes = 8;

// Points as the fusion loops read them: structure of arrays, premultiplied colour, in the
// grid's cell order, so that a column of cells is one contiguous run in every array. `cx`
// is x for coloured points and NaN for the others, so that an uncoloured point is never
// within any radius of anything (NaN <= r2 is false) and the kernels need no colour flag
// (an uncoloured query point reads its own x from the cloud).
struct Soa {
  detail::Array<float> cx, y, z, w, wr, wg, wb;

  [[nodiscard]] bool coloured(std::size_t j) const { return w[j] > 0.0f; }
};

Soa sorted_points(const Cloud& cl, const detail::CellGrid& grid, int threads) {
  const auto& order = grid.order();
  const std::size_t m = order.size();
  Soa s;
  for (auto* v : {&s.cx, &s.y, &s.z, &s.w, &s.wr, &s.wg, &s.wb}) detail::Array<float>(m + kLanes).swap(*v);
  const bool has = cl.has_colour();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  detail::parallel_chunks(m, 16384, threads, [&](std::size_t b, std::size_t e, int) {
    constexpr std::size_t kAhead = 16;  // the cloud is read in random order: prefetch
    for (std::size_t k = b; k < e; ++k) {
      if (k + kAhead < e) prefetch_point(cl, order[k + kAhead]);
      const std::uint32_t i = order[k];
      s.y[k] = cl.xyz[i].y();
      s.z[k] = cl.xyz[i].z();
      if (has && cl.weight[i] >= 0.0f) {
        const float w = std::max(cl.weight[i], kMinWeight);
        s.cx[k] = cl.xyz[i].x();
        s.w[k] = w;
        s.wr[k] = w * cl.rgb[i].r;
        s.wg[k] = w * cl.rgb[i].g;
        s.wb[k] = w * cl.rgb[i].b;
      } else {
        s.cx[k] = nan;
        s.w[k] = s.wr[k] = s.wg[k] = s.wb[k] = 0.0f;
      }
    }
  });
  for (std::size_t k = m; k < m + kLanes; ++k) {
    s.cx[k] = nan;
    s.y[k] = s.z[k] = s.w[k] = s.wr[k] = s.wg[k] = s.wb[k] = 0.0f;
  }
  return s;
}

struct Sum {
  float w = 0, r = 0, g = 0, b = 0;
  std::uint32_t n = 0;
};

// The kernels: sums over the coloured points of the runs of P within sqrt(r2) of q, read
// in place (no copy of the neighbourhood), with d2 = (dx^2 + dy^2) + dz^2 <= r2 in this
// order and without fused multiply-adds: the same float as a plain loop and as FLANN's L2
// distance. Whole blocks of lanes; the lanes past a run's end are masked off.
// The plain loop: for processors without AVX2 (and the reference of the vector kernel).
Sum accumulate_scalar(const Soa& P, const std::vector<Run>& runs, float qx, float qy, float qz,
                      float r2) {
  Sum s;
  for (const Run& rg : runs) {
    for (std::uint32_t j = rg.begin; j < rg.end; ++j) {
      const float dx = qx - P.cx[j], dy = qy - P.y[j], dz = qz - P.z[j];
      if ((dx * dx + dy * dy) + dz * dz <= r2) {
        s.w += P.w[j];
        s.r += P.wr[j];
        s.g += P.wg[j];
        s.b += P.wb[j];
        ++s.n;
      }
    }
  }
  return s;
}

#if defined(__x86_64__) && defined(__GNUC__)
#define LASERCAM_FUSION_AVX2 1
__attribute__((target("avx2"))) inline float hsum8(__m256 v) {
  alignas(32) float a[8];
  _mm256_store_ps(a, v);
  return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

// The lanes' totals.
__attribute__((target("avx2"))) inline Sum sum_of(__m256 w, __m256 r, __m256 g, __m256 b, __m256i n) {
  alignas(32) std::int32_t c[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(c), n);
  Sum s;
  s.w = hsum8(w);
  s.r = hsum8(r);
  s.g = hsum8(g);
  s.b = hsum8(b);
  s.n = static_cast<std::uint32_t>(c[0] + c[1] + c[2] + c[3] + c[4] + c[5] + c[6] + c[7]);
  return s;
}

// 8 candidates per step; chosen at run time (the build targets plain x86-64).
__attribute__((target("avx2"))) Sum accumulate_avx2(const Soa& P, const std::vector<Run>& runs,
                                                    float qx, float qy, float qz, float r2) {
  const __m256 X = _mm256_set1_ps(qx), Y = _mm256_set1_ps(qy), Z = _mm256_set1_ps(qz);
  const __m256 R2 = _mm256_set1_ps(r2);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256 sw = _mm256_setzero_ps(), sr = sw, sg = sw, sb = sw;
  __m256i sn = _mm256_setzero_si256();
  const float *px = P.cx.data(), *py = P.y.data(), *pz = P.z.data(), *pw = P.w.data(),
              *pr = P.wr.data(), *pg = P.wg.data(), *pb = P.wb.data();
  for (const Run& rg : runs) {
    for (std::uint32_t j = rg.begin; j < rg.end; j += 8) {
      const __m256 dx = _mm256_sub_ps(X, _mm256_loadu_ps(px + j));
      const __m256 dy = _mm256_sub_ps(Y, _mm256_loadu_ps(py + j));
      const __m256 dz = _mm256_sub_ps(Z, _mm256_loadu_ps(pz + j));
      const __m256 d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)),
                                      _mm256_mul_ps(dz, dz));
      const __m256i inside = _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(rg.end - j)), lane);
      const __m256 m = _mm256_and_ps(_mm256_cmp_ps(d2, R2, _CMP_LE_OQ),  // false for NaN
                                     _mm256_castsi256_ps(inside));
      sw = _mm256_add_ps(sw, _mm256_and_ps(m, _mm256_loadu_ps(pw + j)));
      sr = _mm256_add_ps(sr, _mm256_and_ps(m, _mm256_loadu_ps(pr + j)));
      sg = _mm256_add_ps(sg, _mm256_and_ps(m, _mm256_loadu_ps(pg + j)));
      sb = _mm256_add_ps(sb, _mm256_and_ps(m, _mm256_loadu_ps(pb + j)));
      sn = _mm256_sub_epi32(sn, _mm256_castps_si256(m));  // a true lane is -1
    }
  }
  return sum_of(sw, sr, sg, sb, sn);
}
#endif

// Two query points q[0..2] and q[3..5] against the same runs.
void accumulate_pair_scalar(const Soa& P, const std::vector<Run>& runs, const float* q, float r2,
                            Sum* out) {
  out[0] = accumulate_scalar(P, runs, q[0], q[1], q[2], r2);
  out[1] = accumulate_scalar(P, runs, q[3], q[4], q[5], r2);
}

#if defined(LASERCAM_FUSION_AVX2)
__attribute__((target("avx2"))) void accumulate_pair_avx2(const Soa& P, const std::vector<Run>& runs,
                                                          const float* q, float r2, Sum* out) {
  const __m256 X0 = _mm256_set1_ps(q[0]), Y0 = _mm256_set1_ps(q[1]), Z0 = _mm256_set1_ps(q[2]);
  const __m256 X1 = _mm256_set1_ps(q[3]), Y1 = _mm256_set1_ps(q[4]), Z1 = _mm256_set1_ps(q[5]);
  const __m256 R2 = _mm256_set1_ps(r2);
  const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  __m256 w0 = _mm256_setzero_ps(), r0 = w0, g0 = w0, b0 = w0, w1 = w0, r1 = w0, g1 = w0, b1 = w0;
  __m256i n0 = _mm256_setzero_si256(), n1 = n0;
  const float *px = P.cx.data(), *py = P.y.data(), *pz = P.z.data(), *pw = P.w.data(),
              *pr = P.wr.data(), *pg = P.wg.data(), *pb = P.wb.data();
  for (const Run& rg : runs) {
    for (std::uint32_t j = rg.begin; j < rg.end; j += 8) {
      const __m256 x = _mm256_loadu_ps(px + j), y = _mm256_loadu_ps(py + j), z = _mm256_loadu_ps(pz + j);
      const __m256 inside = _mm256_castsi256_ps(
          _mm256_cmpgt_epi32(_mm256_set1_epi32(static_cast<int>(rg.end - j)), lane));
      const __m256 dx0 = _mm256_sub_ps(X0, x), dy0 = _mm256_sub_ps(Y0, y), dz0 = _mm256_sub_ps(Z0, z);
      const __m256 dx1 = _mm256_sub_ps(X1, x), dy1 = _mm256_sub_ps(Y1, y), dz1 = _mm256_sub_ps(Z1, z);
      const __m256 m0 = _mm256_and_ps(
          _mm256_cmp_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx0, dx0), _mm256_mul_ps(dy0, dy0)),
                                      _mm256_mul_ps(dz0, dz0)),
                        R2, _CMP_LE_OQ),
          inside);
      const __m256 m1 = _mm256_and_ps(
          _mm256_cmp_ps(_mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx1, dx1), _mm256_mul_ps(dy1, dy1)),
                                      _mm256_mul_ps(dz1, dz1)),
                        R2, _CMP_LE_OQ),
          inside);
      const __m256 w = _mm256_loadu_ps(pw + j), r = _mm256_loadu_ps(pr + j),
                   g = _mm256_loadu_ps(pg + j), b = _mm256_loadu_ps(pb + j);
      w0 = _mm256_add_ps(w0, _mm256_and_ps(m0, w));
      r0 = _mm256_add_ps(r0, _mm256_and_ps(m0, r));
      g0 = _mm256_add_ps(g0, _mm256_and_ps(m0, g));
      b0 = _mm256_add_ps(b0, _mm256_and_ps(m0, b));
      n0 = _mm256_sub_epi32(n0, _mm256_castps_si256(m0));
      w1 = _mm256_add_ps(w1, _mm256_and_ps(m1, w));
      r1 = _mm256_add_ps(r1, _mm256_and_ps(m1, r));
      g1 = _mm256_add_ps(g1, _mm256_and_ps(m1, g));
      b1 = _mm256_add_ps(b1, _mm256_and_ps(m1, b));
      n1 = _mm256_sub_epi32(n1, _mm256_castps_si256(m1));
    }
  }
  out[0] = sum_of(w0, r0, g0, b0, n0);
  out[1] = sum_of(w1, r1, g1, b1, n1);
}
#endif

using Kernel = Sum (*)(const Soa&, const std::vector<Run>&, float, float, float, float);
using PairKernel = void (*)(const Soa&, const std::vector<Run>&, const float*, float, Sum*);
PairKernel pick_pair_kernel() {
#if defined(LASERCAM_FUSION_AVX2)
  if (__builtin_cpu_supports("avx2")) return accumulate_pair_avx2;
#endif
  return accumulate_pair_scalar;
}
Kernel pick_kernel() {
#if defined(LASERCAM_FUSION_AVX2)
  if (__builtin_cpu_supports("avx2")) return accumulate_avx2;
#endif
  return accumulate_scalar;
}

}  // namespace

FusedColours fuse_colours(const Cloud& cloud, const FusionOptions& opt, FusionStats* stats) {
  const std::size_t n = cloud.size();
  FusedColours out;
  // rgb is written for every point of the grid below (resize leaves Eigen vectors
  // uninitialised: no fill pass); weight and count only where a colour is found.
  out.rgb.resize(n);
  out.weight.assign(n, Cloud::kNoColour);
  out.count.assign(n, 0);
  FusionStats st;
  st.n_points = n;
  if (n == 0 || !(opt.radius_m > 0.0f)) {
    std::fill(out.rgb.begin(), out.rgb.end(), Eigen::Vector3f::Zero());
    if (stats) *stats = st;
    return out;
  }
  const bool dynamic = opt.min_neighbors > 0 && opt.max_radius_m > opt.radius_m;
  // Squared radii rounded from double, as PCL's radius search does.
  const float r2 = static_cast<float>(static_cast<double>(opt.radius_m) * opt.radius_m);
  const float R2sq = static_cast<float>(static_cast<double>(opt.max_radius_m) * opt.max_radius_m);
  const int big_ring = dynamic ? static_cast<int>(std::ceil(opt.max_radius_m / opt.radius_m)) : 1;
  static const Kernel vector_kernel = pick_kernel();
  static const PairKernel vector_pair_kernel = pick_pair_kernel();
  const Kernel accumulate = opt.simd ? vector_kernel : accumulate_scalar;
  const PairKernel accumulate_pair = opt.simd ? vector_pair_kernel : accumulate_pair_scalar;

  const detail::CellGrid grid(cloud.xyz, opt.radius_m, opt.threads);
  const Soa P = sorted_points(cloud, grid, opt.threads);
  const auto& order = grid.order();
  if (order.size() < n) std::fill(out.rgb.begin(), out.rgb.end(), Eigen::Vector3f::Zero());  // non-finite points

  std::atomic<std::size_t> n_grown{0}, n_below{0}, n_out{0};
  std::atomic<std::uint64_t> n_sum{0};
  constexpr std::uint32_t kAhead = 8;
  // An uncoloured point's own x is not in P.cx.
  auto query_x = [&](std::uint32_t s) { return P.coloured(s) ? P.cx[s] : cloud.xyz[order[s]].x(); };
  detail::parallel_chunks(grid.cells(), 256, opt.threads, [&](std::size_t cb, std::size_t ce, int) {
    std::vector<Run> runs, big_runs;
    detail::CellGrid::NeighbourCursor near(grid);
    std::vector<float> d2s;
    std::size_t grown = 0, below = 0, produced = 0;
    std::uint64_t sum_n = 0;
    for (std::size_t c = cb; c < ce; ++c) {
      near.block(c, runs);
      bool big_ready = false;
      Sum pair[2];
      for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
        if (s + kAhead < order.size()) {
          // The outputs are written in the cloud's order, i.e. at random: prefetch them.
          const std::uint32_t a = order[s + kAhead];
          __builtin_prefetch(&out.rgb[a], 1);
          __builtin_prefetch(&out.weight[a], 1);
          __builtin_prefetch(&out.count[a], 1);
        }
        const std::uint32_t i = order[s];
        const bool qc = P.coloured(s);
        const float qx = query_x(s), qy = P.y[s], qz = P.z[s];
        // The cell's points two at a time through one pass over the runs (one load of each
        // candidate for both).
        const std::uint32_t k = s - grid.cell_begin(c);
        if (k % 2 == 0) {
          if (s + 1 < grid.cell_end(c)) {
            const float q[6] = {qx, qy, qz, query_x(s + 1), P.y[s + 1], P.z[s + 1]};
            accumulate_pair(P, runs, q, r2, pair);
          } else {
            pair[0] = accumulate(P, runs, qx, qy, qz, r2);
          }
        }
        if (!opt.colour_uncoloured && !qc) {
          out.rgb[i] = Eigen::Vector3f::Zero();
          continue;
        }
        Sum sum = pair[k % 2];
        if (dynamic && sum.n - (qc ? 1u : 0u) < static_cast<std::uint32_t>(opt.min_neighbors)) {
          // Grow the radius to the K-th coloured neighbour's distance, up to R2.
          if (!big_ready) {
            grid.block(c, big_ring, big_runs);
            big_ready = true;
          }
          d2s.clear();
          for (const Run& rg : big_runs) {
            for (std::uint32_t j = rg.begin; j < rg.end; ++j) {
              if (j == s || !P.coloured(j)) continue;
              const float dx = qx - P.cx[j], dy = qy - P.y[j], dz = qz - P.z[j];
              const float d2 = (dx * dx + dy * dy) + dz * dz;
              if (d2 <= R2sq) d2s.push_back(d2);
            }
          }
          float rho2 = R2sq;
          const auto K = static_cast<std::size_t>(opt.min_neighbors);
          if (d2s.size() >= K) {
            std::nth_element(d2s.begin(), d2s.begin() + static_cast<std::ptrdiff_t>(K - 1),
                             d2s.end());
            rho2 = std::max(r2, d2s[K - 1]);
          } else {
            ++below;
          }
          if (rho2 > r2) {
            ++grown;
            sum = accumulate(P, big_runs, qx, qy, qz, rho2);
          }
        }
        if (sum.n == 0) {
          out.rgb[i] = Eigen::Vector3f::Zero();
          continue;
        }
        out.rgb[i] = Eigen::Vector3f(sum.r, sum.g, sum.b) / sum.w;
        out.weight[i] = sum.w / static_cast<float>(sum.n);
        out.count[i] = sum.n;
        ++produced;
        sum_n += sum.n;
      }
    }
    n_grown += grown;
    n_below += below;
    n_out += produced;
    n_sum += sum_n;
  });
  st.n_grown = n_grown;
  st.n_below_k = n_below;
  st.n_coloured_out = n_out;
  st.mean_neighbours = n_out > 0 ? static_cast<double>(n_sum) / static_cast<double>(n_out) : 0.0;
  if (cloud.has_colour()) {
    st.n_coloured_in = static_cast<std::size_t>(
        std::count_if(cloud.weight.begin(), cloud.weight.end(), [](float w) { return w >= 0.0f; }));
  }
  if (stats) *stats = st;
  return out;
}

namespace {
std::uint8_t to_byte(float v) {
  return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.0f, 255.0f)));
}
}  // namespace

Cloud fuse(const Cloud& cloud, const FusionOptions& options, FusionStats* stats) {
  const FusedColours f = fuse_colours(cloud, options, stats);
  Cloud out = cloud;
  out.rgb.assign(cloud.size(), Rgb{});
  out.weight = f.weight;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (f.weight[i] >= 0.0f) out.rgb[i] = Rgb{to_byte(f.rgb[i][0]), to_byte(f.rgb[i][1]),
                                              to_byte(f.rgb[i][2])};
  }
  return out;
}

namespace {

// A point as the voxel variant reads it, grouped by voxel (24 bytes: below glibc's largest
// mmap threshold for a few million points, so the memory is reused from one call to the
// next instead of faulted in again; the key is computed again from x y z, not carried).
struct VoxelPoint {
  float x, y, z, weight, intensity;
  Rgb rgb;
};

struct VoxelSums {
  double x = 0, y = 0, z = 0, r = 0, g = 0, b = 0, w = 0, w_raw = 0, in = 0;
  std::uint32_t n = 0, coloured = 0;

  void add(const VoxelPoint& p) {
    x += p.x;
    y += p.y;
    z += p.z;
    in += p.intensity;
    ++n;
    if (p.weight >= 0.0f) {
      const double wi = std::max(p.weight, kMinWeight);
      r += wi * p.rgb.r;
      g += wi * p.rgb.g;
      b += wi * p.rgb.b;
      w += wi;
      w_raw += p.weight;
      ++coloured;
    }
  }
};

// One voxel's output before it is placed.
struct VoxelOut {
  Eigen::Vector3f xyz, rgb;
  float weight, intensity;
  std::uint32_t count;
};

VoxelOut voxel_out(const VoxelSums& a) {
  const double cnt = a.n;
  VoxelOut o{Eigen::Vector3f(static_cast<float>(a.x / cnt), static_cast<float>(a.y / cnt),
                             static_cast<float>(a.z / cnt)),
             Eigen::Vector3f::Zero(), Cloud::kNoColour, static_cast<float>(a.in / cnt), a.n};
  if (a.coloured > 0) {
    o.rgb = Eigen::Vector3f(static_cast<float>(a.r / a.w), static_cast<float>(a.g / a.w),
                            static_cast<float>(a.b / a.w));
    o.weight = static_cast<float>(a.w_raw / a.coloured);
  }
  return o;
}

}  // namespace

// Voxels: one stable counting pass groups the points by the top (at most 8) bits of their
// voxel key, carrying their attributes (the cloud is read once, front to back); each group
// is then summed on its own, in a dense array over its key range when that is small beside
// its points (in cache), else after sorting the group by key. Within a voxel the points are
// summed in the cloud's order, whatever the thread count.
VoxelFusion fuse_voxels(const Cloud& cloud, float voxel_m, int threads) {
  VoxelFusion out;
  if (cloud.empty() || !(voxel_m > 0.0f)) return out;
  const int t = detail::thread_count(threads);
  const detail::CellKeys keys(cloud.xyz, voxel_m, t);
  if (keys.none() == 0) return out;  // no finite point
  const std::size_t n = cloud.size();
  const bool has = cloud.has_colour();
  const bool has_int = cloud.has_intensity();
  // Key `none` (non-finite points) is the largest: its group is the last, and dropped.
  const int bits = detail::key_bits(keys.none());
  // 2^8 groups: few enough that the placing pass's open cache lines (one per group) stay in
  // the first-level cache; for a box of more than 2^24 voxels, up to 2^12 groups, so that a
  // group still spans at most 2^16 keys (boxes up to 2^28 voxels).
  const int shift = bits <= 24 ? std::max(0, bits - 8) : std::max(16, bits - 12);
  const std::size_t n_groups = (keys.none() >> shift) + 1;
  const std::uint64_t span = std::uint64_t{1} << shift;  // keys per group
  // Per point: its group (at most 2^12 + 1 groups) in the high half, its key within the
  // group (low 16 bits; used only where a group spans at most 2^16 keys) in the low half.
  const bool dense_keys = shift <= 16;
  detail::Array<std::uint32_t> key_info(n);
  detail::parallel_chunks(n, 16384, t, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const std::uint64_t k = keys.key(cloud.xyz[i]);
      key_info[i] = static_cast<std::uint32_t>((k >> shift) << 16 | (k & (span - 1) & 0xFFFF));
    }
  });
  detail::Array<VoxelPoint> grouped(n);
  detail::Array<std::uint16_t> local(dense_keys ? n : 0);  // kept beside: 24-byte points
  const std::vector<std::size_t> start = detail::bucket_pass(
      n, n_groups, [&](std::size_t i) { return static_cast<std::size_t>(key_info[i] >> 16); },
      [&](std::size_t i, std::size_t pos) {
        const Eigen::Vector3f& p = cloud.xyz[i];
        grouped[pos] = VoxelPoint{p.x(), p.y(), p.z(), has ? cloud.weight[i] : Cloud::kNoColour,
                                  has_int ? cloud.intensity[i] : 0.0f, has ? cloud.rgb[i] : Rgb{}};
        if (dense_keys) local[pos] = static_cast<std::uint16_t>(key_info[i]);
      },
      t);
  detail::Array<std::uint32_t>().swap(key_info);
  auto key_of = [&](const VoxelPoint& p) { return keys.key(Eigen::Vector3f(p.x, p.y, p.z)); };

  std::vector<std::vector<VoxelOut>> found(n_groups);
  std::vector<std::vector<VoxelSums>> dense(static_cast<std::size_t>(t));
  std::vector<std::vector<std::uint64_t>> seen_bits(static_cast<std::size_t>(t));
  std::vector<std::vector<std::pair<std::uint64_t, std::size_t>>> sparse(static_cast<std::size_t>(t));
  detail::parallel_chunks(n_groups, 4, t, [&](std::size_t gb, std::size_t ge, int ti) {
    for (std::size_t g = gb; g < ge; ++g) {
      const std::size_t b = start[g], e = start[g + 1];
      if (b == e) continue;
      const std::uint64_t base = static_cast<std::uint64_t>(g) << shift;
      std::vector<VoxelOut>& res = found[g];
      if (dense_keys) {
        // Sums by local key, and a bitmap of the keys seen, read back in key order.
        std::vector<VoxelSums>& d = dense[static_cast<std::size_t>(ti)];
        std::vector<std::uint64_t>& seen = seen_bits[static_cast<std::size_t>(ti)];
        if (d.size() < span) {
          d.resize(span);
          seen.assign(span / 64 + 1, 0);
        }
        // The non-finite points' key none() is no cell's: it can only share the last group.
        const bool none_here = keys.none() - base < span;
        for (std::size_t j = b; j < e; ++j) {
          const std::uint16_t k = local[j];
          if (none_here && base + k == keys.none()) continue;
          d[k].add(grouped[j]);
          seen[k >> 6] |= std::uint64_t{1} << (k & 63);
        }
        for (std::size_t wi = 0; wi <= (span - 1) / 64; ++wi) {
          for (std::uint64_t bitsw = seen[wi]; bitsw != 0; bitsw &= bitsw - 1) {
            const std::size_t k = wi * 64 + static_cast<std::size_t>(__builtin_ctzll(bitsw));
            res.push_back(voxel_out(d[k]));
            d[k] = VoxelSums{};
          }
          seen[wi] = 0;
        }
      } else {
        // (key, position) pairs: each key computed once; the position breaks ties, so a
        // voxel's points stay in the cloud's order.
        std::vector<std::pair<std::uint64_t, std::size_t>>& kp = sparse[static_cast<std::size_t>(ti)];
        kp.clear();
        for (std::size_t j = b; j < e; ++j) kp.emplace_back(key_of(grouped[j]), j);
        std::sort(kp.begin(), kp.end());
        for (std::size_t j = 0; j < kp.size() && kp[j].first != keys.none();) {
          VoxelSums a;
          const std::uint64_t k = kp[j].first;
          for (; j < kp.size() && kp[j].first == k; ++j) a.add(grouped[kp[j].second]);
          res.push_back(voxel_out(a));
        }
      }
    }
  });
  std::vector<std::size_t> at(n_groups + 1, 0);
  for (std::size_t g = 0; g < n_groups; ++g) at[g + 1] = at[g] + found[g].size();
  const std::size_t nv = at[n_groups];
  Cloud& vc = out.cloud;
  vc.xyz.resize(nv);
  vc.rgb.assign(nv, Rgb{});
  vc.weight.resize(nv);
  if (has_int) vc.intensity.resize(nv);
  out.rgb.resize(nv);
  out.count.resize(nv);
  detail::parallel_chunks(n_groups, 64, t, [&](std::size_t gb, std::size_t ge, int) {
    for (std::size_t g = gb; g < ge; ++g) {
      for (std::size_t k = 0; k < found[g].size(); ++k) {
        const VoxelOut& o = found[g][k];
        const std::size_t v = at[g] + k;
        vc.xyz[v] = o.xyz;
        vc.weight[v] = o.weight;
        if (has_int) vc.intensity[v] = o.intensity;
        out.rgb[v] = o.rgb;
        out.count[v] = o.count;
        if (o.weight >= 0.0f) vc.rgb[v] = Rgb{to_byte(o.rgb[0]), to_byte(o.rgb[1]), to_byte(o.rgb[2])};
      }
    }
  });
  return out;
}

CaptureGains estimate_gains(const Cloud& cloud, const GainOptions& opt) {
  CaptureGains res;
  if (!cloud.has_colour() || !cloud.has_capture() || cloud.empty()) return res;
  const int n_cap = 1 + *std::max_element(cloud.capture.begin(), cloud.capture.end());
  res.gain.assign(static_cast<std::size_t>(n_cap), Eigen::Vector3f::Ones());
  res.n_overlap.assign(static_cast<std::size_t>(n_cap), 0);

  const detail::CellGrid grid(cloud.xyz, opt.radius_m, opt.threads);
  const auto& order = grid.order();
  const float r2 = opt.radius_m * opt.radius_m;
  auto usable = [&](std::uint32_t i) {
    if (cloud.weight[i] < 0.0f) return false;
    const Rgb& c = cloud.rgb[i];
    // Saturated or black pixels carry no gain information.
    return std::max({c.r, c.g, c.b}) < 254 && std::max({c.r, c.g, c.b}) > 2;
  };

  // Per ordered capture pair (a, b): N, sum of a's colours, sum of b's local means around them.
  const std::size_t nn = static_cast<std::size_t>(n_cap) * n_cap;
  std::vector<double> N(nn, 0.0);
  std::vector<Eigen::Vector3d> I(nn, Eigen::Vector3d::Zero()), J(nn, Eigen::Vector3d::Zero());
  std::mutex merge;
  detail::parallel_chunks(grid.cells(), 64, opt.threads, [&](std::size_t cb, std::size_t ce, int) {
    std::vector<double> tN(nn, 0.0);
    std::vector<Eigen::Vector3d> tI(nn, Eigen::Vector3d::Zero()), tJ(nn, Eigen::Vector3d::Zero());
    std::vector<Run> ranges;
    detail::CellGrid::NeighbourCursor near(grid);
    std::vector<Eigen::Vector3d> local_sum(static_cast<std::size_t>(n_cap));
    std::vector<int> local_n(static_cast<std::size_t>(n_cap), 0);
    std::vector<int> touched;
    for (std::size_t c = cb; c < ce; ++c) {
      near.block(c, ranges);
      for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
        const std::uint32_t i = order[s];
        if (!usable(i)) continue;
        const int a = cloud.capture[i];
        const Eigen::Vector3f& q = cloud.xyz[i];
        touched.clear();
        for (const Run& rg : ranges) {
          for (std::uint32_t t = rg.begin; t < rg.end; ++t) {
            const std::uint32_t j = order[t];
            const int b = cloud.capture[j];
            if (b == a || !usable(j)) continue;
            if ((cloud.xyz[j] - q).squaredNorm() > r2) continue;
            if (local_n[static_cast<std::size_t>(b)] == 0) {
              touched.push_back(b);
              local_sum[static_cast<std::size_t>(b)].setZero();
            }
            ++local_n[static_cast<std::size_t>(b)];
            local_sum[static_cast<std::size_t>(b)] +=
                Eigen::Vector3d(cloud.rgb[j].r, cloud.rgb[j].g, cloud.rgb[j].b);
          }
        }
        const Eigen::Vector3d ci(cloud.rgb[i].r, cloud.rgb[i].g, cloud.rgb[i].b);
        for (const int b : touched) {
          const std::size_t k = static_cast<std::size_t>(a) * n_cap + b;
          tN[k] += 1.0;
          tI[k] += ci;
          tJ[k] += local_sum[static_cast<std::size_t>(b)] / local_n[static_cast<std::size_t>(b)];
          local_n[static_cast<std::size_t>(b)] = 0;
        }
      }
    }
    const std::lock_guard<std::mutex> lock(merge);
    for (std::size_t k = 0; k < nn; ++k) {
      N[k] += tN[k];
      I[k] += tI[k];
      J[k] += tJ[k];
    }
  });

  for (int a = 0; a < n_cap; ++a) {
    for (int b = 0; b < n_cap; ++b) {
      const double nab = N[static_cast<std::size_t>(a) * n_cap + b];
      if (nab > 0) res.n_overlap[static_cast<std::size_t>(a)] += static_cast<std::size_t>(nab);
      if (a < b && (nab > 0 || N[static_cast<std::size_t>(b) * n_cap + a] > 0)) ++res.n_pairs;
    }
  }
  // Log gains x_k = log g_k: each ordered pair (a, b) asks x_a - x_b = log(Jbar / Ibar), with
  // weight N_ab. A weak prior towards 0 fixes the common scale: the (overlap-weighted)
  // geometric mean of each connected group's gains is 1, and a capture alone keeps gain 1.
  double n_total = 0.0;
  for (const double v : N) n_total += v;
  const double prior = opt.prior_weight * std::max(1.0, n_total) / n_cap;
  for (int ch = 0; ch < 3; ++ch) {
    Eigen::MatrixXd A = Eigen::MatrixXd::Identity(n_cap, n_cap) * prior;
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n_cap);
    for (int a = 0; a < n_cap; ++a) {
      for (int b = 0; b < n_cap; ++b) {
        const std::size_t k = static_cast<std::size_t>(a) * n_cap + b;
        if (N[k] <= 0.0 || I[k][ch] <= 0.0 || J[k][ch] <= 0.0) continue;
        const double l = std::log(J[k][ch] / I[k][ch]);
        A(a, a) += N[k];
        A(b, b) += N[k];
        A(a, b) -= N[k];
        A(b, a) -= N[k];
        rhs[a] += N[k] * l;
        rhs[b] -= N[k] * l;
      }
    }
    const Eigen::VectorXd x = A.ldlt().solve(rhs);
    for (int k = 0; k < n_cap; ++k) {
      res.gain[static_cast<std::size_t>(k)][ch] = static_cast<float>(std::exp(x[k]));
    }
  }
  return res;
}

Cloud apply_gains(const Cloud& cloud, const CaptureGains& gains) {
  Cloud out = cloud;
  if (!cloud.has_colour() || !cloud.has_capture()) return out;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.weight[i] < 0.0f || cloud.capture[i] >= gains.gain.size()) continue;
    const Eigen::Vector3f& g = gains.gain[cloud.capture[i]];
    const Rgb& c = cloud.rgb[i];
    out.rgb[i] = Rgb{to_byte(g[0] * c.r), to_byte(g[1] * c.g), to_byte(g[2] * c.b)};
  }
  return out;
}

}  // namespace lasercam::ws

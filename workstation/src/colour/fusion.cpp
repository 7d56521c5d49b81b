// Colour fusion and gain compensation (ws/fusion.hpp). Pure: no files, no PCL.
#include "lasercam/ws/fusion.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include <Eigen/Dense>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "colour/hash_grid.hpp"
#include "colour/parallel.hpp"

namespace lasercam::ws {
namespace {

// Weights below this count as this, so that a neighbourhood seen only at an image border
// (weight 0) keeps its plain mean instead of losing its colour.
constexpr float kMinWeight = 1e-6f;
// Padding coordinate: its squared distance to any real point is huge but finite.
constexpr float kFar = 1e18f;

using Run = detail::HashGrid::Run;

// Points as the fusion loops read them: structure of arrays, premultiplied colour, in the
// grid's cell order (or gathered from a block of cells, padded to a multiple of 4).
struct Soa {
  std::vector<float> x, y, z, w, wr, wg, wb, c;  // c: 1 if coloured, else 0 (and w = 0)
  std::size_t n = 0;

  void resize(std::size_t m) {
    for (auto* v : {&x, &y, &z, &w, &wr, &wg, &wb, &c}) v->resize(m);
    n = m;
  }
  // Copies the runs of `src`, then pads with far, colourless points.
  void gather(const Soa& src, const std::vector<Run>& runs) {
    std::size_t m = 0;
    for (const Run& r : runs) m += r.end - r.begin;
    const std::size_t padded = (m + 3) & ~std::size_t{3};
    if (x.size() < padded) {
      for (auto* v : {&x, &y, &z, &w, &wr, &wg, &wb, &c}) v->resize(padded);
    }
    std::size_t o = 0;
    for (const Run& r : runs) {
      const std::size_t len = r.end - r.begin;
      auto cp = [&](std::vector<float>& dst, const std::vector<float>& s) {
        std::copy_n(s.data() + r.begin, len, dst.data() + o);
      };
      cp(x, src.x);
      cp(y, src.y);
      cp(z, src.z);
      cp(w, src.w);
      cp(wr, src.wr);
      cp(wg, src.wg);
      cp(wb, src.wb);
      cp(c, src.c);
      o += len;
    }
    for (; o < padded; ++o) {
      x[o] = y[o] = z[o] = kFar;
      w[o] = wr[o] = wg[o] = wb[o] = c[o] = 0.0f;
    }
    n = padded;
  }
};

Soa sorted_points(const Cloud& cl, const detail::HashGrid& grid, int threads) {
  const auto& order = grid.order();
  Soa s;
  s.resize(order.size());
  const bool has = cl.has_colour();
  detail::parallel_chunks(order.size(), 16384, threads, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t k = b; k < e; ++k) {
      const std::uint32_t i = order[k];
      s.x[k] = cl.xyz[i].x();
      s.y[k] = cl.xyz[i].y();
      s.z[k] = cl.xyz[i].z();
      if (has && cl.weight[i] >= 0.0f) {
        const float w = std::max(cl.weight[i], kMinWeight);
        s.w[k] = w;
        s.wr[k] = w * cl.rgb[i].r;
        s.wg[k] = w * cl.rgb[i].g;
        s.wb[k] = w * cl.rgb[i].b;
        s.c[k] = 1.0f;
      } else {
        s.w[k] = s.wr[k] = s.wg[k] = s.wb[k] = s.c[k] = 0.0f;
      }
    }
  });
  return s;
}

struct Sum {
  float w = 0, r = 0, g = 0, b = 0, n = 0;
};

// Sums over the points of L within sqrt(r2) of q (d2 = (dx^2 + dy^2) + dz^2 <= r2).
inline Sum accumulate(const Soa& L, float qx, float qy, float qz, float r2) {
  Sum s;
#if defined(__SSE2__)
  const __m128 X = _mm_set1_ps(qx), Y = _mm_set1_ps(qy), Z = _mm_set1_ps(qz);
  const __m128 R2 = _mm_set1_ps(r2);
  __m128 sw = _mm_setzero_ps(), sr = sw, sg = sw, sb = sw, sn = sw;
  for (std::size_t j = 0; j < L.n; j += 4) {
    const __m128 dx = _mm_sub_ps(X, _mm_loadu_ps(L.x.data() + j));
    const __m128 dy = _mm_sub_ps(Y, _mm_loadu_ps(L.y.data() + j));
    const __m128 dz = _mm_sub_ps(Z, _mm_loadu_ps(L.z.data() + j));
    const __m128 d2 =
        _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
    const __m128 m = _mm_cmple_ps(d2, R2);
    sw = _mm_add_ps(sw, _mm_and_ps(m, _mm_loadu_ps(L.w.data() + j)));
    sr = _mm_add_ps(sr, _mm_and_ps(m, _mm_loadu_ps(L.wr.data() + j)));
    sg = _mm_add_ps(sg, _mm_and_ps(m, _mm_loadu_ps(L.wg.data() + j)));
    sb = _mm_add_ps(sb, _mm_and_ps(m, _mm_loadu_ps(L.wb.data() + j)));
    sn = _mm_add_ps(sn, _mm_and_ps(m, _mm_loadu_ps(L.c.data() + j)));
  }
  auto hsum = [](__m128 v) {
    alignas(16) float a[4];
    _mm_store_ps(a, v);
    return (a[0] + a[1]) + (a[2] + a[3]);
  };
  s.w = hsum(sw);
  s.r = hsum(sr);
  s.g = hsum(sg);
  s.b = hsum(sb);
  s.n = hsum(sn);
#else
  for (std::size_t j = 0; j < L.n; ++j) {
    const float dx = qx - L.x[j], dy = qy - L.y[j], dz = qz - L.z[j];
    if ((dx * dx + dy * dy) + dz * dz <= r2) {
      s.w += L.w[j];
      s.r += L.wr[j];
      s.g += L.wg[j];
      s.b += L.wb[j];
      s.n += L.c[j];
    }
  }
#endif
  return s;
}

}  // namespace

FusedColours fuse_colours(const Cloud& cloud, const FusionOptions& opt, FusionStats* stats) {
  const std::size_t n = cloud.size();
  FusedColours out;
  out.rgb.assign(n, Eigen::Vector3f::Zero());
  out.weight.assign(n, Cloud::kNoColour);
  out.count.assign(n, 0);
  FusionStats st;
  st.n_points = n;
  if (n == 0 || !(opt.radius_m > 0.0f)) {
    if (stats) *stats = st;
    return out;
  }
  const bool dynamic = opt.min_neighbors > 0 && opt.max_radius_m > opt.radius_m;
  // Squared radii rounded from double, as PCL's radius search does.
  const float r2 = static_cast<float>(static_cast<double>(opt.radius_m) * opt.radius_m);
  const float R2sq = static_cast<float>(static_cast<double>(opt.max_radius_m) * opt.max_radius_m);
  const int big_ring = dynamic ? static_cast<int>(std::ceil(opt.max_radius_m / opt.radius_m)) : 1;

  const detail::HashGrid grid(cloud.xyz, opt.radius_m, opt.threads);
  const Soa P = sorted_points(cloud, grid, opt.threads);
  const auto& order = grid.order();

  std::atomic<std::size_t> n_grown{0}, n_below{0}, n_out{0};
  std::atomic<std::uint64_t> n_sum{0};
  detail::parallel_chunks(grid.cells(), 256, opt.threads, [&](std::size_t cb, std::size_t ce, int) {
    std::vector<Run> runs, big_runs;
    detail::HashGrid::BlockCursor near(grid, 1);
    Soa L, B;
    std::vector<float> d2s;
    std::size_t grown = 0, below = 0, produced = 0;
    std::uint64_t sum_n = 0;
    for (std::size_t c = cb; c < ce; ++c) {
      near.block(c, runs);
      L.gather(P, runs);
      bool big_ready = false;
      for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) {
        const float qx = P.x[s], qy = P.y[s], qz = P.z[s], qc = P.c[s];
        if (!opt.colour_uncoloured && qc == 0.0f) continue;
        Sum sum = accumulate(L, qx, qy, qz, r2);
        if (dynamic && sum.n - qc < static_cast<float>(opt.min_neighbors)) {
          // Grow the radius to the K-th coloured neighbour's distance, up to R2.
          if (!big_ready) {
            grid.block(c, big_ring, big_runs);
            B.gather(P, big_runs);
            big_ready = true;
          }
          d2s.clear();
          for (const Run& rg : big_runs) {
            for (std::uint32_t j = rg.begin; j < rg.end; ++j) {
              if (j == s || P.c[j] == 0.0f) continue;
              const float dx = qx - P.x[j], dy = qy - P.y[j], dz = qz - P.z[j];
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
            sum = accumulate(B, qx, qy, qz, rho2);
          }
        }
        if (sum.n <= 0.0f) continue;
        const std::uint32_t i = order[s];
        out.rgb[i] = Eigen::Vector3f(sum.r, sum.g, sum.b) / sum.w;
        out.weight[i] = sum.w / sum.n;
        out.count[i] = static_cast<std::uint32_t>(std::lround(sum.n));
        ++produced;
        sum_n += out.count[i];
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

VoxelFusion fuse_voxels(const Cloud& cloud, float voxel_m, int threads) {
  VoxelFusion out;
  if (cloud.empty() || !(voxel_m > 0.0f)) return out;
  const detail::HashGrid grid(cloud.xyz, voxel_m, threads, /*with_table=*/false);
  const std::size_t nv = grid.cells();
  const auto& order = grid.order();
  Cloud& vc = out.cloud;
  vc.xyz.assign(nv, Eigen::Vector3f::Zero());
  vc.rgb.assign(nv, Rgb{});
  vc.weight.assign(nv, Cloud::kNoColour);
  if (cloud.has_intensity()) vc.intensity.assign(nv, 0.0f);
  out.rgb.assign(nv, Eigen::Vector3f::Zero());
  out.count.assign(nv, 0);
  const bool has = cloud.has_colour();
  const bool has_int = cloud.has_intensity();
  // Accumulated in the cloud's own order, so that every attribute is read front to back (a
  // sweep's neighbouring points fall in the same or nearby voxels, so the sums stay in cache);
  // gathering each voxel's points instead costs a cache miss per point and attribute.
  std::vector<std::uint32_t> cell_of(cloud.size(), detail::HashGrid::kNone);
  for (std::size_t c = 0; c < nv; ++c) {
    for (std::uint32_t s = grid.cell_begin(c); s < grid.cell_end(c); ++s) cell_of[order[s]] = static_cast<std::uint32_t>(c);
  }
  struct Sums {
    double x = 0, y = 0, z = 0, r = 0, g = 0, b = 0, w = 0, w_raw = 0, in = 0;
    std::uint32_t coloured = 0;
  };
  std::vector<Sums> sums(nv);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::uint32_t c = cell_of[i];
    if (c == detail::HashGrid::kNone) continue;  // not finite
    Sums& a = sums[c];
    const Eigen::Vector3f& p = cloud.xyz[i];
    a.x += p.x();
    a.y += p.y();
    a.z += p.z();
    if (has_int) a.in += cloud.intensity[i];
    if (has && cloud.weight[i] >= 0.0f) {
      const double w = std::max(cloud.weight[i], kMinWeight);
      a.r += w * cloud.rgb[i].r;
      a.g += w * cloud.rgb[i].g;
      a.b += w * cloud.rgb[i].b;
      a.w += w;
      a.w_raw += cloud.weight[i];
      ++a.coloured;
    }
  }
  detail::parallel_chunks(nv, 4096, threads, [&](std::size_t cb, std::size_t ce, int) {
    for (std::size_t c = cb; c < ce; ++c) {
      const Sums& a = sums[c];
      const std::uint32_t n = grid.cell_end(c) - grid.cell_begin(c);
      const double cnt = n;
      vc.xyz[c] = Eigen::Vector3f(static_cast<float>(a.x / cnt), static_cast<float>(a.y / cnt),
                                  static_cast<float>(a.z / cnt));
      if (has_int) vc.intensity[c] = static_cast<float>(a.in / cnt);
      out.count[c] = n;
      if (a.coloured > 0) {
        out.rgb[c] = Eigen::Vector3f(static_cast<float>(a.r / a.w), static_cast<float>(a.g / a.w),
                                     static_cast<float>(a.b / a.w));
        vc.rgb[c] = Rgb{to_byte(out.rgb[c][0]), to_byte(out.rgb[c][1]), to_byte(out.rgb[c][2])};
        vc.weight[c] = static_cast<float>(a.w_raw / a.coloured);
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

  const detail::HashGrid grid(cloud.xyz, opt.radius_m, opt.threads);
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
    detail::HashGrid::BlockCursor near(grid, 1);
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

// bench_fusion: the paper's colour fusion on a map of >= 1 million points.
//
//   bench_fusion [--points N] [--radius R] [--voxel V] [--threads T] [--repeat K]
//
// Builds a synthetic corridor map (walls, floor, ceiling; several captures with their own
// lighting gains; paper weights), fuses it with lasercam's sorted-grid fusion and with a
// baseline written on PCL's KdTreeFLANN::radiusSearch, each on 1 thread and on T threads,
// every one timed the same way (best of K runs, tree or grid build included), checks that
// the fused colours agree within float tolerance, and prints the time ratios at equal
// threads first (T against T, 1 against 1), then ours on T against PCL on 1. Then the voxel
// variant beside pcl::VoxelGrid (ours on 1 thread and on T; PCL's filter is single-threaded).
// Last, the memory-bandwidth bound: memcpy's rate on this machine in the same run (1 thread
// and T), and the bytes each variant moves per point, as the least any implementation must
// (read the input, write the output) and as our passes move them; time at memcpy's rate
// against the time measured.
// Exit status: 0 when the outputs agree, 1 when they do not (timings are never asserted).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <pcl/filters/voxel_grid.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include "lasercam/ws/fusion.hpp"

namespace {

using lasercam::ws::Cloud;
using lasercam::ws::Rgb;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// A corridor 2.5 m wide, 2.6 m high, long enough for n points at ~1.5 cm spacing, seen by
// captures every 3 m, each under its own lighting.
Cloud corridor(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  const float width = 2.5f, height = 2.6f;
  const float per_m = 2.0f * (width + height);
  const float length = static_cast<float>(n) / (per_m * 4400.0f);  // ~4400 points per m^2
  Cloud c;
  c.reserve(n);
  c.rgb.reserve(n);
  c.weight.reserve(n);
  c.capture.reserve(n);
  const int n_cap = std::max(1, static_cast<int>(length / 3.0f));
  std::vector<float> gain(static_cast<std::size_t>(n_cap));
  for (auto& g : gain) g = 0.7f + 0.6f * u01(rng);
  for (std::size_t i = 0; i < n; ++i) {
    const float x = length * u01(rng);
    const float s = per_m * u01(rng);
    Eigen::Vector3f p;
    if (s < width) p = {x, s - 0.5f * width, 0.0f};
    else if (s < width + height) p = {x, 0.5f * width, s - width};
    else if (s < 2 * width + height) p = {x, s - width - height - 0.5f * width, height};
    else p = {x, -0.5f * width, s - 2 * width - height};
    p += Eigen::Vector3f(noise(rng), noise(rng), noise(rng));
    const int k = std::min(n_cap - 1, static_cast<int>(x / 3.0f + 0.3f * (u01(rng) - 0.5f)));
    const float g = gain[static_cast<std::size_t>(std::max(0, k))];
    const float base = 100.0f + 50.0f * std::sin(2.0f * p.x()) * std::cos(3.0f * p.z());
    auto byte = [](float v) { return static_cast<std::uint8_t>(std::clamp(v, 0.0f, 255.0f)); };
    c.xyz.push_back(p);
    c.rgb.push_back(Rgb{byte(g * base + 20), byte(g * base), byte(g * base * 0.8f)});
    const float w = u01(rng);
    c.weight.push_back(w < 0.05f ? Cloud::kNoColour : w);
    c.capture.push_back(static_cast<std::uint16_t>(std::max(0, k)));
  }
  return c;
}

// The baseline: for each point, PCL's radius search, then the same weighted mean.
lasercam::ws::FusedColours pcl_fusion(const Cloud& c, float r, int threads, double* build_s) {
  const auto t0 = Clock::now();
  pcl::PointCloud<pcl::PointXYZ>::Ptr pc(new pcl::PointCloud<pcl::PointXYZ>);
  pc->resize(c.size());
  for (std::size_t i = 0; i < c.size(); ++i) (*pc)[i] = pcl::PointXYZ(c.xyz[i].x(), c.xyz[i].y(), c.xyz[i].z());
  pcl::KdTreeFLANN<pcl::PointXYZ> tree(false);  // unsorted results, as the fusion needs
  tree.setInputCloud(pc);
  *build_s = seconds_since(t0);
  lasercam::ws::FusedColours out;
  out.rgb.assign(c.size(), Eigen::Vector3f::Zero());
  out.weight.assign(c.size(), Cloud::kNoColour);
  out.count.assign(c.size(), 0);
  auto work = [&](std::size_t b, std::size_t e) {
    std::vector<int> idx;
    std::vector<float> d2;
    for (std::size_t i = b; i < e; ++i) {
      tree.radiusSearch((*pc)[i], r, idx, d2);
      float sw = 0, sr = 0, sg = 0, sb = 0;
      std::uint32_t n = 0;
      for (const int j : idx) {
        const float w0 = c.weight[static_cast<std::size_t>(j)];
        if (w0 < 0.0f) continue;
        const float w = std::max(w0, 1e-6f);
        const Rgb& col = c.rgb[static_cast<std::size_t>(j)];
        sw += w;
        sr += w * col.r;
        sg += w * col.g;
        sb += w * col.b;
        ++n;
      }
      if (n == 0) continue;
      out.rgb[i] = Eigen::Vector3f(sr, sg, sb) / sw;
      out.weight[i] = sw / static_cast<float>(n);
      out.count[i] = n;
    }
  };
  std::vector<std::thread> pool;
  const std::size_t chunk = (c.size() + threads - 1) / threads;
  for (int t = 0; t < threads; ++t) {
    const std::size_t b = t * chunk, e = std::min(c.size(), b + chunk);
    if (b < e) pool.emplace_back(work, b, e);
  }
  for (auto& th : pool) th.join();
  return out;
}

struct Agreement {
  std::size_t count_mismatch = 0;   // not explained by a tie
  std::size_t colour_mismatch = 0;  // not explained by a tie
  std::size_t ties = 0;             // points with a neighbour at exactly the radius
  double max_diff = 0.0;            // over points without a tie
};

// Paper: neighbours with distance <= r; FLANN keeps distance < r. They differ only where a
// coloured point lies at exactly d^2 == r^2 (in float), which a brute-force scan confirms.
bool has_tie(const Cloud& c, std::size_t i, float r2) {
  for (std::size_t j = 0; j < c.size(); ++j) {
    const float dx = c.xyz[i].x() - c.xyz[j].x(), dy = c.xyz[i].y() - c.xyz[j].y(),
                dz = c.xyz[i].z() - c.xyz[j].z();
    if ((dx * dx + dy * dy) + dz * dz == r2 && c.weight[j] >= 0.0f) return true;
  }
  return false;
}

Agreement compare(const Cloud& c, const lasercam::ws::FusedColours& a,
                  const lasercam::ws::FusedColours& b, float radius, float tol) {
  Agreement g;
  const float r2 = static_cast<float>(static_cast<double>(radius) * radius);
  for (std::size_t i = 0; i < a.rgb.size(); ++i) {
    const double d = (a.rgb[i] - b.rgb[i]).cwiseAbs().maxCoeff();
    const bool differs = a.count[i] != b.count[i] || d > tol;
    if (differs && has_tie(c, i, r2)) {
      ++g.ties;
      continue;
    }
    if (a.count[i] != b.count[i]) ++g.count_mismatch;
    g.max_diff = std::max(g.max_diff, d);
    if (d > tol) ++g.colour_mismatch;
  }
  return g;
}


// memcpy's rate over buffers far larger than the caches, on `threads` threads (each copies
// its own slice), best of `repeat`: bytes read + bytes written per second (a copy of B bytes
// moves 2 B), the unit the bytes-touched figures below use.
double memcpy_traffic_gbs(std::size_t bytes, int threads, int repeat) {
  std::unique_ptr<char[]> src(new char[bytes]), dst(new char[bytes]);
  std::memset(src.get(), 1, bytes);
  std::memset(dst.get(), 2, bytes);  // both touched: no page faults inside the timing
  double best = 1e30;
  for (int k = 0; k < repeat; ++k) {
    const auto t0 = Clock::now();
    std::vector<std::thread> pool;
    const std::size_t slice = (bytes + threads - 1) / threads;
    for (int t = 0; t < threads; ++t) {
      const std::size_t b = t * slice, e = std::min(bytes, b + slice);
      pool.emplace_back([&, b, e] { std::memcpy(dst.get() + b, src.get() + b, e - b); });
    }
    for (auto& th : pool) th.join();
    best = std::min(best, seconds_since(t0));
  }
  return 2.0 * static_cast<double>(bytes) / best / 1e9;
}

// Digits of the grid's radix sort (11 bits at most each) for cells of size `cell` over the
// cloud's box padded by one cell: as workstation/src/colour/cell_grid.hpp sorts.
int radix_passes(const Cloud& c, float cell) {
  Eigen::Vector3f lo = c.xyz[0], hi = c.xyz[0];
  for (const auto& p : c.xyz) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  double cells = 1.0;
  for (int k = 0; k < 3; ++k) cells *= std::floor(hi[k] / cell) - std::floor(lo[k] / cell) + 3.0;
  const int bits = static_cast<int>(std::ceil(std::log2(cells + 1.0)));
  return (bits + 10) / 11;
}

// Bytes per point our passes stream through memory (a model read off
// workstation/src/colour/fusion.cpp and cell_grid.hpp, counting each array once per pass
// that reads or writes it; the neighbourhood reads of the fusion hit the caches, and a
// random read or write is counted as its bytes, not its cache line).
// Fusion: grid = bounds (xyz 12) + keys (xyz 12, key+index 8) + per radix pass (count 8,
// read 8, write 8) + cells (read 8, order 4); sorted arrays (order 4, cloud xyz/weight/rgb
// 19, 7 floats 28); outputs filled (rgb 12, weight 4, count 4); fusion loop (7 floats 28,
// order 4, outputs 20).
double fusion_bytes(int passes) {
  return (12.0 + 20.0 + 24.0 * passes + 12.0) + 51.0 + 20.0 + 52.0;
}
// Voxels: bounds (xyz 12), keys (xyz 12, group and local key 4), count (4), placing (4,
// cloud 19, grouped point 24, local key 2), sums (grouped point 24, local key 2), per voxel
// (centroid 12, rgb 3, weight 4, colour 12, count 4).
double voxel_bytes(double voxels_per_point) {
  return 12.0 + 16.0 + 4.0 + 49.0 + 26.0 + 35.0 * voxels_per_point;
}

}  // namespace

int main(int argc, char** argv) {
  std::size_t n = 1200000;
  float radius = 0.05f, voxel = 0.05f;
  int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  int repeat = 3;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string a = argv[i];
    if (a == "--points") n = std::stoul(argv[i + 1]);
    else if (a == "--radius") radius = std::stof(argv[i + 1]);
    else if (a == "--voxel") voxel = std::stof(argv[i + 1]);
    else if (a == "--threads") threads = std::stoi(argv[i + 1]);
    else if (a == "--repeat") repeat = std::stoi(argv[i + 1]);
    else {
      std::fprintf(stderr, "usage: bench_fusion [--points N] [--radius R] [--voxel V] "
                           "[--threads T] [--repeat K]\n");
      return 2;
    }
  }
  const Cloud cloud = corridor(n, 1234);
  std::printf("map: %zu points, radius %.3f m, %d threads, best of %d\n", cloud.size(), radius,
              threads, repeat);

  // Every variant timed alike: best of `repeat` runs, from the input cloud to the output.
  auto best_of = [repeat](auto&& run) {
    double best = 1e30;
    for (int k = 0; k < repeat; ++k) {
      const auto t0 = Clock::now();
      run();
      best = std::min(best, seconds_since(t0));
    }
    return best;
  };
  lasercam::ws::FusionOptions opt;
  opt.radius_m = radius;
  lasercam::ws::FusedColours ours, ours1;
  lasercam::ws::FusionStats st;
  opt.threads = threads;
  const double t_ours = best_of([&] { ours = lasercam::ws::fuse_colours(cloud, opt, &st); });
  opt.threads = 1;
  const double t_ours1 = best_of([&] { ours1 = lasercam::ws::fuse_colours(cloud, opt, nullptr); });

  double build1 = 1e30, buildT = 1e30;
  lasercam::ws::FusedColours base1, baseT;
  const double t_pcl1 = best_of([&] {
    double b = 0;
    base1 = pcl_fusion(cloud, radius, 1, &b);
    build1 = std::min(build1, b);
  });
  const double t_pclT = best_of([&] {
    double b = 0;
    baseT = pcl_fusion(cloud, radius, threads, &b);
    buildT = std::min(buildT, b);
  });
  std::printf("lasercam sorted grid, %d threads: %.3f s; 1 thread: %.3f s (grid build included), "
              "mean %.1f neighbours\n", threads, t_ours, t_ours1, st.mean_neighbours);
  std::printf("PCL KdTreeFLANN::radiusSearch, %d threads: %.3f s; 1 thread: %.3f s "
              "(tree build included: best %.3f s / %.3f s)\n", threads, t_pclT, t_pcl1, buildT,
              build1);
  std::printf("ratio at equal threads: %.1fx faster than PCL on %d threads each, %.1fx on 1 "
              "thread each\n", t_pclT / t_ours, threads, t_pcl1 / t_ours1);
  std::printf("ratio ours on %d threads / PCL on 1 thread: %.1fx\n", threads, t_pcl1 / t_ours);

  const float tol = 0.01f;  // 0..255 colour units; sums taken in another order
  const Agreement g1 = compare(cloud, ours, base1, radius, tol);
  const Agreement gT = compare(cloud, ours, baseT, radius, tol);
  std::printf("agreement: neighbour counts differ at %zu points, colours differ by > %.2f at "
              "%zu points, max difference %.2e; %zu points with a neighbour at exactly r "
              "(paper <= r, FLANN < r) left out\n",
              g1.count_mismatch, tol, g1.colour_mismatch, g1.max_diff, g1.ties);
  // One thread or T: the same neighbours, sums in another order at most.
  const Agreement g11 = compare(cloud, ours1, base1, radius, tol);
  bool ok = g1.count_mismatch == 0 && g1.colour_mismatch == 0 && gT.colour_mismatch == 0 &&
            g11.count_mismatch == 0 && g11.colour_mismatch == 0;

  // Voxel variant beside pcl::VoxelGrid. PCL averages rgb without weights over all points,
  // so the comparison cloud has every point coloured with weight 1.
  Cloud flat = cloud;
  std::fill(flat.weight.begin(), flat.weight.end(), 1.0f);
  lasercam::ws::VoxelFusion vf, vf1;
  const double t_vox = best_of([&] { vf = lasercam::ws::fuse_voxels(flat, voxel, threads); });
  const double t_vox1 = best_of([&] { vf1 = lasercam::ws::fuse_voxels(flat, voxel, 1); });
  pcl::PointCloud<pcl::PointXYZRGB>::Ptr pc(new pcl::PointCloud<pcl::PointXYZRGB>);
  pc->resize(flat.size());
  for (std::size_t i = 0; i < flat.size(); ++i) {
    auto& q = (*pc)[i];
    q.x = flat.xyz[i].x();
    q.y = flat.xyz[i].y();
    q.z = flat.xyz[i].z();
    q.r = flat.rgb[i].r;
    q.g = flat.rgb[i].g;
    q.b = flat.rgb[i].b;
  }
  pcl::PointCloud<pcl::PointXYZRGB> pv;
  // PCL's input cloud is built outside the timing, as ours is given its cloud.
  const double t_pv = best_of([&] {
    pcl::VoxelGrid<pcl::PointXYZRGB> vg;
    vg.setInputCloud(pc);
    vg.setLeafSize(voxel, voxel, voxel);
    vg.filter(pv);
  });
  // Match voxels by the voxel of their centroid.
  const float inv = 1.0f / voxel;
  auto key = [inv](float x, float y, float z) {
    return std::make_tuple(static_cast<int>(std::floor(x * inv)), static_cast<int>(std::floor(y * inv)),
                           static_cast<int>(std::floor(z * inv)));
  };
  std::map<std::tuple<int, int, int>, std::size_t> ours_at;
  for (std::size_t v = 0; v < vf.cloud.size(); ++v) {
    ours_at[key(vf.cloud.xyz[v].x(), vf.cloud.xyz[v].y(), vf.cloud.xyz[v].z())] = v;
  }
  std::size_t matched = 0, pos_bad = 0, col_bad = 0;
  for (const auto& q : pv) {
    const auto it = ours_at.find(key(q.x, q.y, q.z));
    if (it == ours_at.end()) continue;
    ++matched;
    const std::size_t v = it->second;
    if ((vf.cloud.xyz[v] - Eigen::Vector3f(q.x, q.y, q.z)).norm() > 1e-4f) ++pos_bad;
    const Eigen::Vector3f pr(q.r, q.g, q.b);
    if ((vf.rgb[v] - pr).cwiseAbs().maxCoeff() > 1.0f) ++col_bad;  // PCL rounds to 8 bits
  }
  std::printf("voxels (V = %.3f m): lasercam %zu voxels in %.3f s on 1 thread, %.3f s on %d; "
              "pcl::VoxelGrid (1 thread) %zu in %.3f s (ratio at 1 thread %.1fx, ours on %d "
              "threads %.1fx); matched %zu, centroids differ at %zu, colours at %zu\n",
              voxel, vf.cloud.size(), t_vox1, t_vox, threads, pv.size(), t_pv, t_pv / t_vox1,
              threads, t_pv / t_vox, matched, pos_bad, col_bad);
  ok = ok && matched == pv.size() && matched == vf.cloud.size() && pos_bad == 0 && col_bad == 0 &&
       vf1.cloud.size() == vf.cloud.size();

  // The memory-bandwidth bound, measured in this run.
  const std::size_t copy_bytes = std::size_t{256} << 20;  // 256 MiB, 8x the last-level cache
  const double bw1 = memcpy_traffic_gbs(copy_bytes, 1, repeat);
  const double bwT = memcpy_traffic_gbs(copy_bytes, threads, repeat);
  std::printf("memcpy of 256 MiB (best of %d): %.2f GB/s read+written on 1 thread, %.2f GB/s "
              "on %d\n", repeat, bw1, bwT, threads);
  const int passes = radix_passes(cloud, radius);
  const double np = static_cast<double>(cloud.size());
  const double vpp = static_cast<double>(vf.cloud.size()) / np;
  struct Bound {
    const char* name;
    double least, ours, t1, tT;
  };
  const Bound bounds[] = {
      {"fusion", 19.0 + 20.0, fusion_bytes(passes), t_ours1, t_ours},
      {"voxels", 19.0 + 35.0 * vpp, voxel_bytes(vpp), t_vox1, t_vox},
  };
  for (const Bound& b : bounds) {
    std::printf("%s: bytes per point: least %.0f (input xyz+weight+rgb 19, output), our passes "
                "%.0f (fusion: %d radix passes); at memcpy's rate %.1f ms (least) / %.1f ms (ours) on 1 "
                "thread, measured %.1f ms = %.0fx / %.0fx the bound; on %d threads %.1f / %.1f ms, "
                "measured %.1f ms = %.0fx / %.0fx\n",
                b.name, b.least, b.ours, passes, 1e3 * b.least * np / (bw1 * 1e9),
                1e3 * b.ours * np / (bw1 * 1e9), 1e3 * b.t1, b.t1 / (b.least * np / (bw1 * 1e9)),
                b.t1 / (b.ours * np / (bw1 * 1e9)), threads, 1e3 * b.least * np / (bwT * 1e9),
                1e3 * b.ours * np / (bwT * 1e9), 1e3 * b.tT, b.tT / (b.least * np / (bwT * 1e9)),
                b.tT / (b.ours * np / (bwT * 1e9)));
  }
  std::printf("%s\n", ok ? "OK: outputs agree" : "FAIL: outputs disagree");
  return ok ? 0 : 1;
}

// Fusion against brute-force references; dynamic radius; voxels; gain compensation.
#include <cmath>
#include <limits>
#include <cstdio>
#include <map>
#include <random>
#include <tuple>

#include <gtest/gtest.h>

#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/fusion.hpp"

namespace lasercam::ws {
namespace {

// Points in clusters of different density, random colours and weights, some uncoloured.
Cloud random_cloud(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u01(0.0f, 1.0f);
  std::normal_distribution<float> g(0.0f, 1.0f);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const int cluster = static_cast<int>(i % 4);
    const float spread = 0.02f + 0.1f * static_cast<float>(cluster);
    c.xyz.emplace_back(cluster * 0.6f + spread * g(rng), -0.3f + spread * g(rng), spread * g(rng));
    c.rgb.push_back(Rgb{static_cast<std::uint8_t>(u01(rng) * 255), static_cast<std::uint8_t>(u01(rng) * 255),
                        static_cast<std::uint8_t>(u01(rng) * 255)});
    const float w = u01(rng);
    c.weight.push_back(w < 0.15f ? Cloud::kNoColour : (w < 0.2f ? 0.0f : w));
  }
  return c;
}

struct Ref {
  Eigen::Vector3f rgb = Eigen::Vector3f::Zero();
  int n = 0;
};

// Paper: I_p = sum I_i w_i / sum w_i over coloured i within rho(p); rho grows to the K-th
// coloured neighbour other than p, clamped to [r, R2].
Ref brute(const Cloud& c, std::size_t i, float r, int K, float R2) {
  std::vector<float> d2;
  for (std::size_t j = 0; j < c.size(); ++j) {
    if (j == i || c.weight[j] < 0.0f) continue;
    const Eigen::Vector3f d = c.xyz[i] - c.xyz[j];
    d2.push_back(d.x() * d.x() + d.y() * d.y() + d.z() * d.z());
  }
  float rho2 = r * r;
  if (K > 0) {
    std::sort(d2.begin(), d2.end());
    const float dk = d2.size() >= static_cast<std::size_t>(K) ? d2[K - 1] : R2 * R2;
    rho2 = std::clamp(dk, r * r, R2 * R2);
  }
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  double sw = 0.0;
  Ref out;
  for (std::size_t j = 0; j < c.size(); ++j) {
    if (c.weight[j] < 0.0f) continue;
    const Eigen::Vector3f d = c.xyz[i] - c.xyz[j];
    if (d.x() * d.x() + d.y() * d.y() + d.z() * d.z() > rho2) continue;
    const double w = std::max(c.weight[j], 1e-6f);
    s += w * Eigen::Vector3d(c.rgb[j].r, c.rgb[j].g, c.rgb[j].b);
    sw += w;
    ++out.n;
  }
  if (out.n > 0) out.rgb = (s / sw).cast<float>();
  return out;
}

// fuse_colours with a fixed radius against brute() at every point; returns the points with a
// fused colour.
std::size_t expect_fixed_radius_equals_brute_force(const Cloud& c, const FusionOptions& opt) {
  FusionStats st;
  const FusedColours f = fuse_colours(c, opt, &st);
  EXPECT_EQ(f.rgb.size(), c.size());
  std::size_t with = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Ref r = brute(c, i, opt.radius_m, 0, 0.0f);
    EXPECT_EQ(static_cast<int>(f.count[i]), r.n) << i;
    if (r.n == 0) {
      EXPECT_EQ(f.weight[i], Cloud::kNoColour) << i;
      continue;
    }
    ++with;
    EXPECT_GE(f.weight[i], 0.0f);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rgb[i][k], r.rgb[k], 2e-3f) << i;
  }
  EXPECT_EQ(st.n_coloured_out, with);
  return with;
}

TEST(Fusion, FixedRadiusEqualsBruteForce) {
  const Cloud c = random_cloud(3000, 11);
  FusionOptions opt;
  opt.radius_m = 0.05f;
  FusionStats st;
  const FusedColours f = fuse_colours(c, opt, &st);
  EXPECT_GT(expect_fixed_radius_equals_brute_force(c, opt), c.size() / 2);
  EXPECT_GT(st.mean_neighbours, 3.0);
  // Results do not depend on the number of threads.
  opt.threads = 1;
  const FusedColours f1 = fuse_colours(c, opt);
  for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(f1.rgb[i], f.rgb[i]);
  // The plain loop (processors without AVX2) finds the same neighbours.
  opt.simd = false;
  expect_fixed_radius_equals_brute_force(c, opt);
}

// A lattice of spacing r / 2 with r a power of two: every coordinate, distance and squared
// distance is exact, so points lie on cell boundaries (p / r an integer, on both sides of 0)
// and every point has neighbours at exactly r, which the paper's <= r includes.
TEST(Fusion, PointsOnCellBoundariesAndAtExactlyTheRadius) {
  const float r = 0.0625f;
  Cloud c;
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = -6; i < 6; ++i) {
    for (int j = -5; j < 5; ++j) {
      for (int k = -1; k < 2; ++k) {
        c.xyz.emplace_back(0.5f * r * static_cast<float>(i), 0.5f * r * static_cast<float>(j),
                           0.5f * r * static_cast<float>(k));
        c.rgb.push_back(Rgb{static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                            static_cast<std::uint8_t>(byte(rng))});
        c.weight.push_back((i + j + k) % 5 == 0 ? Cloud::kNoColour : 0.1f + 0.002f * static_cast<float>(byte(rng)));
      }
    }
  }
  FusionOptions opt;
  opt.radius_m = r;
  EXPECT_EQ(expect_fixed_radius_equals_brute_force(c, opt), c.size());
  // The lattice does test the tie: coloured pairs at exactly r, in float, exist.
  std::size_t ties = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    for (std::size_t j = 0; j < c.size(); ++j) {
      const Eigen::Vector3f d = c.xyz[i] - c.xyz[j];
      ties += (c.weight[j] >= 0.0f && d.x() * d.x() + d.y() * d.y() + d.z() * d.z() == r * r) ? 1 : 0;
    }
  }
  EXPECT_GT(ties, c.size());
  opt.simd = false;
  expect_fixed_radius_equals_brute_force(c, opt);
}

TEST(Fusion, EmptyCloudAndOnePoint) {
  FusionOptions opt;
  const FusedColours none = fuse_colours(Cloud{}, opt);
  EXPECT_TRUE(none.rgb.empty() && none.weight.empty() && none.count.empty());
  EXPECT_TRUE(fuse_voxels(Cloud{}, 0.05f).cloud.empty());

  Cloud one;
  one.xyz.emplace_back(1.0f, -2.0f, 3.0f);
  one.rgb.push_back(Rgb{10, 20, 30});
  one.weight.push_back(0.0f);  // at an image border: counts as 1e-6, keeps its colour
  const FusedColours f = fuse_colours(one, opt);
  ASSERT_EQ(f.count.size(), 1u);
  EXPECT_EQ(f.count[0], 1u);
  EXPECT_NEAR(f.rgb[0][0], 10.0f, 1e-4f);
  EXPECT_NEAR(f.rgb[0][2], 30.0f, 1e-4f);
  EXPECT_NEAR(f.weight[0], 1e-6f, 1e-9f);
  const VoxelFusion v = fuse_voxels(one, 0.05f);
  ASSERT_EQ(v.cloud.size(), 1u);
  EXPECT_EQ(v.cloud.xyz[0], one.xyz[0]);
  EXPECT_EQ(v.cloud.rgb[0], one.rgb[0]);
  EXPECT_EQ(v.count[0], 1u);

  one.weight[0] = Cloud::kNoColour;  // a lone uncoloured point has nothing to take
  const FusedColours u = fuse_colours(one, opt);
  EXPECT_EQ(u.count[0], 0u);
  EXPECT_EQ(u.weight[0], Cloud::kNoColour);
  EXPECT_EQ(fuse_voxels(one, 0.05f).cloud.weight[0], Cloud::kNoColour);
}

// NaN and infinite coordinates: such points get no colour, give none, and make no voxel; the
// others fuse as if they were not there.
TEST(Fusion, NonFinitePointsTakeNoPart) {
  const Cloud finite = random_cloud(2000, 31);
  Cloud c;
  std::vector<int> at;  // index in `finite`, or -1
  const float inf = std::numeric_limits<float>::infinity(), nan = std::numeric_limits<float>::quiet_NaN();
  const Eigen::Vector3f bad[] = {{nan, 0, 0}, {0, inf, 0}, {0, 0, -inf}, {nan, nan, nan}, {inf, inf, inf}};
  for (std::size_t i = 0; i < finite.size(); ++i) {
    if (i % 97 == 0) {
      c.xyz.push_back(bad[(i / 97) % 5]);
      c.rgb.push_back(Rgb{255, 0, 0});
      c.weight.push_back(1.0f);
      at.push_back(-1);
    }
    c.xyz.push_back(finite.xyz[i]);
    c.rgb.push_back(finite.rgb[i]);
    c.weight.push_back(finite.weight[i]);
    at.push_back(static_cast<int>(i));
  }
  FusionOptions opt;
  opt.radius_m = 0.05f;
  const FusedColours ref = fuse_colours(finite, opt);
  for (const bool simd : {true, false}) {
    opt.simd = simd;
    const FusedColours f = fuse_colours(c, opt);
    for (std::size_t i = 0; i < c.size(); ++i) {
      if (at[i] < 0) {
        EXPECT_EQ(f.count[i], 0u) << i;
        EXPECT_EQ(f.weight[i], Cloud::kNoColour) << i;
        continue;
      }
      const auto j = static_cast<std::size_t>(at[i]);
      ASSERT_EQ(f.count[i], ref.count[j]) << i;
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rgb[i][k], ref.rgb[j][k], 1e-3f) << i;
    }
  }
  // Voxels: a small box (summed in dense arrays), then one far point more in both clouds (a
  // box of ~10^13 voxels: each group sorted by key instead).
  Cloud finite_far = finite;
  for (int far = 0; far < 2; ++far) {
    const VoxelFusion vr = fuse_voxels(finite_far, 0.07f), v = fuse_voxels(c, 0.07f);
    ASSERT_EQ(v.cloud.size(), vr.cloud.size()) << far;
    for (std::size_t k = 0; k < v.cloud.size(); ++k) {
      EXPECT_EQ(v.count[k], vr.count[k]);
      EXPECT_EQ(v.cloud.xyz[k], vr.cloud.xyz[k]);
      EXPECT_EQ(v.rgb[k], vr.rgb[k]);
    }
    for (Cloud* cl : {&finite_far, &c}) {
      cl->xyz.emplace_back(5000.0f, -3000.0f, 100.0f);
      cl->rgb.push_back(Rgb{1, 2, 3});
      cl->weight.push_back(0.5f);
    }
  }
}

TEST(Fusion, UncolouredPointsStayUncolouredWhenAsked) {
  const Cloud c = random_cloud(800, 5);
  FusionOptions opt;
  opt.radius_m = 0.08f;
  opt.colour_uncoloured = false;
  const FusedColours f = fuse_colours(c, opt);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.weight[i] < 0.0f) EXPECT_EQ(f.weight[i], Cloud::kNoColour);
    else EXPECT_GE(f.weight[i], 0.0f);
  }
}

TEST(Fusion, DynamicRadiusEqualsBruteForce) {
  const Cloud c = random_cloud(2500, 23);
  FusionOptions opt;
  opt.radius_m = 0.02f;
  opt.min_neighbors = 12;
  opt.max_radius_m = 0.09f;
  FusionStats st;
  const FusedColours f = fuse_colours(c, opt, &st);
  for (std::size_t i = 0; i < c.size(); ++i) {
    const Ref r = brute(c, i, opt.radius_m, opt.min_neighbors, opt.max_radius_m);
    ASSERT_EQ(static_cast<int>(f.count[i]), r.n) << i;
    if (r.n == 0) continue;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(f.rgb[i][k], r.rgb[k], 2e-3f) << i;
  }
  // The dense cluster needs no growth, the sparse ones do, and some stay short even at R2.
  EXPECT_GT(st.n_grown, c.size() / 4);
  EXPECT_LT(st.n_grown, c.size());
  EXPECT_GT(st.n_below_k, 0u);
  std::printf("dynamic radius: %zu of %zu grew, %zu short of K at R2\n", st.n_grown, c.size(),
              st.n_below_k);
}

TEST(Fusion, FusedCloudIsANewCloudWithRoundedColours) {
  const Cloud c = random_cloud(500, 3);
  FusionOptions opt;
  opt.radius_m = 0.1f;
  const FusedColours f = fuse_colours(c, opt);
  const Cloud out = fuse(c, opt);
  ASSERT_EQ(out.size(), c.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    EXPECT_EQ(out.xyz[i], c.xyz[i]);
    if (f.weight[i] < 0.0f) continue;
    EXPECT_EQ(out.rgb[i].r, static_cast<int>(std::lround(f.rgb[i][0])));
  }
}

// fuse_voxels against a std::map of voxel sums.
void expect_voxels_equal_brute_force(const Cloud& c, float V) {
  const VoxelFusion vf = fuse_voxels(c, V);
  struct Acc {
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
    Eigen::Vector3d rgb = Eigen::Vector3d::Zero();
    double sw = 0, si = 0;
    int n = 0, nc = 0;
  };
  std::map<std::tuple<int, int, int>, Acc> ref;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto key = std::make_tuple(static_cast<int>(std::floor(c.xyz[i].x() * (1.0f / V))),
                                     static_cast<int>(std::floor(c.xyz[i].y() * (1.0f / V))),
                                     static_cast<int>(std::floor(c.xyz[i].z() * (1.0f / V))));
    Acc& a = ref[key];
    a.xyz += c.xyz[i].cast<double>();
    a.si += c.intensity[i];
    ++a.n;
    if (c.weight[i] >= 0.0f) {
      const double w = std::max(c.weight[i], 1e-6f);
      a.rgb += w * Eigen::Vector3d(c.rgb[i].r, c.rgb[i].g, c.rgb[i].b);
      a.sw += w;
      ++a.nc;
    }
  }
  ASSERT_EQ(vf.cloud.size(), ref.size());
  std::size_t matched = 0;
  for (std::size_t v = 0; v < vf.cloud.size(); ++v) {
    const Eigen::Vector3f p = vf.cloud.xyz[v];
    // The voxel of the centroid is the voxel itself.
    const auto key = std::make_tuple(static_cast<int>(std::floor(p.x() * (1.0f / V))),
                                     static_cast<int>(std::floor(p.y() * (1.0f / V))),
                                     static_cast<int>(std::floor(p.z() * (1.0f / V))));
    auto it = ref.find(key);
    ASSERT_NE(it, ref.end());
    const Acc& a = it->second;
    EXPECT_EQ(static_cast<int>(vf.count[v]), a.n);
    // The centroid is a float: far from the origin its rounding (half an ulp) is the bound.
    EXPECT_LT((p.cast<double>() - a.xyz / a.n).norm(), std::max(1e-5, 1.2e-7 * p.norm()));
    EXPECT_NEAR(vf.cloud.intensity[v], a.si / a.n, 1e-5);
    if (a.nc == 0) {
      EXPECT_EQ(vf.cloud.weight[v], Cloud::kNoColour);
    } else {
      EXPECT_LT((vf.rgb[v].cast<double>() - a.rgb / a.sw).norm(), 1e-3);
    }
    ++matched;
  }
  EXPECT_EQ(matched, ref.size());
}

Cloud cloud_with_intensity(std::size_t n, unsigned seed) {
  Cloud c = random_cloud(n, seed);
  c.intensity.assign(c.size(), 0.0f);
  for (std::size_t i = 0; i < c.size(); ++i) c.intensity[i] = static_cast<float>(i % 4);
  return c;
}

TEST(Fusion, VoxelVariantEqualsBruteForce) { expect_voxels_equal_brute_force(cloud_with_intensity(4000, 19), 0.07f); }

// A box of between 2^24 and 2^28 voxels: the voxel variant uses more than 256 groups, each
// still summed in a dense array.
TEST(Fusion, VoxelVariantInABoxOfTensOfMillionsOfVoxels) {
  const Cloud c = cloud_with_intensity(4000, 29);
  const float V = 0.005f;
  Eigen::Vector3f lo = c.xyz[0], hi = c.xyz[0];
  for (const auto& p : c.xyz) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f ext = (hi - lo) / V;
  const double cells = (ext.x() + 3.0) * (ext.y() + 3.0) * (ext.z() + 3.0);
  ASSERT_GT(cells, 16777216.0);
  ASSERT_LT(cells, 268435456.0);
  expect_voxels_equal_brute_force(c, V);
}

// A cloud spread over kilometres: more voxels in its box than a 32-bit key holds, so the
// grid sorts (key, index) pairs instead of packing both into one word.
TEST(Fusion, VoxelVariantOverAWideExtent) {
  Cloud c = cloud_with_intensity(4000, 23);
  for (std::size_t i = 0; i < c.size(); i += 7) {
    const float k = static_cast<float>(i % 5) - 2.0f;
    c.xyz[i] += Eigen::Vector3f(1500.0f * k, -900.0f * k, 40.0f * k);
  }
  const float V = 0.07f;
  const double cells = (6000.0 / V) * (3600.0 / V) * (160.0 / V);
  ASSERT_GT(cells, 4.3e9) << "the extent must need a key wider than 32 bits";
  expect_voxels_equal_brute_force(c, V);
}

// Three captures of one textured wall, overlapping in strips, each under its own lighting.
struct GainScene {
  Cloud cloud;
  std::vector<Eigen::Vector3f> albedo;  // per point
};

GainScene gain_scene(const std::vector<Eigen::Vector3f>& light, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, 2.0f);
  GainScene s;
  const int n_cap = static_cast<int>(light.size());
  for (int k = 0; k < n_cap; ++k) {
    // Capture k sees y in [k - 0.1, k + 1.1] m: 20 cm shared with each neighbour.
    for (float y = k - 0.1f; y <= k + 1.1f; y += 0.01f) {
      for (float z = 0.0f; z <= 1.0f; z += 0.01f) {
        const float jy = y + 0.003f * noise(rng);
        const Eigen::Vector3f a(120 + 60 * std::sin(3 * jy) * std::cos(2 * z),
                                110 + 40 * std::cos(5 * z), 90 + 30 * std::sin(2 * jy + z));
        s.albedo.push_back(a);
        s.cloud.xyz.emplace_back(4.0f, jy, z);
        Eigen::Vector3f obs = light[static_cast<std::size_t>(k)].cwiseProduct(a);
        for (int ch = 0; ch < 3; ++ch) obs[ch] = std::clamp(obs[ch] + noise(rng), 0.0f, 255.0f);
        s.cloud.rgb.push_back(Rgb{static_cast<std::uint8_t>(std::lround(obs[0])),
                                  static_cast<std::uint8_t>(std::lround(obs[1])),
                                  static_cast<std::uint8_t>(std::lround(obs[2]))});
        s.cloud.weight.push_back(0.5f);
        s.cloud.capture.push_back(static_cast<std::uint16_t>(k));
      }
    }
  }
  return s;
}

double mean_error(const Cloud& c, const std::vector<Eigen::Vector3f>& truth, float scale) {
  double e = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.weight[i] < 0.0f) continue;
    e += (Eigen::Vector3f(c.rgb[i].r, c.rgb[i].g, c.rgb[i].b) - scale * truth[i]).norm();
    ++n;
  }
  return e / static_cast<double>(n);
}

TEST(Fusion, GainCompensationRecoversKnownGains) {
  const std::vector<Eigen::Vector3f> light = {
      {1.0f, 1.0f, 1.0f}, {0.7f, 0.75f, 0.8f}, {1.25f, 1.2f, 1.1f}, {0.9f, 0.85f, 1.0f}};
  const GainScene s = gain_scene(light, 42);
  GainOptions go;
  go.radius_m = 0.03f;
  const CaptureGains g = estimate_gains(s.cloud, go);
  ASSERT_EQ(g.gain.size(), light.size());
  EXPECT_EQ(g.n_pairs, 3u);
  // Gains are known up to one common scale (the prior keeps it near 1): g_k * L_k is the same
  // for every capture.
  for (int ch = 0; ch < 3; ++ch) {
    const float ref = g.gain[0][ch] * light[0][ch];
    for (std::size_t k = 1; k < light.size(); ++k) {
      EXPECT_NEAR(g.gain[k][ch] * light[k][ch] / ref, 1.0f, 0.02f) << "capture " << k << " ch " << ch;
    }
  }
  // The common scale: the gains' geometric mean is 1 (the captures overlap equally).
  for (int ch = 0; ch < 3; ++ch) {
    double log_sum = 0.0;
    for (const auto& gk : g.gain) log_sum += std::log(gk[ch]);
    EXPECT_NEAR(std::exp(log_sum / static_cast<double>(g.gain.size())), 1.0, 0.03);
  }
  // Corrected colours are nearer the albedo (at the common scale), before and after fusion.
  const Cloud corrected = apply_gains(s.cloud, g);
  const float scale = g.gain[0][1] * light[0][1];
  const double before = mean_error(s.cloud, s.albedo, scale);
  const double after = mean_error(corrected, s.albedo, scale);
  FusionOptions fo;
  fo.radius_m = 0.03f;
  const double fused_only = mean_error(fuse(s.cloud, fo), s.albedo, scale);
  const double fused_after = mean_error(fuse(corrected, fo), s.albedo, scale);
  std::printf("mean colour error: raw %.2f, fused %.2f, gain-compensated %.2f, +fused %.2f\n",
              before, fused_only, after, fused_after);
  EXPECT_LT(after, 0.25 * before);
  EXPECT_LT(fused_after, fused_only);
}

}  // namespace
}  // namespace lasercam::ws

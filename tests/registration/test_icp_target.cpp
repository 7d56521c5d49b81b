// IcpTarget's nearest neighbours against brute force, and the thinning set against std::set:
// the pruned cell visits and the growing table must give what the plain definitions give.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <random>
#include <set>
#include <vector>

#include "lasercam/ws/registration.hpp"
#include "registration/voxel_key.hpp"

namespace {

using namespace lasercam;

// Points on three planes of a box corner and a cloud scattered around them, 2 cm apart on
// average on the planes: the cells hold a few points to a few dozen, as on real sweeps.
ws::Cloud corner_cloud(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 3.0f), n(-0.01f, 0.01f);
  ws::Cloud c;
  for (int i = 0; i < 12000; ++i) {
    c.xyz.emplace_back(u(rng), u(rng), n(rng));
    c.xyz.emplace_back(u(rng), n(rng), u(rng));
    c.xyz.emplace_back(n(rng), u(rng), u(rng));
  }
  std::uniform_real_distribution<float> far(-1.0f, 4.0f);
  for (int i = 0; i < 3000; ++i) c.xyz.emplace_back(far(rng), far(rng), far(rng));
  return c;
}

TEST(IcpTarget, NearestIsTheBruteForceNearestWithinTheGate) {
  const ws::Cloud cloud = corner_cloud(5);
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> q(-0.5f, 3.5f);
  for (const double cell : {0.1, 0.3, 1.0}) {
    const ws::IcpTarget target(cloud, {}, cell, 0.0);  // every point, no thinning
    ASSERT_EQ(target.size(), cloud.size());
    int found = 0, missed = 0;
    for (int k = 0; k < 3000; ++k) {
      const Eigen::Vector3f p(q(rng), q(rng), q(rng));
      // Gates below, at and above the cell (the query clamps to the cell).
      for (const float gate : {0.02f, 0.05f, static_cast<float>(cell) * 0.6f, static_cast<float>(cell),
                               static_cast<float>(cell) * 1.5f}) {
        const float limit = std::min(gate, static_cast<float>(cell));
        float best = limit * limit;
        bool any = false;
        for (const auto& x : cloud.xyz) {
          const float d2 = (x - p).squaredNorm();
          if (d2 < best) {
            best = d2;
            any = true;
          }
        }
        float d2 = -1.0f;
        const int j = target.nearest(p, gate, &d2);
        if (!any) {
          ASSERT_EQ(j, -1) << "cell " << cell << " gate " << gate;
          ++missed;
          continue;
        }
        ASSERT_GE(j, 0) << "cell " << cell << " gate " << gate << " brute force found " << best;
        ASSERT_EQ((target.point(j) - p).squaredNorm(), best) << "cell " << cell << " gate " << gate;
        ASSERT_EQ(d2, best);
        ++found;
      }
    }
    // Both outcomes were exercised.
    EXPECT_GT(found, 1000) << "cell " << cell;
    EXPECT_GT(missed, 1000) << "cell " << cell;
  }
}

TEST(VoxelSet, InsertAgreesWithAnOrderedSetAcrossGrowth) {
  std::mt19937_64 rng(3);
  // Small key range: many repeats, consecutive repeats (the remembered last key) and
  // repeats after the table has doubled several times.
  std::uniform_int_distribution<std::uint64_t> key(0, 40000);
  ws::detail::VoxelSet set(16);
  std::set<std::uint64_t> oracle;
  std::uint64_t prev = 0;
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t k = (i % 7 == 0) ? prev : key(rng);
    prev = k;
    ASSERT_EQ(set.insert(k), oracle.insert(k).second) << "insert " << i << " key " << k;
  }
  EXPECT_GT(oracle.size(), 30000u);
}

TEST(VoxelIds, IdsAreDenseInFirstAppearanceOrderAcrossGrowth) {
  std::mt19937_64 rng(4);
  std::uniform_int_distribution<std::uint64_t> key(0, 40000);
  ws::detail::VoxelIds ids(16);
  std::map<std::uint64_t, std::uint32_t> oracle;
  std::uint64_t prev = 0;
  for (int i = 0; i < 200000; ++i) {
    const std::uint64_t k = (i % 7 == 0) ? prev : key(rng);
    prev = k;
    const auto [it, fresh] = oracle.try_emplace(k, static_cast<std::uint32_t>(oracle.size()));
    ASSERT_EQ(ids.id(k), it->second)
        << "key " << k << (fresh ? " (new)" : " (seen)") << " at " << i;
  }
  EXPECT_EQ(ids.size(), oracle.size());
  EXPECT_GT(oracle.size(), 30000u);
}

// Thinning keeps each voxel's centroid and mean normal, and leaves out a voxel whose normals
// cancel.
TEST(IcpTarget, ThinsToEachVoxelsCentroidAndMeanNormal) {
  ws::Cloud c;
  std::vector<Eigen::Vector3f> n;
  // Voxel [0, 0.1)^3: three points on z = 0.05 +- 0.02 with normals tilted either way.
  c.xyz = {{0.02f, 0.02f, 0.03f},
           {0.05f, 0.08f, 0.07f},
           {0.08f, 0.05f, 0.05f},
           // Voxel [0.1, 0.2) x [0, 0.1)^2: normals +z and -z (an edge): left out.
           {0.15f, 0.05f, 0.05f},
           {0.16f, 0.05f, 0.05f},
           // A point without a normal, in the first voxel: not used.
           {0.09f, 0.09f, 0.09f}};
  const float s = std::sqrt(0.5f);
  n = {{s, 0, s}, {-s, 0, s}, {0, 0, 1}, {0, 0, 1}, {0, 0, -1}, {0, 0, 0}};
  const ws::IcpTarget t(c, n, 0.3, 0.1);
  ASSERT_EQ(t.size(), 1u);
  EXPECT_NEAR(t.point(0).x(), 0.05f, 1e-6f);
  EXPECT_NEAR(t.point(0).y(), 0.05f, 1e-6f);
  EXPECT_NEAR(t.point(0).z(), 0.05f, 1e-6f);
  EXPECT_NEAR(t.normal(0).z(), 1.0f, 1e-6f);
  EXPECT_NEAR(t.normal(0).norm(), 1.0f, 1e-6f);
}

}  // namespace

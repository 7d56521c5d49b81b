#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/world.hpp"

using namespace lasercam::sim;

namespace {
Scene box_room() {
  Scene s;
  s.poses.push_back({});
  auto add = [&](Object::Kind k, Material m) {
    Object o;
    o.kind = k;
    o.material = m;
    s.objects.push_back(o);
    return static_cast<int>(s.objects.size()) - 1;
  };
  const int wall = add(Object::Kind::Plane, Material::Ordinary);
  s.objects[0].texture.colour = Colour(0.2, 0.4, 0.6);
  add_rect(s, wall, {5, 0, 0}, {-1, 0, 0}, {0, 1, 0}, 4, 2);  // x = 5, y in [-2, 2], z in [-1, 1]
  const int box = add(Object::Kind::Box, Material::Ordinary);
  add_box(s, box, {2, 0, 0}, {1, 1, 1}, 0.0);  // x in [1.5, 2.5]
  const int refl = add(Object::Kind::Reflector, Material::Retro);
  add_disc(s, refl, {4.9, 1.5, 0.5}, {-1, 0, 0}, 0.2);
  return s;
}
}  // namespace

TEST(RayCaster, ClosestHitDistanceNormalMaterial) {
  const Scene s = box_room();
  const RayCaster rc(s);
  auto h = rc.cast({0, 0, 0}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 1.5, 1e-12);  // the box's near face
  EXPECT_EQ(h->object, 1);
  EXPECT_NEAR(h->normal.x(), -1.0, 1e-12);
  // Past the box, along y = 1: the wall at x = 5, at 45 degrees in the xz plane.
  h = rc.cast({0, 1, 0}, {1, 0, 0.1});
  ASSERT_TRUE(h);
  EXPECT_EQ(h->object, 0);
  EXPECT_NEAR(h->distance, 5.0 * std::sqrt(1.01), 1e-9);
  EXPECT_NEAR(h->colour.y(), 0.4, 1e-12);
  // The reflector disc: inside its radius retro, just outside the wall.
  h = rc.cast({0, 1.5, 0.5}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_EQ(h->material, Material::Retro);
  EXPECT_NEAR(h->distance, 4.9, 1e-12);
  h = rc.cast({0, 1.5 + 0.21, 0.5}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_EQ(h->material, Material::Ordinary);
  EXPECT_NEAR(h->distance, 5.0, 1e-12);
  // Misses: away from everything, or beyond max_distance.
  EXPECT_FALSE(rc.cast({0, 0, 0}, {-1, 0, 0}));
  EXPECT_FALSE(rc.cast({0, 0, 0}, {1, 0, 0}, 1.0));
  // From inside the box, the far face (back faces are hit too; the normal faces the ray).
  h = rc.cast({2, 0, 0}, {1, 0, 0});
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->distance, 0.5, 1e-12);
  EXPECT_NEAR(h->normal.x(), -1.0, 1e-12);
}

TEST(RayCaster, MatchesBruteForceOnRandomRays) {
  const Scene s = box_room();
  const RayCaster rc(s);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(u(rng) * 0.5, u(rng), u(rng) * 0.5);
    const Eigen::Vector3d d = Eigen::Vector3d(1.0, u(rng), u(rng)).normalized();
    double best = 1e9;
    for (const auto& p : s.primitives) {
      const double den = p.normal.dot(d);
      if (std::abs(den) < 1e-12) continue;
      const double t = p.normal.dot(p.centre - o) / den;
      if (t <= 1e-6 || t >= best) continue;
      const Eigen::Vector3d q = o + t * d - p.centre;
      const double a = q.dot(p.u), b = q.dot(p.v);
      const bool in = p.shape == Primitive::Shape::Rect
                          ? std::abs(a) <= p.half_u && std::abs(b) <= p.half_v
                          : a * a + b * b <= p.half_u * p.half_u;
      if (in) best = t;
    }
    const auto h = rc.cast(o, d);
    if (best >= 1e9) {
      EXPECT_FALSE(h);
    } else {
      ASSERT_TRUE(h);
      EXPECT_NEAR(h->distance, best, 1e-9);
    }
  }
}

TEST(RayCaster, TruthHelpers) {
  const Scene s = box_room();
  const RayCaster rc(s);
  EXPECT_NEAR(rc.distance_to_surface({4.0, 0, 0}), 1.0, 1e-12);
  EXPECT_NEAR(rc.distance_to_surface({2.0, 0, 0.9}), 0.4, 1e-12);  // above the box top
  EXPECT_EQ(rc.object_at({5.0, -1.0, 0.2}, 1e-6), std::optional<int>(0));
  EXPECT_EQ(rc.object_at({2.5, 0.1, 0.1}, 1e-6), std::optional<int>(1));
  EXPECT_FALSE(rc.object_at({3.5, 0, 0}, 0.1));
  EXPECT_EQ(rc.object_at({4.9, 1.5, 0.5}, 1e-6), std::optional<int>(2));
  auto c = rc.colour_at({5.0, 0.3, 0.3}, 1e-3);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->z(), 0.6, 1e-12);
}

TEST(World, BeamNoiseFootprintAndReflectivity) {
  Scene s = box_room();
  s.laser.range_noise_m = 0.0;
  World w(s);
  std::mt19937_64 rng(1);
  const lasercam::Isometry I = lasercam::Isometry::Identity();
  auto b = w.cast_beam_from(I, 0.0, 16.0, rng);
  EXPECT_EQ(b.kind, BeamSample::Kind::Valid);
  EXPECT_NEAR(b.range_m, 1.5, 1e-9);
  EXPECT_FALSE(b.mixed);
  EXPECT_EQ(b.reflect, 0.0);
  // Straddling the box's edge (y = 0.5 at x = 1.5): a blend of 1.5 and 5.
  const double edge = std::atan2(0.5, 1.5);
  b = w.cast_beam_from(I, edge, 16.0, rng);
  EXPECT_TRUE(b.mixed);
  EXPECT_GT(b.range_m, 1.6);
  EXPECT_LT(b.range_m, 4.9);
  // The reflector: retro strength in (0, 1].
  const lasercam::Isometry T = lasercam::make_transform_rpy(0, 0, 0, {0, 1.5, 0.5});
  b = w.cast_beam_from(T, 0.0, 16.0, rng);
  EXPECT_GT(b.reflect, 0.0);
  EXPECT_LE(b.reflect, 1.0);
  // Beyond the measuring range.
  b = w.cast_beam_from(T, 0.0, 4.0, rng);
  EXPECT_EQ(b.kind, BeamSample::Kind::TooFar);
  // Nothing there.
  b = w.cast_beam_from(I, 3.0, 16.0, rng);
  EXPECT_EQ(b.kind, BeamSample::Kind::NoReturn);
  // Range noise has the configured sigma.
  s.laser.range_noise_m = 0.02;
  s.laser.mixed_pixels = false;
  World wn(s);
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 4000; ++i) {
    const double e = wn.cast_beam_from(I, 0.0, 16.0, rng).range_m - 1.5;
    sum += e;
    sum2 += e * e;
  }
  EXPECT_NEAR(sum / 4000, 0.0, 0.002);
  EXPECT_NEAR(std::sqrt(sum2 / 4000), 0.02, 0.002);
}

TEST(CameraRenderer, RaysInvertTheDistortedProjection) {
  Scene s = box_room();
  s.camera.width = 64;
  s.camera.height = 48;
  s.camera.fx = 50;
  s.camera.fy = 51;
  s.camera.cx = 31.5;
  s.camera.cy = 24.2;
  s.camera.distortion = {-0.2, 0.05, 0.001, -0.002, 0.01};
  const RayCaster rc(s);
  const CameraRenderer r(s, rc);
  for (double u : {0.0, 10.5, 31.5, 63.0}) {
    for (double v : {0.0, 24.0, 47.0}) {
      const Eigen::Vector3d ray = r.pixel_ray(u, v);
      const Eigen::Vector2d back = r.project(ray * 3.0);
      EXPECT_NEAR(back.x(), u, 1e-6);
      EXPECT_NEAR(back.y(), v, 1e-6);
    }
  }
  // A plain wall fills the image with its colour, darker towards the corners (vignetting).
  s.camera.distortion = {};
  s.camera.noise_sigma = 0;
  s.camera.vignetting = 0.3;
  const CameraRenderer r2(s, rc);
  // Camera at the origin looking along +x (camera z = world x, camera x = -world y).
  lasercam::Isometry T = lasercam::Isometry::Identity();
  T.linear() << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  T.translation() = Eigen::Vector3d(0, 1.0, 0.0);  // beside the box: the wall at x = 5
  const RgbImage img = r2.render(T, SweepLight{}, 1);
  ASSERT_EQ(img.rgb.size(), 64u * 48u * 3u);
  const auto px = [&](int x, int y, int k) { return img.rgb[static_cast<std::size_t>((y * 64 + x) * 3 + k)]; };
  EXPECT_GT(px(32, 24, 2), px(32, 24, 0));  // blue-ish wall
  EXPECT_GE(px(32, 24, 2), px(63, 0, 2));
  // Threads split rows without changing a pixel; step 2 repeats each traced pixel.
  const CameraRenderer r3(s, rc, 1, 3);
  EXPECT_EQ(r2.trace(T), r3.trace(T));
  EXPECT_EQ(r2.trace(T, 2), r3.trace(T, 2));
  const auto coarse = r3.trace(T, 2);
  const auto fine = r3.trace(T);
  EXPECT_EQ(coarse[(5 * 64 + 7) * 3], coarse[(4 * 64 + 6) * 3]);
  EXPECT_EQ(coarse[(4 * 64 + 6) * 3], fine[(4 * 64 + 6) * 3]);
}

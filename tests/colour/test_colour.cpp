// Colouring: sampling, weights, projection, occlusion, homography mapping.
#include <cstdio>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "lasercam/ws/colour.hpp"
#include "scene.hpp"

namespace lasercam::ws {
namespace {

bool close_to(Rgb a, Rgb b, int tol) {
  return std::abs(a.r - b.r) <= tol && std::abs(a.g - b.g) <= tol && std::abs(a.b - b.b) <= tol;
}

TEST(Colour, BilinearSamplingIsExactOnALinearImage) {
  RgbImage img(7, 5);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 7; ++x) {
      img.set(x, y, Rgb{static_cast<std::uint8_t>(10 * x + 3 * y), static_cast<std::uint8_t>(20 * y),
                        static_cast<std::uint8_t>(200 - 5 * x)});
    }
  }
  for (const auto& [u, v] : std::vector<std::pair<double, double>>{
           {0.0, 0.0}, {1.25, 2.5}, {5.9, 3.1}, {3.5, 0.75}, {6.0, 4.0}}) {
    const Eigen::Vector3f c = sample_bilinear(img.view(), u, v);
    EXPECT_NEAR(c[0], 10 * u + 3 * v, 1e-4) << u << "," << v;
    EXPECT_NEAR(c[1], 20 * v, 1e-4);
    EXPECT_NEAR(c[2], 200 - 5 * u, 1e-4);
  }
  // Beyond the last pixel centre it clamps (the half pixel at the border).
  const Eigen::Vector3f edge = sample_bilinear(img.view(), 6.4, -0.4);
  EXPECT_NEAR(edge[0], 60.0f, 1e-4);
  EXPECT_NEAR(edge[1], 0.0f, 1e-4);
  // Between four different pixels: the mean at the midpoint.
  RgbImage two(2, 2);
  two.set(0, 0, {0, 0, 0});
  two.set(1, 0, {100, 0, 0});
  two.set(0, 1, {0, 100, 0});
  two.set(1, 1, {100, 100, 200});
  const Eigen::Vector3f mid = sample_bilinear(two.view(), 0.5, 0.5);
  EXPECT_NEAR(mid[0], 50.0f, 1e-4);
  EXPECT_NEAR(mid[1], 50.0f, 1e-4);
  EXPECT_NEAR(mid[2], 50.0f, 1e-4);
}

TEST(Colour, PaperWeightIsOneAtTheCentreAndZeroAtTheBorders) {
  EXPECT_FLOAT_EQ(centre_weight(319.5, 239.5, 640, 480), 1.0f);
  EXPECT_NEAR(centre_weight(-0.5, 239.5, 640, 480), 0.0f, 1e-6);
  EXPECT_NEAR(centre_weight(639.5, 239.5, 640, 480), 0.0f, 1e-6);
  EXPECT_NEAR(centre_weight(319.5, -0.5, 640, 480), 0.0f, 1e-6);
  EXPECT_NEAR(centre_weight(319.5, 479.5, 640, 480), 0.0f, 1e-6);
  // Linear in between: half way to the left border, a quarter of the way to the bottom one.
  EXPECT_NEAR(centre_weight(159.5, 239.5, 640, 480), 0.5f, 1e-6);
  EXPECT_NEAR(centre_weight(319.5, 299.5, 640, 480), 0.75f, 1e-6);
  // The nearer border (in its own half-size) decides.
  EXPECT_NEAR(centre_weight(159.5, 59.5, 640, 480), 0.25f, 1e-6);
  EXPECT_EQ(centre_weight(-3.0, 100.0, 640, 480), 0.0f);
}

TEST(Colour, ProjectionMatchesOpenCvWithDistortion) {
  CameraModel cam = test::simple_camera(800, 600, 620.0);
  cam.K(0, 2) = 405.3;
  cam.K(1, 2) = 297.1;
  cam.K(1, 1) = 615.0;
  cam.distortion = {-0.21, 0.07, 0.0013, -0.0009, -0.011};
  const CameraProjector proj(cam);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> xy(-0.6, 0.6), z(0.5, 8.0);
  std::vector<cv::Point3d> pts;
  for (int i = 0; i < 200; ++i) {
    const double zz = z(rng);
    pts.emplace_back(xy(rng) * zz, xy(rng) * zz, zz);
  }
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
  }
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, cam.distortion, ref);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto uv = proj.project({pts[i].x, pts[i].y, pts[i].z});
    ASSERT_TRUE(uv.has_value());
    EXPECT_NEAR(uv->x(), ref[i].x, 1e-6);
    EXPECT_NEAR(uv->y(), ref[i].y, 1e-6);
  }
  // Far off axis the polynomial folds back; such points are refused, not imaged.
  EXPECT_LT(proj.max_radius(), 20.0);
  EXPECT_FALSE(proj.project({5.0, 0.0, 1.0}).has_value());
  EXPECT_FALSE(proj.project({0.0, 0.0, -1.0}).has_value());
}

TEST(Colour, HiddenWallPointsGetNoColourWherePlainProjectionPaintsThemWithTheBox) {
  const test::WallBoxScene scene;
  const test::ScannedCloud sc = test::scan(scene);
  const CameraModel cam = test::simple_camera();
  // The camera 40 cm to the right of the laser and 15 cm above it: the box's shadow on the
  // wall, as the camera sees it, holds wall points the laser measured.
  const Eigen::Vector3d c_arm(0.0, -0.4, 0.15);
  const Isometry T_camera_arm = test::camera_looking_forward(c_arm);
  const RgbImage img = test::render(scene, cam, T_camera_arm);

  ColourOptions opt;
  opt.capture = 3;
  const ColourResult occ = colorize(sc.cloud, img.view(), cam, T_camera_arm, opt);
  opt.occlusion = false;
  const ColourResult plain = colorize(sc.cloud, img.view(), cam, T_camera_arm, opt);
  EXPECT_NEAR(occ.stats.angular_spacing_rad, deg_to_rad(0.25), deg_to_rad(0.01));

  std::size_t hidden = 0, hidden_plain_box = 0, hidden_occ_none = 0, hidden_occ_box = 0;
  std::size_t visible = 0, visible_rejected = 0, visible_right = 0;
  std::size_t floor_pts = 0, floor_rejected = 0;
  const CameraProjector proj(cam);
  for (std::size_t i = 0; i < sc.cloud.size(); ++i) {
    const Eigen::Vector3d p = sc.cloud.xyz[i].cast<double>();
    const auto uv = proj.project(T_camera_arm * p);
    if (!uv || uv->x() < 2 || uv->y() < 2 || uv->x() > cam.width - 3 || uv->y() > cam.height - 3) {
      continue;
    }
    const test::Hit h = scene.cast(c_arm, p - c_arm);
    const bool truly_hidden = h.t < 1.0 - 1e-6;
    if (truly_hidden) {
      ASSERT_EQ(h.s, test::Surface::kBox);
      ++hidden;
      if (plain.cloud.coloured(i) && close_to(plain.cloud.rgb[i], scene.box, 30)) ++hidden_plain_box;
      if (!occ.cloud.coloured(i)) ++hidden_occ_none;
      if (occ.cloud.coloured(i) && close_to(occ.cloud.rgb[i], scene.box, 30)) ++hidden_occ_box;
      continue;
    }
    // Visible points at least 2 pixels from any silhouette (bilinear sampling mixes there).
    bool near_edge = false;
    for (const auto& [du, dv] : std::vector<std::pair<double, double>>{{-2, 0}, {2, 0}, {0, -2}, {0, 2}}) {
      const Eigen::Vector3d dc((uv->x() + du - cam.K(0, 2)) / cam.K(0, 0),
                               (uv->y() + dv - cam.K(1, 2)) / cam.K(1, 1), 1.0);
      if (scene.cast(c_arm, T_camera_arm.linear().transpose() * dc).s != sc.surface[i]) near_edge = true;
    }
    if (sc.surface[i] == test::Surface::kFloor) {
      ++floor_pts;
      if (!occ.cloud.coloured(i)) ++floor_rejected;
    }
    if (near_edge) continue;
    ++visible;
    if (!occ.cloud.coloured(i)) {
      ++visible_rejected;
    } else if (close_to(occ.cloud.rgb[i], scene.colour(sc.surface[i]), 1)) {
      ++visible_right;
    }
  }
  std::printf("hidden wall points %zu: plain projection gives %zu the box's colour; with the "
              "depth buffer %zu get no colour, %zu the box's; visible %zu, wrongly rejected %zu "
              "(floor %zu of %zu); n_occluded %zu\n",
              hidden, hidden_plain_box, hidden_occ_none, hidden_occ_box, visible, visible_rejected,
              floor_rejected, floor_pts, occ.stats.n_occluded);
  ASSERT_GT(hidden, 500u);
  EXPECT_GE(hidden_plain_box, hidden * 97 / 100);
  EXPECT_GE(hidden_occ_none, hidden * 97 / 100);
  // The box's last samples lie up to one spacing inside its true silhouette: the wall points
  // hidden behind that last sliver are not provably hidden.
  EXPECT_LE(hidden_occ_box, hidden / 50);
  EXPECT_LE(visible_rejected, visible / 200);
  EXPECT_GE(visible_right, visible * 99 / 100);
  EXPECT_LE(floor_rejected, floor_pts / 100);
  EXPECT_EQ(plain.stats.n_occluded, 0u);
  EXPECT_EQ(occ.stats.n_points, sc.cloud.size());
  EXPECT_EQ(occ.stats.n_coloured + occ.stats.n_outside + occ.stats.n_occluded, sc.cloud.size());
  for (std::size_t i = 0; i < sc.cloud.size(); ++i) {
    if (occ.cloud.coloured(i)) {
      EXPECT_EQ(occ.cloud.capture[i], 3);
      EXPECT_GE(occ.cloud.weight[i], 0.0f);
      EXPECT_LE(occ.cloud.weight[i], 1.0f);
    } else {
      EXPECT_EQ(occ.cloud.weight[i], Cloud::kNoColour);
    }
  }
}

TEST(Colour, PointsOutsideTheImageOrBehindTheCameraAreMarkedNotBlack) {
  const CameraModel cam = test::simple_camera(64, 48, 50.0);
  RgbImage img(64, 48);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) img.set(x, y, {0, 0, 0});  // a black image: black is a colour
  }
  Cloud c;
  c.xyz = {{2.0f, 0.0f, 0.0f}, {-2.0f, 0.0f, 0.0f}, {2.0f, 5.0f, 0.0f}, {2.0f, 0.0f, 3.0f}};
  const ColourResult r =
      colorize(c, img.view(), cam, test::camera_looking_forward(Eigen::Vector3d::Zero()));
  EXPECT_TRUE(r.cloud.coloured(0));
  EXPECT_EQ(r.cloud.rgb[0], (Rgb{0, 0, 0}));
  EXPECT_NEAR(r.cloud.weight[0], 1.0f, 0.03f);
  for (std::size_t i = 1; i < 4; ++i) EXPECT_EQ(r.cloud.weight[i], Cloud::kNoColour) << i;
  EXPECT_EQ(r.stats.n_outside, 3u);
  EXPECT_EQ(r.stats.n_coloured, 1u);
}

TEST(Colour, HomographyMappingEqualsPinholeWhenCentresCoincide) {
  // Camera at the laser origin: the paper's homography is exact, H = K Kv^-1.
  const test::WallBoxScene scene;
  const test::ScannedCloud sc = test::scan(scene, 25, 18, 0.5);
  const CameraModel cam = test::simple_camera(320, 240, 260.0);
  const Isometry T_camera_arm = test::camera_looking_forward(Eigen::Vector3d::Zero());
  const RgbImage img = test::render(scene, cam, T_camera_arm);
  HomographyModel h;
  h.focal_px = 1.0 / std::tan(deg_to_rad(0.5));
  h.width = 200;
  h.height = 150;
  h.cx = 99.5;
  h.cy = 74.5;
  Eigen::Matrix3d Kv;
  Kv << h.focal_px, 0, h.cx, 0, h.focal_px, h.cy, 0, 0, 1;
  h.H = cam.K * Kv.inverse();
  const ColourResult a = colorize(sc.cloud, img.view(), cam, T_camera_arm);
  const ColourResult b = colorize_homography(sc.cloud, img.view(), h);
  ASSERT_GT(a.stats.n_coloured, 1000u);
  std::size_t same = 0, both = 0;
  for (std::size_t i = 0; i < sc.cloud.size(); ++i) {
    EXPECT_EQ(a.cloud.coloured(i), b.cloud.coloured(i)) << i;
    if (a.cloud.coloured(i) && b.cloud.coloured(i)) {
      ++both;
      if (close_to(a.cloud.rgb[i], b.cloud.rgb[i], 1)) ++same;
      EXPECT_NEAR(a.cloud.weight[i], b.cloud.weight[i], 1e-4);
    }
  }
  EXPECT_EQ(same, both);
}

TEST(Colour, AngularSpacingOfUnorganisedCloud) {
  const test::WallBoxScene scene;
  test::ScannedCloud sc = test::scan(scene, 30, 20, 0.5);
  const double grid = estimate_angular_spacing(sc.cloud);
  sc.cloud.row.clear();
  sc.cloud.col.clear();
  sc.cloud.grid_rows = sc.cloud.grid_cols = 0;
  const double solid = estimate_angular_spacing(sc.cloud);
  EXPECT_NEAR(grid, deg_to_rad(0.5), deg_to_rad(0.01));
  EXPECT_NEAR(solid, deg_to_rad(0.5), deg_to_rad(0.1));
}

TEST(Colour, CielabOfKnownColours) {
  const Eigen::Vector3f white = srgb_to_lab({255, 255, 255});
  EXPECT_NEAR(white[0], 100.0f, 0.01f);
  EXPECT_NEAR(white[1], 0.0f, 0.01f);
  EXPECT_NEAR(white[2], 0.0f, 0.01f);
  const Eigen::Vector3f red = srgb_to_lab({255, 0, 0});  // reference: L 53.24 a 80.09 b 67.20
  EXPECT_NEAR(red[0], 53.24f, 0.05f);
  EXPECT_NEAR(red[1], 80.09f, 0.1f);
  EXPECT_NEAR(red[2], 67.20f, 0.1f);
  EXPECT_NEAR(delta_e76(srgb_to_lab({0, 0, 0}), white), 100.0f, 0.01f);
}

}  // namespace
}  // namespace lasercam::ws

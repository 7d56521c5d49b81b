// Colour accuracy on the simulator's corridor-loop scene (14 captures, lighting that changes
// between them): each capture's sweep is ray-cast and its image rendered by lasercam::sim
// (textures, shading, gain and white balance, vignetting, noise), coloured, and merged in
// the world frame with the true poses. Against the true surface colours (as the scene's
// light shades them, at gain 1 and neutral white balance) it measures the colour error and
// the CIELAB delta-E spread over each uniform surface: before fusion, after fusion, after
// gain compensation + fusion. Prints the table of docs/colour.md.
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include <gtest/gtest.h>

#include "lasercam/rig.hpp"
#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/fusion.hpp"
#include "colour_metrics.hpp"

namespace lasercam::ws {
namespace {

using test::Metrics;
using test::Truth;
using test::measure;

TEST(ColourSim, CorridorLoopErrorAndSpreadDropWithFusionAndGainCompensation) {
  auto scene = sim::load_scene(std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/corridor-loop.toml");
  if (!scene) GTEST_SKIP() << "corridor-loop scene: " << scene.error().message;
  const sim::RayCaster caster(*scene);
  const sim::CameraRenderer renderer(*scene, caster, 1);
  const Rig& rig = scene->rig;
  const auto geom = scan_geometry(rig.fov_deg, rig.resolution_cdeg);
  ASSERT_TRUE(geom.has_value());
  const sim::CameraModel& sc = scene->camera;
  CameraModel cam;
  cam.K << sc.fx, 0, sc.cx, 0, sc.fy, sc.cy, 0, 0, 1;
  cam.distortion.assign(sc.distortion.begin(), sc.distortion.end());
  cam.width = sc.width;
  cam.height = sc.height;

  std::mt19937 rng(99);
  std::normal_distribution<double> range_noise(0.0, scene->laser.range_noise_m);
  Cloud map;
  Cloud map_h;  // the same captures through the paper's homography, for comparison
  std::vector<Truth> truth;
  // The best homography the paper's method can give here (targets far away): camera pixel ~
  // K R_camera_arm R_virtual_arm^T Kv^-1 virtual pixel; no lens distortion, no parallax.
  HomographyModel hm;
  hm.focal_px = 1.0 / std::tan(deg_to_rad(0.5));
  hm.width = 361;
  hm.height = 241;
  hm.cx = 180.0;
  hm.cy = 120.0;
  {
    Eigen::Matrix3d R_virtual_arm;
    R_virtual_arm << 0, -1, 0, 0, 0, -1, 1, 0, 0;
    Eigen::Matrix3d Kv;
    Kv << hm.focal_px, 0, hm.cx, 0, hm.focal_px, hm.cy, 0, 0, 1;
    hm.H = cam.K * sc.T_camera_arm.linear() * R_virtual_arm.transpose() * Kv.inverse();
  }
  std::size_t occluded = 0;
  const double tilt_step = deg_to_rad(1.0);
  const int n_cap = static_cast<int>(scene->poses.size());
  for (int k = 0; k < n_cap; ++k) {
    const sim::RobotPose& pose = scene->pose(k);
    // Sweeps alternate direction; the image is taken at the sweep's start limit.
    const double phi_c = k % 2 == 0 ? rig.tilt_min_rad : rig.tilt_max_rad;
    const double phi_e = k % 2 == 0 ? rig.tilt_max_rad : rig.tilt_min_rad;
    const Isometry T_world_armc = pose.T_world_base * rig.T_base_arm(phi_c);
    const Isometry T_armc_world = T_world_armc.inverse();
    Cloud sweep;
    std::vector<Truth> sweep_truth;
    const int rows = static_cast<int>(std::floor(std::abs(phi_e - phi_c) / tilt_step)) + 1;
    sweep.grid_rows = rows;
    sweep.grid_cols = geom->nbeams;
    for (int r = 0; r < rows; ++r) {
      const double phi = phi_c + (phi_e > phi_c ? 1 : -1) * r * tilt_step;
      const Isometry T_world_laser = pose.T_world_base * rig.T_base_arm(phi) * rig.T_arm_laser;
      for (int j = 0; j < geom->nbeams; ++j) {
        const double a = geom->angle_rad(j);
        const Eigen::Vector3d d = T_world_laser.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0);
        const auto hit = caster.cast(T_world_laser.translation(), d, 16.0);
        if (!hit || hit->material != sim::Material::Ordinary) continue;
        const Eigen::Vector3d p =
            T_world_laser.translation() + (hit->distance + range_noise(rng)) * d;
        sweep.xyz.push_back((T_armc_world * p).cast<float>());
        sweep.row.push_back(static_cast<std::uint16_t>(r));
        sweep.col.push_back(static_cast<std::uint16_t>(j));
        const double shade = sc.ambient + (1.0 - sc.ambient) * std::max(0.0, hit->normal.dot(sc.light_dir));
        const Eigen::Vector3d t = (255.0 * hit->colour * shade).cwiseMin(255.0);
        const auto& obj = scene->objects[static_cast<std::size_t>(hit->object)];
        sweep_truth.push_back({t.cast<float>(), hit->primitive,
                               obj.texture.kind == sim::Texture::Kind::Solid});
      }
    }
    const Isometry T_world_camera = T_world_armc * sc.T_camera_arm.inverse();
    const sim::RgbImage img = renderer.render(T_world_camera, pose.light, 1000 + k);
    ColourOptions opt;
    opt.capture = static_cast<std::uint16_t>(k);
    const ColourResult res =
        colorize(sweep, RgbImageView{img.rgb.data(), img.width, img.height, 0}, cam, sc.T_camera_arm, opt);
    occluded += res.stats.n_occluded;
    map.append(res.cloud, T_world_armc.matrix().cast<float>());
    const ColourResult res_h =
        colorize_homography(sweep, RgbImageView{img.rgb.data(), img.width, img.height, 0}, hm, opt,
                            rig.T_arm_laser.translation());
    map_h.append(res_h.cloud, T_world_armc.matrix().cast<float>());
    truth.insert(truth.end(), sweep_truth.begin(), sweep_truth.end());
  }
  ASSERT_EQ(truth.size(), map.size());

  FusionOptions fo;
  fo.radius_m = 0.05f;
  fo.colour_uncoloured = false;  // compare the same points at every stage
  const Cloud fused = fuse(map, fo);
  GainOptions go;
  go.radius_m = 0.05f;
  const CaptureGains gains = estimate_gains(map, go);
  const Cloud compensated = apply_gains(map, gains);
  const Cloud comp_fused = fuse(compensated, fo);

  const Metrics raw = measure(map, truth);
  const Metrics mf = measure(fused, truth);
  const Metrics mg = measure(compensated, truth);
  const Metrics mgf = measure(comp_fused, truth);
  std::printf("corridor-loop: %d captures, %zu points, %zu coloured, %zu hidden; %zu uniform "
              "surfaces; %zu overlapping capture pairs\n",
              n_cap, map.size(), raw.n, occluded, raw.surfaces, gains.n_pairs);
  test::print_table(raw, mf, mg, mgf);
  const Metrics mh = measure(map_h, truth);
  std::printf("| paper's homography, before fusion | %.2f | %.2f | %.2f |  (%zu coloured)\n",
              mh.error_rgb, mh.error_de, mh.spread_de, mh.n);
  for (std::size_t k = 0; k < gains.gain.size(); ++k) {
    const auto& L = scene->pose(static_cast<int>(k)).light;
    std::printf("capture %2zu: light gain %.2f wb %.2f %.2f %.2f -> estimated correction %.3f %.3f "
                "%.3f (product %.3f %.3f %.3f)\n",
                k, L.gain, L.white_balance[0], L.white_balance[1], L.white_balance[2], gains.gain[k][0],
                gains.gain[k][1], gains.gain[k][2], gains.gain[k][0] * L.gain * L.white_balance[0],
                gains.gain[k][1] * L.gain * L.white_balance[1], gains.gain[k][2] * L.gain * L.white_balance[2]);
  }
  // docs/colour.md, "Colour accuracy on the simulator's corridor-loop scene". The captures
  // are built in process from fixed seeds, so the figures repeat: each must match the
  // published one within 0.05 (the table's 0.005 rounding, and float sums in another order).
  constexpr double kMargin = 0.05;
  test::expect_row(raw, {"before fusion", 18.37, 6.09, 3.10}, kMargin);
  test::expect_row(mf, {"fusion (r = 5 cm)", 16.19, 5.40, 1.61}, kMargin);
  test::expect_row(mg, {"gain compensation only", 12.37, 3.53, 1.60}, kMargin);
  test::expect_row(mgf, {"gain compensation + fusion (r = 5 cm)", 11.01, 3.09, 0.98}, kMargin);
  test::expect_row(mh, {"paper's homography, before fusion", 22.03, 7.19, 4.38}, kMargin);
  // Its counts: 42840 of 150917 points coloured, 2262 hidden, 40631 by the homography.
  EXPECT_EQ(map.size(), 150917u);
  EXPECT_EQ(raw.n, 42840u);
  EXPECT_EQ(occluded, 2262u);
  EXPECT_EQ(mh.n, 40631u);
  // "The estimated corrections times the scene's gain x white balance stay within
  // 0.89..1.02": the range of the products over captures and channels, within 0.01 (the
  // published two decimals, and the same float-order noise).
  double lo = 1e9, hi = -1e9;
  for (std::size_t k = 0; k < gains.gain.size(); ++k) {
    const auto& L = scene->pose(static_cast<int>(k)).light;
    for (int c = 0; c < 3; ++c) {
      const double product = static_cast<double>(gains.gain[k](c)) * L.gain * L.white_balance(c);
      lo = std::min(lo, product);
      hi = std::max(hi, product);
    }
  }
  std::printf("gain corrections x scene gain x white balance: %.3f..%.3f\n", lo, hi);
  EXPECT_EQ(gains.gain.size(), 14u);
  EXPECT_NEAR(lo, 0.89, 0.01);
  EXPECT_NEAR(hi, 1.02, 0.01);
  EXPECT_EQ(raw.n, mf.n);
  EXPECT_LT(mf.error_de, raw.error_de);
  EXPECT_LT(mf.spread_de, raw.spread_de);
  EXPECT_LT(mgf.error_de, mf.error_de);
  EXPECT_LT(mgf.spread_de, mf.spread_de);
  EXPECT_GT(raw.surfaces, 5u);
  EXPECT_GT(mh.n, raw.n / 2);
  EXPECT_GT(mh.error_de, raw.error_de);  // no lens model, no parallax
}

}  // namespace
}  // namespace lasercam::ws

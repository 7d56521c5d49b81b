// The calibration against the simulator's ground truth: sweeps cast with lasercam-sim's world
// (its beam footprint, range noise, mixed pixels and reflector model) and images rendered by
// its camera (lens distortion, shading, vignetting, noise, JPEG), for every pose of
// sim/scenes/calibration-room.toml; the result is compared with the rig.yaml the simulator
// writes. The same figures from the real chain (lasercamd logging the simulator) come from
// the log_calibration_room fixture when tests/e2e provides it (second test).
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/truth.hpp"
#include "lasercam/sim/world.hpp"
#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/image_io.hpp"
#include "doc_row.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws::calib {
namespace {

namespace fs = std::filesystem;

// This test's scratch folder (the truth's rig.yaml; the report when a calibration fails).
const fs::path& sim_dir() {
  static const fs::path dir = ::lasercam::test::scratch_dir("calib-sim");
  return dir;
}

const std::string kScene = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/calibration-room.toml";

struct SimData {
  std::vector<Capture> captures;
  Calibration truth;
  Rig rig;
};

// One nodding sweep per scene pose, from the lower tilt limit to the upper at the calibration
// session's 6 deg/s (as tests/e2e and scripts/demo record it; a scan every 2/75 s), in the arm
// frame at the tilt of the image (taken at the start of the sweep, as the daemon does).
SimData simulate() {
  SimData out;
  auto scene = sim::load_scene(kScene);
  EXPECT_TRUE(scene) << scene.error().message;
  if (!scene) return out;
  const sim::World world(*scene);
  const Rig& rig = scene->rig;
  out.rig = rig;
  const ScanGeometry g = scan_geometry(rig.fov_deg, rig.resolution_cdeg).value();
  const sim::CameraRenderer renderer(*scene, world.caster(), 1, 2);
  std::mt19937_64 rng(scene->seed);
  const double lo = rig.tilt_min_rad, hi = rig.tilt_max_rad;
  constexpr double kCalibrationTiltDegS = 6.0;
  const double step = deg_to_rad(kCalibrationTiltDegS) * g.scan_period_s();
  for (std::size_t k = 0; k < scene->poses.size(); ++k) {
    const Isometry& T_world_base = scene->poses[k].T_world_base;
    const double phi_img = (k % 2 == 0) ? lo : hi;  // the sweeps alternate direction
    const Isometry T_arm_base_img = rig.T_base_arm(phi_img).inverse();
    Capture c;
    c.label = "pose " + std::to_string(k);
    for (double phi = lo; phi <= hi + 1e-9; phi += step) {
      const Isometry T_base_laser = rig.T_base_arm(phi) * rig.T_arm_laser;
      const Isometry T_arm_laser_img = T_arm_base_img * T_base_laser;
      for (int j = 0; j < g.nbeams; ++j) {
        const double a = g.angle_rad(j);
        const sim::BeamSample b = world.cast_beam_from(T_world_base * T_base_laser, a, 8.0 /*LMS 0x03 16 m, room*/, rng);
        if (b.kind != sim::BeamSample::Kind::Valid) continue;
        const Eigen::Vector3d p = T_arm_laser_img * Eigen::Vector3d(b.range_m * std::cos(a), b.range_m * std::sin(a), 0);
        c.cloud_arm.xyz.push_back(p.cast<float>());
        c.cloud_arm.intensity.push_back(b.reflect > 0 ? static_cast<float>(std::clamp(std::ceil(b.reflect * 3), 1.0, 3.0)) : 0.0f);
      }
    }
    const Isometry T_world_camera = T_world_base * rig.T_base_arm(phi_img) * scene->camera.T_camera_arm.inverse();
    const sim::RgbImage rgb = renderer.render(T_world_camera, scene->poses[k].light, scene->seed + k);
    cv::Mat m(rgb.height, rgb.width, CV_8UC3, const_cast<std::uint8_t*>(rgb.rgb.data()));
    cv::Mat bgr;
    cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, scene->camera.jpeg_quality});
    c.image = *decode_rgb(jpeg);
    out.captures.push_back(std::move(c));
  }
  const fs::path dir = sim_dir();
  const std::string rig_yaml = (dir / "rig.yaml").string();
  EXPECT_TRUE(sim::write_rig_yaml(rig_yaml, *scene));
  auto truth = read_calibration(rig_yaml);
  EXPECT_TRUE(truth) << truth.error().message;
  if (truth) out.truth = *truth;
  return out;
}

TEST(CalibSim, CalibrationRoomAgainstTruth) {
  if (!fs::exists(kScene)) GTEST_SKIP() << "no " << kScene;
  const SimData d = simulate();
  ASSERT_GE(d.captures.size(), 3u);
  Options o;
  o.virtual_image.angular_res_rad = deg_to_rad(d.rig.resolution_cdeg / 100.0);
  o.virtual_image.origin_arm = d.rig.T_arm_laser.translation();
  const Solution s = calibrate_pnp(d.captures, d.truth.camera, o);
  if (!s.ok()) {
    (void)write_files((sim_dir() / "report").string(),
                      report_files(s, d.captures));
  }
  ASSERT_TRUE(s.ok()) << s.error;
  if (std::getenv("CALIB_SIM_DEBUG")) {
    auto scene = sim::load_scene(kScene);
    for (std::size_t k = 0; k < d.captures.size(); ++k) {
      const double phi_img = (k % 2 == 0) ? d.rig.tilt_min_rad : d.rig.tilt_max_rad;
      const Isometry T_arm_world = (scene->poses[k].T_world_base * d.rig.T_base_arm(phi_img)).inverse();
      for (const auto& obj : scene->objects) {
        if (obj.kind != sim::Object::Kind::Reflector) continue;
        const Eigen::Vector3d c = T_arm_world * obj.centre;
        double best = 1e9;
        for (const auto& r : s.captures[k].reflectors) best = std::min(best, (r.centroid - c).norm());
        const auto p = project(d.truth.camera, d.truth.T_camera_arm, c);
        double bb = 1e9;
        for (const auto& b : s.captures[k].blobs) if (p) bb = std::min(bb, (b.centroid - *p).norm());
        std::printf("capture %zu reflector 3d err %.3f m, 2d err %.2f px\n", k, best, bb);
      }
    }
  }
  const char* row = "lasercam-sim world, calibration-room.toml, 4 poses";
  test::expect_published(test::print_row(row, s.calibration, d.truth.T_camera_arm), {29, 0.50, 0.068, 0.74, 0.83}, row);
  std::printf("held out: %d targets, %d beyond their fold's outlier rule, %.3f px RMS over all\n",
              s.heldout.n, s.heldout.outliers, s.heldout.all_rms_px);
  if (std::getenv("CALIB_SIM_DEBUG")) {
    for (const auto& w : s.warnings) std::printf("warning: %s\n", w.c_str());
    for (const auto& r : s.residuals) std::printf("c%d r%d b%d %.2f px held %.2f\n", r.capture, r.reflector, r.blob, r.error_px(), r.heldout_px);
  }
  // The figures. They hold because the scene has targets near (1.7-2.3 m) as well as
  // far (up to 6 m), without which the translation is barely observable, and because the
  // slow nod puts the scan lines 0.16 deg apart on the targets (docs/calibration.md).
  EXPECT_LT(translation_between(s.calibration.T_camera_arm, d.truth.T_camera_arm), 0.01);
  EXPECT_LT(rad_to_deg(rotation_angle_between(s.calibration.T_camera_arm, d.truth.T_camera_arm)), 0.2);
  EXPECT_LE(s.calibration.heldout_rms_px, 1.0);

  // The paper's method on the same data (pairs from the pnp matches): the parallax of a 10 cm
  // baseline over 2-6 m costs it several pixels.
  const Solution h = calibrate_homography(d.captures, d.truth.camera, o);
  ASSERT_TRUE(h.ok()) << h.error;
  test::expect_published(test::print_row(row, h.calibration, d.truth.T_camera_arm), {22, 9.65, 1.114, 6.35, 7.64}, row);
  std::printf("homography held out: %d targets, %.3f px\n", h.heldout.n, h.heldout.all_rms_px);
  EXPECT_GT(h.calibration.heldout_rms_px, s.calibration.heldout_rms_px);
  EXPECT_LT(rad_to_deg(rotation_angle_between(h.calibration.T_camera_arm, d.truth.T_camera_arm)), 3.0);
}

}  // namespace
}  // namespace lasercam::ws::calib

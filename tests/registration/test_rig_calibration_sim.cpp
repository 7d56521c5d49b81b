// `lasercam calibrate-rig` on the simulator's calibration room recorded with the shipped
// robot's errors (sim/scenes/robot.toml: mount 4 mm / 0.4 deg, encoder zero 0.25 deg,
// backlash 0.1 deg, 15 ms following lag, range bias, camera latency), against the truth
// rig.yaml, in the degrees of freedom the sweeps can observe (docs/rig-calibration.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <sys/wait.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/rig_calibration.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::ws {
namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

// One row of calibrate-rig's parameter table: value, sigma, with held (mm or deg).
struct ParameterRow {
  bool found = false, held = false;
  double value = 0, sigma = 0, with_held = 0;
};
ParameterRow parameter_row(const std::string& text, const std::string& name) {
  ParameterRow r;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    char n[64];
    if (std::sscanf(line.c_str(), "%63s %lf %lf %lf", n, &r.value, &r.sigma, &r.with_held) == 4 &&
        name == n) {
      r.found = true;
      r.held = line.find("(held)") != std::string::npos;
      return r;
    }
  }
  return {};
}

struct SimCalibration {
  RigDifference before, after;
  std::string stdout_text;
  std::string dir;
};

// Records `scene` with the shipped robot's errors, runs `lasercam calibrate-rig` on it and
// compares the nominal and the estimated rig with the truth's rig.yaml. `record_args` adds to
// the recorder's (a calibration session nods slowly: --tilt-speed 6, as the real chain's).
void calibrate_scene(const std::string& scene, const std::string& tag, SimCalibration& out,
                     const std::string& record_args = "") {
  const std::string src = LASERCAM_SOURCE_DIR;
  const std::string dir = std::string(LASERCAM_BINARY_DIR) + "/test-tmp/rig-calibration-sim-" + tag;
  out.dir = dir;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(sh(std::string(LASERCAM_SIM) + " record --scene " + src + "/sim/scenes/" + scene + " --out " + dir + "/log.lcmlog --truth " + dir +
               "/truth --tilt-accel 40 --quiet " + record_args),
            0);
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate-rig " + dir + "/log.lcmlog --out " + dir + "/rig.toml --report " +
               dir + "/report > " + dir + "/stdout.txt"),
            0);
  std::ifstream so(dir + "/stdout.txt");
  out.stdout_text.assign(std::istreambuf_iterator<char>(so), std::istreambuf_iterator<char>());
  auto est = load_rig(dir + "/rig.toml");
  ASSERT_TRUE(est.has_value()) << est.error().message;
  // The truth: the rig file's nominal rig with the true mount, zero and backlash.
  auto truth = load_rig(src + "/sim/scenes/robot.toml");
  ASSERT_TRUE(truth.has_value()) << truth.error().message;
  cv::FileStorage fs(dir + "/truth/rig.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat T;
  fs["T_arm_laser"] >> T;
  ASSERT_EQ(T.rows, 4);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) truth->T_arm_laser.matrix()(r, c) = T.at<double>(r, c);
  }
  truth->encoder_offset_rad = static_cast<double>(fs["encoder_zero_rad"]);
  truth->backlash_rad = static_cast<double>(fs["backlash_rad"]);
  auto nominal = load_rig(src + "/sim/scenes/robot.toml");
  ASSERT_TRUE(nominal.has_value());
  out.before = observable_difference(*nominal, *truth);
  out.after = observable_difference(*est, *truth);
  // The simulator's true rig as a rig file (truth/rig.toml, for commands that take --rig) is
  // the rig built here from rig.yaml.
  auto true_toml = load_rig(dir + "/truth/rig.toml");
  ASSERT_TRUE(true_toml.has_value()) << true_toml.error().message;
  EXPECT_TRUE(true_toml->T_arm_laser.matrix().isApprox(truth->T_arm_laser.matrix(), 1e-8));
  EXPECT_NEAR(true_toml->encoder_offset_rad, truth->encoder_offset_rad, 1e-10);
  EXPECT_NEAR(true_toml->backlash_rad, truth->backlash_rad, 1e-10);
  // The rotation across the axis that the data can see (about u, the arm's x): its error within
  // 3 of its sigma with the held parameters' plausible errors (0.5 deg for the mount's other
  // rotation, held here), which the formal sigma alone need not be.
  const ParameterRow u = parameter_row(out.stdout_text, "mount_rotation_u");
  ASSERT_TRUE(u.found) << out.stdout_text;
  EXPECT_GE(u.with_held, u.sigma);
  if (!u.held) {
    const Eigen::AngleAxisd d(truth->T_arm_laser.linear() * est->T_arm_laser.linear().transpose());
    const double err_u = rad_to_deg(d.angle() * d.axis().x());
    std::printf("%s mount rotation about u: error %.4f deg, sigma %.4f, with held %.4f\n",
                scene.c_str(), err_u, u.sigma, u.with_held);
    EXPECT_LE(std::abs(err_u), 3 * u.with_held);
  }
  std::printf("%s before: across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n", scene.c_str(),
              out.before.across_axis_deg, out.before.about_axis_deg, out.before.translation_m * 1e3,
              out.before.backlash_deg);
  std::printf("%s after:  across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n", scene.c_str(),
              out.after.across_axis_deg, out.after.about_axis_deg, out.after.translation_m * 1e3,
              out.after.backlash_deg);
}

// The camera's pose against the laser, (T_camera_arm T_arm_laser)^-1, each with its own laser
// mount (calib.yaml records the rig it was made with), and on the arm alone.
struct CameraErrors {
  double laser_cm = 0, laser_deg = 0, arm_cm = 0, arm_deg = 0, heldout_px = 0;
};
CameraErrors camera_errors(const std::string& calib, const Calibration& truth) {
  CameraErrors e;
  auto c = read_calibration(calib);
  EXPECT_TRUE(c) << c.error().message;
  if (!c) return e;
  EXPECT_TRUE(c->T_arm_laser.has_value()) << calib << " records no T_arm_laser";
  const Isometry La = c->T_arm_laser.value_or(Isometry::Identity());
  const Isometry a = (c->T_camera_arm * La).inverse(), b = (truth.T_camera_arm * *truth.T_arm_laser).inverse();
  e.laser_cm = 100 * translation_between(a, b);
  e.laser_deg = rad_to_deg(rotation_angle_between(a, b));
  e.arm_cm = 100 * translation_between(c->T_camera_arm.inverse(), truth.T_camera_arm.inverse());
  e.arm_deg = rad_to_deg(rotation_angle_between(c->T_camera_arm.inverse(), truth.T_camera_arm.inverse()));
  e.heldout_px = c->heldout_rms_px;
  return e;
}

// The calibration room as a calibration session records it (nodding at 6 deg/s).
TEST(RigCalibrationSim, CalibrationRoomWithTheShippedErrors) {
  SimCalibration c;
  ASSERT_NO_FATAL_FAILURE(calibrate_scene("calibration-room.toml", "room", c, "--tilt-speed 6"));
  // Issue 16's aims for the encoder zero (with the mount's pitch) and the backlash: 0.03 deg.
  EXPECT_LT(std::abs(c.after.about_axis_deg), 0.03);
  EXPECT_LT(std::abs(c.after.backlash_deg), 0.03);
  // The rotation across the axis: its aim (0.05 deg) is NOT met on these 4 sweeps; the
  // rotation about the arm's z is weakly observed there and held (docs/rig-calibration.md).
  // Held to what the docs state: no worse than the nominal rig's 0.39 deg.
  EXPECT_LT(c.after.across_axis_deg, c.before.across_axis_deg);

  // The camera against the laser with the calibrated rig (`lasercam calibrate --rig`), and
  // what it says of the camera's time offset: the simulated camera stamps its images 12 ms
  // late, and the daemon takes them with the arm at rest, so the window in which the offset
  // is harmless must hold the true latency.
  const std::string d = c.dir;
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate " + d + "/log.lcmlog --rig " + d + "/rig.toml --camera " + d +
               "/truth/rig.yaml --out " + d + "/calib.yaml > " + d + "/calibrate.txt"),
            0);
  // For docs/calibration.md's table: the same with the log's nominal rig and the true one.
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate -q " + d + "/log.lcmlog --camera " + d + "/truth/rig.yaml --out " +
               d + "/calib_nominal.yaml"),
            0);
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate -q " + d + "/log.lcmlog --rig " + d + "/truth/rig.toml --camera " +
               d + "/truth/rig.yaml --out " + d + "/calib_true_rig.yaml"),
            0);
  std::ifstream ct(d + "/calibrate.txt");
  const std::string text((std::istreambuf_iterator<char>(ct)), std::istreambuf_iterator<char>());
  const auto at = text.find("harmless from ");
  ASSERT_NE(at, std::string::npos) << text;
  double lo_ms = 0, hi_ms = 0;
  ASSERT_EQ(std::sscanf(text.c_str() + at, "harmless from %lf to %lf ms", &lo_ms, &hi_ms), 2) << text;
  cv::FileStorage tf(d + "/truth/rig.yaml", cv::FileStorage::READ);
  const double latency_ms = 1e3 * static_cast<double>(tf["camera_latency_s"]);
  std::printf("camera time offset: harmless from %+.0f to %+.0f ms; the truth is %+.0f ms\n", lo_ms, hi_ms, latency_ms);
  EXPECT_LE(lo_ms, latency_ms);
  EXPECT_GE(hi_ms, latency_ms);
  auto truth_cal = read_calibration(d + "/truth/rig.yaml");
  ASSERT_TRUE(truth_cal) << truth_cal.error().message;
  ASSERT_TRUE(truth_cal->T_arm_laser.has_value());
  CameraErrors e[3];
  const char* files[3] = {"calib_nominal.yaml", "calib.yaml", "calib_true_rig.yaml"};
  const char* names[3] = {"the log's nominal rig", "the calibrated rig", "the true rig"};
  for (int i = 0; i < 3; ++i) {
    e[i] = camera_errors(d + "/" + files[i], *truth_cal);
    std::printf("camera calibration with %s: against the laser %.2f cm, %.3f deg; on the arm %.2f cm, %.3f deg; "
                "held-out %.2f px\n",
                names[i], e[i].laser_cm, e[i].laser_deg, e[i].arm_cm, e[i].arm_deg, e[i].heldout_px);
  }
  RecordProperty("calib_nominal_rig_heldout_px", std::to_string(e[0].heldout_px));
  RecordProperty("calib_heldout_px", std::to_string(e[1].heldout_px));
  // With the calibrated rig the camera calibration meets its aims (1 cm, 0.2 deg, 1 px held
  // out) against the laser, which is what colouring uses. On the arm alone its rotation
  // carries the mount's rotation about the laser's z that rig calibration holds (0.3 deg).
  EXPECT_LT(e[1].laser_cm, 1.0);
  EXPECT_LT(e[1].laser_deg, 0.2);
  EXPECT_LT(e[1].heldout_px, 1.0);
  // Without rig calibration the backlash and the encoder zero smear the targets: the held-out
  // reprojection is worse (docs/calibration.md, "With the rig's errors").
  EXPECT_GT(e[0].heldout_px, e[1].heldout_px);
}

// The corridor loop once gave a wrong minimum (the mount 80-105 mm along the arm's x, with a
// formal sigma under 1 mm): its long walls leave the translation along x and the rotation
// about z nearly free, and patch-correlated errors (footprints at edges, range bias) pulled
// them. With the patch-robust covariance both are found weak and held; what the sweeps do
// see meets the aims (docs/rig-calibration.md, "Corridor loop").
TEST(RigCalibrationSim, CorridorLoopHoldsWhatItCannotSeeInsteadOfAWrongMinimum) {
  SimCalibration c;
  ASSERT_NO_FATAL_FAILURE(calibrate_scene("corridor-loop.toml", "corridor", c));
  EXPECT_EQ(c.stdout_text.find("IMPLAUSIBLE"), std::string::npos) << c.stdout_text;
  EXPECT_LT(std::abs(c.after.about_axis_deg), 0.03);
  EXPECT_LT(std::abs(c.after.backlash_deg), 0.03);
  // Not a wrong minimum: the translation no worse than the mount error itself (4.4 mm) plus
  // 1 mm, the rotation across the axis no worse than the nominal rig's.
  EXPECT_LT(c.after.translation_m, 0.0044 + 0.001);
  EXPECT_LT(c.after.across_axis_deg, c.before.across_axis_deg);

  // The map's trajectory with the nominal, the calibrated and the true rig (colours from the
  // truth's camera; no fusion: only the poses are compared).
  const std::string d = c.dir;
  double ate_cm[3] = {0, 0, 0}, aligned_cm[3] = {0, 0, 0}, yaw_deg[3] = {0, 0, 0};
  const char* rigs[3] = {"", "rig.toml", "truth/rig.toml"};
  const char* names[3] = {"the log's nominal rig", "the calibrated rig", "the true rig"};
  for (int i = 0; i < 3; ++i) {
    const std::string out = d + "/map" + std::to_string(i);
    const int status = sh(std::string(LASERCAM_EXE) + " map -q " + d + "/log.lcmlog --calib " + d +
                          "/truth/rig.yaml --no-fusion --out " + out + (*rigs[i] ? std::string(" --rig ") + d + "/" + rigs[i] : ""));
    ASSERT_TRUE(WIFEXITED(status) && (WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 6)) << status;
    auto est = read_tum(out + "/trajectory.tum");
    auto tru = read_tum(d + "/truth/poses.tum");
    ASSERT_TRUE(est && tru);
    auto e = compare_trajectories(*est, *tru);
    ASSERT_TRUE(e) << e.error().message;
    ate_cm[i] = 100 * e->ate_rmse_m;
    aligned_cm[i] = 100 * e->ate_aligned_rmse_m;
    yaw_deg[i] = e->alignment_yaw_deg;
    std::printf(
        "corridor loop map with %s: ATE %.2f cm (aligned %.2f cm, the alignment turning it %.3f "
        "deg), "
        "worst pair %.2f cm / %.3f deg\n",
        names[i], ate_cm[i], aligned_cm[i], e->alignment_yaw_deg, 100 * e->rpe_trans_max_m,
        e->rpe_rot_max_deg);
  }
  RecordProperty("ate_nominal_rig_cm", std::to_string(ate_cm[0]));
  RecordProperty("ate_calibrated_rig_cm", std::to_string(ate_cm[1]));
  RecordProperty("ate_aligned_calibrated_rig_cm", std::to_string(aligned_cm[1]));
  // Rig calibration makes the map better than the nominal rig does; it does not reach the
  // true rig's (the held rotation about the laser's z costs it: docs/rig-calibration.md).
  EXPECT_LT(ate_cm[1], ate_cm[0]);
  // What it costs is a turn of the whole trajectory, not its shape: a rotation of the laser
  // about the vertical on the robot turns every sweep alike, which no registration or loop
  // closure can see (only odometry could). After the best rigid alignment the calibrated
  // rig's trajectory is the true rig's within 0.25 cm (0.78 and 0.65 cm on 2026-12-25), and
  // the alignments differ by the rotation calibrate-rig held (0.289 against 0.305 deg
  // across the axis, most of it about the laser's z), within 0.05 deg.
  EXPECT_LT(aligned_cm[1], aligned_cm[2] + 0.25);
  EXPECT_NEAR(std::abs(yaw_deg[1] - yaw_deg[2]), c.after.across_axis_deg, 0.05);
}

}  // namespace
}  // namespace lasercam::ws

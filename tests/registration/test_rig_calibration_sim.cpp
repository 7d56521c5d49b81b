// `lasercam calibrate-rig` on the simulator's calibration room recorded with the shipped
// robot's errors (sim/scenes/robot-errors.toml: mount 4 mm / 0.4 deg, encoder zero 0.25 deg,
// backlash 0.1 deg, 15 ms following lag, range bias, camera latency), against the truth
// rig.yaml, in the degrees of freedom the sweeps can observe (docs/rig-calibration.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/rig_calibration.hpp"

namespace lasercam::ws {
namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

struct SimCalibration {
  RigDifference before, after;
  std::string stdout_text;
  std::string dir;
};

// Records `scene` with the shipped robot's errors, runs `lasercam calibrate-rig` on it and
// compares the nominal and the estimated rig with the truth's rig.yaml.
void calibrate_scene(const std::string& scene, const std::string& tag, SimCalibration& out) {
  const std::string src = LASERCAM_SOURCE_DIR;
  const std::string dir = std::string(LASERCAM_BINARY_DIR) + "/test-tmp/rig-calibration-sim-" + tag;
  out.dir = dir;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(sh(std::string(LASERCAM_SIM) + " record --scene " + src + "/sim/scenes/" + scene + " --rig " + src +
               "/sim/scenes/robot-errors.toml --out " + dir + "/log.lcmlog --truth " + dir +
               "/truth --tilt-accel 40 --quiet"),
            0);
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate-rig " + dir + "/log.lcmlog --out " + dir + "/rig.toml --report " +
               dir + "/report > " + dir + "/stdout.txt"),
            0);
  std::ifstream so(dir + "/stdout.txt");
  out.stdout_text.assign(std::istreambuf_iterator<char>(so), std::istreambuf_iterator<char>());
  auto est = load_rig(dir + "/rig.toml");
  ASSERT_TRUE(est.has_value()) << est.error().message;
  // The truth: the rig file's nominal rig with the true mount, zero and backlash.
  auto truth = load_rig(src + "/sim/scenes/robot-errors.toml");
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
  auto nominal = load_rig(src + "/sim/scenes/robot-errors.toml");
  ASSERT_TRUE(nominal.has_value());
  out.before = observable_difference(*nominal, *truth);
  out.after = observable_difference(*est, *truth);
  // The true rig as a rig file, for commands that take --rig.
  std::ofstream(dir + "/true_rig.toml") << rig_toml(*truth, "the simulator's true rig (truth/rig.yaml)");
  std::printf("%s before: across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n", scene.c_str(),
              out.before.across_axis_deg, out.before.about_axis_deg, out.before.translation_m * 1e3,
              out.before.backlash_deg);
  std::printf("%s after:  across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n", scene.c_str(),
              out.after.across_axis_deg, out.after.about_axis_deg, out.after.translation_m * 1e3,
              out.after.backlash_deg);
}

TEST(RigCalibrationSim, CalibrationRoomWithTheShippedErrors) {
  SimCalibration c;
  ASSERT_NO_FATAL_FAILURE(calibrate_scene("calibration-room.toml", "room", c));
  // Issue 16's aims for the encoder zero (with the mount's pitch) and the backlash: 0.03 deg.
  EXPECT_LT(std::abs(c.after.about_axis_deg), 0.03);
  EXPECT_LT(std::abs(c.after.backlash_deg), 0.03);
  // The rotation across the axis: its aim (0.05 deg) is NOT met on these 4 sweeps; the
  // rotation about the arm's z is weakly observed there and held (docs/rig-calibration.md
  // gives 0.30 deg). Held to what the docs state: no worse than the nominal rig's 0.39 deg.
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
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate -q " + d + "/log.lcmlog --rig " + d + "/true_rig.toml --camera " +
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
  auto cal = read_calibration(d + "/calib.yaml");
  auto truth_cal = read_calibration(d + "/truth/rig.yaml");
  ASSERT_TRUE(cal && truth_cal);
  for (const char* other : {"calib_nominal.yaml", "calib_true_rig.yaml"}) {
    auto o = read_calibration(d + "/" + other);
    ASSERT_TRUE(o) << o.error().message;
    std::printf("camera calibration, %s: %.2f cm, %.3f deg, rms %.2f px\n", other,
                100 * translation_between(o->T_camera_arm, truth_cal->T_camera_arm),
                rad_to_deg(rotation_angle_between(o->T_camera_arm, truth_cal->T_camera_arm)), o->rms_px);
  }
  const double dt_cm = 100 * translation_between(cal->T_camera_arm, truth_cal->T_camera_arm);
  const double dr_deg = rad_to_deg(rotation_angle_between(cal->T_camera_arm, truth_cal->T_camera_arm));
  std::printf("camera calibration with the calibrated rig: %.2f cm, %.3f deg, rms %.2f px\n", dt_cm, dr_deg, cal->rms_px);
  // The calibration's translation aim (1 cm) holds with the errors present. Its rotation aim
  // (0.2 deg) does not: the mount's rotation about the arm's z, held here (0.3 deg off),
  // passes into T_camera_arm (docs/calibration.md, "With the rig's errors": 0.40 deg, where
  // the true rig gives 0.10 deg); nor does 1 px of reprojection RMS (1.25 px, 1.24 px with
  // the true rig: the reflectors' range bias).
  EXPECT_LT(dt_cm, 1.0);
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
}

}  // namespace
}  // namespace lasercam::ws

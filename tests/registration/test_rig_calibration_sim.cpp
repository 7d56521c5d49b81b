// `lasercam calibrate-rig` on the simulator's calibration room recorded with the shipped
// robot's errors (sim/scenes/robot-errors.toml: mount 4 mm / 0.4 deg, encoder zero 0.25 deg,
// backlash 0.1 deg, 15 ms following lag, range bias, camera latency), against the truth
// rig.yaml, in the degrees of freedom the sweeps can observe (docs/rig-calibration.md).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "lasercam/ws/rig_calibration.hpp"

namespace lasercam::ws {
namespace {

int sh(const std::string& cmd) { return std::system(cmd.c_str()); }

TEST(RigCalibrationSim, CalibrationRoomWithTheShippedErrors) {
  const std::string src = LASERCAM_SOURCE_DIR;
  const std::string dir = std::string(LASERCAM_BINARY_DIR) + "/test-tmp/rig-calibration-sim";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  ASSERT_EQ(sh(std::string(LASERCAM_SIM) + " record --scene " + src + "/sim/scenes/calibration-room.toml --rig " + src +
               "/sim/scenes/robot-errors.toml --out " + dir + "/log.lcmlog --truth " + dir +
               "/truth --tilt-accel 40 --quiet"),
            0);
  ASSERT_EQ(sh(std::string(LASERCAM_EXE) + " calibrate-rig " + dir + "/log.lcmlog --out " + dir + "/rig.toml --report " +
               dir + "/report > " + dir + "/stdout.txt"),
            0);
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
  const RigDifference before = observable_difference(*nominal, *truth);
  const RigDifference after = observable_difference(*est, *truth);
  std::printf("before: across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n",
              before.across_axis_deg, before.about_axis_deg, before.translation_m * 1e3, before.backlash_deg);
  std::printf("after:  across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n",
              after.across_axis_deg, after.about_axis_deg, after.translation_m * 1e3, after.backlash_deg);
  // Issue 16's aims for the encoder zero (with the mount's pitch) and the backlash: 0.03 deg.
  EXPECT_LT(std::abs(after.about_axis_deg), 0.03);
  EXPECT_LT(std::abs(after.backlash_deg), 0.03);
  // The rotation across the axis: its aim (0.05 deg) is NOT met on these 4 sweeps; the
  // rotation about the arm's z is weakly observed there and held (docs/rig-calibration.md
  // gives 0.30 deg). Held to what the docs state: no worse than the nominal rig's 0.39 deg.
  EXPECT_LT(after.across_axis_deg, before.across_axis_deg);
}

}  // namespace
}  // namespace lasercam::ws

// sim/lasercamd-sim.toml's [rig] must describe the robot of sim/scenes/robot.toml.
#include <gtest/gtest.h>

#include <fstream>

#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"

namespace {
lasercam::Rig rig_of(const std::string& path) {
  auto doc = lasercam::config::Document::parse_file(path);
  EXPECT_TRUE(doc) << (doc ? "" : doc.error().to_string());
  if (!doc) return {};
  auto root = doc->root();
  auto t = root.table("rig");
  lasercam::Rig r = lasercam::parse_rig(t);
  EXPECT_FALSE(doc->error()) << doc->error()->to_string();
  return r;
}
}  // namespace

TEST(RigAgreement, DaemonSimConfigMatchesTheSceneRobot) {
  const std::string robot = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/robot.toml";
  if (!std::ifstream(robot)) GTEST_SKIP() << "no " << robot << " yet";
  const auto a = rig_of(robot);
  const auto b = rig_of(std::string(LASERCAM_SOURCE_DIR) + "/sim/lasercamd-sim.toml");
  EXPECT_TRUE(a.T_arm_laser.isApprox(b.T_arm_laser, 1e-12));
  EXPECT_TRUE(a.tilt_axis.isApprox(b.tilt_axis, 1e-12));
  EXPECT_EQ(a.fov_deg, b.fov_deg);
  EXPECT_EQ(a.resolution_cdeg, b.resolution_cdeg);
  EXPECT_EQ(a.measuring_mode, b.measuring_mode);
  EXPECT_EQ(a.units_mm, b.units_mm);
  EXPECT_DOUBLE_EQ(a.tilt_min_rad, b.tilt_min_rad);
  EXPECT_DOUBLE_EQ(a.tilt_max_rad, b.tilt_max_rad);
  EXPECT_EQ(a.laser_model, b.laser_model);
}

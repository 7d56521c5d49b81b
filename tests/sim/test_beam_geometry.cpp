// The simulator's own beam geometry (sim/include/lasercam/sim/beam_geometry.hpp) and the one
// the daemon and the workstation use (common/: Rig::T_base_arm, scan_geometry,
// Rig::arm_point), both held against numbers worked out by hand (issue 16): a sign or timing
// error in either shows here instead of hiding in the simulator's truth.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "lasercam/rig.hpp"
#include "lasercam/sim/beam_geometry.hpp"

namespace {
namespace sim = lasercam::sim;
using lasercam::deg_to_rad;
using lasercam::Isometry;

// ---------------------------------------------------------------------------------------
// The hand-worked beam. The laser 10 cm above the tilt axis, level on the arm
// (T_arm_laser: translation [0, 0, 0.1], no rotation); tilt axis +y; tilt +10 degrees; the
// beam 30 degrees to the left (laser +y side) at 2 m. In the 180 degree / 0.5 degree scan that
// is beam (30 + 90) / 0.5 = 240.
//
// Laser frame:  p_laser = (2 cos 30, 2 sin 30, 0) = (1.73205081, 1.00000000, 0)
// Arm frame:    p_arm = p_laser + (0, 0, 0.1)      = (1.73205081, 1.00000000, 0.1)
// Base frame:   a right-handed turn by +10 degrees about +y,
//                   [  cos 10   0   sin 10 ]
//               R = [    0      1     0    ],   cos 10 = 0.98480775, sin 10 = 0.17364818
//                   [ -sin 10   0   cos 10 ]
//   x =  0.98480775 * 1.73205081 + 0.17364818 * 0.1 = 1.70573706 + 0.01736482 =  1.72310188
//   y =  1.00000000
//   z = -0.17364818 * 1.73205081 + 0.98480775 * 0.1 = -0.30076747 + 0.09848078 = -0.20228669
// z < 0: a positive tilt pitches the arm (and a forward beam) DOWN, as robot.toml says.
const Eigen::Vector3d kHandPointBase(1.72310188, 1.00000000, -0.20228669);
constexpr double kHandTol = 2e-8;  // the numbers above carry 8 decimals
constexpr int kBeam30Left = 240;

// Beam times (the mirror turns at 75 Hz, one revolution 1/75 s = 0.0133333 s, sweeping the
// beams of one revolution 1 degree apart: 1 degree = (1/75) / 360 s = 1/27000 s):
// - beam 7 of a 0.5 degree scan: odd, so swept in the second revolution (beams 1, 3, 5, 7, ..),
//   3 degrees after that revolution's first beam (beam 1):
//     t = 1/75 + 3/27000 = 360/27000 + 3/27000 = 363/27000 = 0.0134444444 s
// - beam 240 of a 0.5 degree scan: even, first revolution, 120 degrees after beam 0:
//     t = 120/27000 = 0.0044444444 s
// - beam 7 of a 0.25 degree scan (100 degrees): revolution 7 mod 4 = 3, whose first beam is
//   beam 3; beam 7 is 4 beams * 0.25 = 1 degree after it:
//     t = 3/75 + 1/27000 = 1080/27000 + 1/27000 = 1081/27000 = 0.0400370370 s
// - beam 7 of a 1 degree scan: one revolution, 7 degrees after beam 0: 7/27000 = 0.000259259 s
// - the 180 / 0.5 scan ends with the second revolution's last beam, 359 (the first
//   revolution's last, 360, comes 180 degrees after beam 0, half a revolution in):
//     t = 1/75 + (359 - 1) * 0.5/27000 = 360/27000 + 179/27000 = 539/27000 = 0.0199629630 s
constexpr double kTimeTol = 1e-10;

}  // namespace

TEST(BeamGeometry, SimulatorPointMatchesTheHandWorkedExample) {
  const auto g = sim::SickSweep::make(180, 50);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->nbeams(), 361);
  EXPECT_NEAR(g->angle_rad(kBeam30Left), deg_to_rad(30.0), 1e-15);
  Isometry T_arm_laser = Isometry::Identity();
  T_arm_laser.translation() = Eigen::Vector3d(0, 0, 0.1);
  const Isometry T_base_laser =
      sim::laser_in_world(Isometry::Identity(), Eigen::Vector3d::UnitY(), deg_to_rad(10.0), T_arm_laser);
  const Eigen::Vector3d p = T_base_laser * sim::beam_point(g->angle_rad(kBeam30Left), 2.0);
  EXPECT_NEAR(p.x(), kHandPointBase.x(), kHandTol);
  EXPECT_NEAR(p.y(), kHandPointBase.y(), kHandTol);
  EXPECT_NEAR(p.z(), kHandPointBase.z(), kHandTol);
  // The laser itself: 0.1 m up the arm, swung forward by the downward pitch.
  EXPECT_NEAR(T_base_laser.translation().x(), 0.1 * 0.17364818, kHandTol);
  EXPECT_NEAR(T_base_laser.translation().z(), 0.1 * 0.98480775, kHandTol);
}

TEST(BeamGeometry, CommonPointMatchesTheHandWorkedExample) {
  const auto g = lasercam::scan_geometry(180, 50);
  ASSERT_TRUE(g) << g.error().message;
  EXPECT_EQ(g->nbeams, 361);
  EXPECT_NEAR(g->angle_rad(kBeam30Left), deg_to_rad(30.0), 1e-15);
  lasercam::Rig rig;
  rig.T_arm_laser = Isometry::Identity();
  rig.T_arm_laser.translation() = Eigen::Vector3d(0, 0, 0.1);
  rig.tilt_axis = Eigen::Vector3d::UnitY();
  const Eigen::Vector3d p = rig.T_base_arm(deg_to_rad(10.0)) * rig.arm_point(*g, kBeam30Left, 2.0);
  EXPECT_NEAR(p.x(), kHandPointBase.x(), kHandTol);
  EXPECT_NEAR(p.y(), kHandPointBase.y(), kHandTol);
  EXPECT_NEAR(p.z(), kHandPointBase.z(), kHandTol);
}

TEST(BeamGeometry, SimulatorBeamTimesMatchTheHandWorkedExample) {
  const auto half = sim::SickSweep::make(180, 50);
  const auto quarter = sim::SickSweep::make(100, 25);
  const auto whole = sim::SickSweep::make(180, 100);
  ASSERT_TRUE(half && quarter && whole);
  EXPECT_NEAR(half->time_s(7), 363.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->time_s(7), 0.0134444444, 1e-10);
  EXPECT_NEAR(half->time_s(kBeam30Left), 120.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(quarter->time_s(7), 1081.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(whole->time_s(7), 7.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->duration_s(), 539.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->period_s(), 2.0 / 75.0, kTimeTol);
  EXPECT_NEAR(quarter->period_s(), 4.0 / 75.0, kTimeTol);
  EXPECT_EQ(half->revolutions(), 2);
  EXPECT_EQ(quarter->revolutions(), 4);
  EXPECT_EQ(quarter->nbeams(), 401);
  EXPECT_EQ(whole->nbeams(), 181);
  // Beam 7 of the 0.5 degree scan: -90 + 7 * 0.5 = -86.5 degrees (to the right).
  EXPECT_NEAR(half->angle_rad(7), deg_to_rad(-86.5), 1e-15);
  EXPECT_NEAR(quarter->angle_rad(0), deg_to_rad(-50.0), 1e-15);
  EXPECT_NEAR(quarter->angle_rad(400), deg_to_rad(50.0), 1e-15);
}

TEST(BeamGeometry, CommonBeamTimesMatchTheHandWorkedExample) {
  const auto half = lasercam::scan_geometry(180, 50);
  const auto quarter = lasercam::scan_geometry(100, 25);
  const auto whole = lasercam::scan_geometry(180, 100);
  ASSERT_TRUE(half && quarter && whole);
  EXPECT_NEAR(half->beam_time_s(7), 363.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->beam_time_s(kBeam30Left), 120.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(quarter->beam_time_s(7), 1081.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(whole->beam_time_s(7), 7.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->duration_s(), 539.0 / 27000.0, kTimeTol);
  EXPECT_NEAR(half->scan_period_s(), 2.0 / 75.0, kTimeTol);
  EXPECT_NEAR(half->angle_rad(7), deg_to_rad(-86.5), 1e-15);
}

// Every variant: both agree on every beam (angle and time), so the workstation's reading of
// LASER_SCAN's timing fields is the mirror the simulator casts with.
TEST(BeamGeometry, SimulatorAndCommonAgreeOnEveryVariant) {
  for (const auto& [fov, res] : {std::pair{100, 25}, {100, 50}, {100, 100}, {180, 50}, {180, 100}}) {
    const auto s = sim::SickSweep::make(fov, res);
    const auto c = lasercam::scan_geometry(fov, res);
    ASSERT_TRUE(s && c) << fov << "/" << res;
    ASSERT_EQ(s->nbeams(), c->nbeams);
    for (int j = 0; j < s->nbeams(); ++j) {
      ASSERT_NEAR(s->angle_rad(j), c->angle_rad(j), 1e-13) << fov << "/" << res << " beam " << j;
      ASSERT_NEAR(s->time_s(j), c->beam_time_s(j), 1e-13) << fov << "/" << res << " beam " << j;
    }
    EXPECT_NEAR(s->duration_s(), c->duration_s(), 1e-13);
    EXPECT_NEAR(s->period_s(), c->scan_period_s(), 1e-13);
  }
  for (const auto& [fov, res] : {std::pair{180, 25}, {90, 50}, {180, 33}}) {
    EXPECT_FALSE(sim::SickSweep::make(fov, res)) << fov << "/" << res;
    EXPECT_FALSE(lasercam::scan_geometry(fov, res)) << fov << "/" << res;
  }
}

// The rotation about an axis against Eigen's AngleAxis (an independent oracle) on random
// axes, and the sign on the hand-worked axis: +10 degrees about +y turns +x down.
TEST(BeamGeometry, RotationAboutAnAxis) {
  const Eigen::Vector3d x_turned = sim::rotation_about(Eigen::Vector3d::UnitY(), deg_to_rad(10.0)) *
                                   Eigen::Vector3d::UnitX();
  EXPECT_NEAR(x_turned.x(), 0.98480775, kHandTol);
  EXPECT_NEAR(x_turned.z(), -0.17364818, kHandTol);
  std::mt19937_64 rng(16);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d axis = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const double angle = 2.0 * n(rng);
    const Eigen::Matrix3d R = sim::rotation_about(axis, angle);
    const Eigen::Matrix3d E = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    EXPECT_LT((R - E).cwiseAbs().maxCoeff(), 1e-14) << k;
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-14);
  }
  // An axis given unnormalised is normalised by arm_in_base.
  EXPECT_LT((sim::arm_in_base(Eigen::Vector3d(0, 3, 0), 0.3).linear() -
             sim::rotation_about(Eigen::Vector3d::UnitY(), 0.3)).cwiseAbs().maxCoeff(), 1e-15);
}

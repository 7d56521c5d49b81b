// The [odometry] table and the drift model (docs/odometry.md): errors name the key, the
// model is deterministic given its seed, exact without drift, and its covariance is what the
// drift really is (checked over many seeds against the truth).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <Eigen/Geometry>

#include "lasercam/sim/odometry.hpp"
#include "lasercam/sim/scene.hpp"

namespace {
namespace sim = lasercam::sim;
const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";

std::string scene_text(const std::string& odometry) {
  return "rig = \"robot.toml\"\n" + odometry +
         "\n[[pose]]\ntranslation = [0, 0, 0.8]\n[[pose]]\ntranslation = [2, 0, 0.8]\n"
         "rpy_deg = [0, 0, 10]\n[[plane]]\ncenter = [5, 0, 1]\nnormal = [-1, 0, 0]\nsize = [4, 2]\n";
}

// Left error of an estimate against the truth: E = T_est * T_true^-1 ~ Exp([rho; phi]).
Eigen::Matrix<double, 6, 1> left_error(const lasercam::Isometry& est, const lasercam::Isometry& truth) {
  const lasercam::Isometry E = est * truth.inverse();
  const Eigen::AngleAxisd aa(E.linear());
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = E.translation();
  e.tail<3>() = aa.angle() * aa.axis();
  return e;
}
}  // namespace

TEST(Odometry, TableIsReadWithDefaultsAndErrorsNameTheKey) {
  auto none = sim::parse_scene(scene_text(""), "t.toml", kScenes);
  ASSERT_TRUE(none) << none.error().message;
  EXPECT_FALSE(none->odometry);

  auto s = sim::parse_scene(scene_text("seed = 5\n[odometry]\ndrift_translation = 0.03\n"), "t.toml", kScenes);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->odometry);
  EXPECT_DOUBLE_EQ(s->odometry->rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(s->odometry->drift_translation, 0.03);
  EXPECT_EQ(s->odometry->seed, 5u);  // the scene's seed by default
  EXPECT_EQ(s->odometry->frame, "odom");

  auto bad = sim::parse_scene(scene_text("[odometry]\ndrift_translation = 0.7\n"), "t.toml", kScenes);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("t.toml:3"), std::string::npos) << bad.error().message;
  EXPECT_NE(bad.error().message.find("odometry.drift_translation"), std::string::npos) << bad.error().message;
  auto typo = sim::parse_scene(scene_text("[odometry]\nrate = 5\n"), "t.toml", kScenes);
  ASSERT_FALSE(typo);
  EXPECT_NE(typo.error().message.find("odometry.rate"), std::string::npos) << typo.error().message;
  auto rate = sim::parse_scene(scene_text("[odometry]\nrate_hz = 0\n"), "t.toml", kScenes);
  ASSERT_FALSE(rate);
  EXPECT_NE(rate.error().message.find("odometry.rate_hz"), std::string::npos) << rate.error().message;
}

TEST(Odometry, ExactWithoutDriftAndDeterministicWithIt) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->odometry);
  sim::OdometryModel exact = *s->odometry;
  exact.drift_translation = 0.0;
  exact.drift_yaw_rad_per_m = 0.0;
  exact.noise_m = 0.0;
  exact.noise_rad = 0.0;
  sim::OdometrySimulator ideal(*s, exact);
  const auto T0_inv = s->poses.front().T_world_base.inverse();
  for (int k = 0; k < ideal.poses(); ++k) {
    const auto truth = T0_inv * s->poses[static_cast<std::size_t>(k)].T_world_base;
    EXPECT_LT(left_error(ideal.sample(k).T_odom_base, truth).norm(), 1e-9) << k;
    EXPECT_LT(ideal.drifted(k).covariance.norm(), 1e-15);
  }
  sim::OdometrySimulator a(*s, *s->odometry), b(*s, *s->odometry);
  sim::OdometryModel other = *s->odometry;
  other.seed += 1;
  sim::OdometrySimulator c(*s, other);
  const int last = a.poses() - 1;
  EXPECT_TRUE(a.drifted(last).T_odom_base.isApprox(b.drifted(last).T_odom_base, 0.0));
  EXPECT_TRUE(a.sample(3).T_odom_base.isApprox(b.sample(3).T_odom_base, 0.0));
  EXPECT_GT((a.drifted(last).T_odom_base.translation() - c.drifted(last).T_odom_base.translation()).norm(), 1e-4);
  // The uncertainty only grows along the path.
  for (int k = 1; k < a.poses(); ++k) {
    EXPECT_GT(a.drifted(k).covariance.trace(), a.drifted(k - 1).covariance.trace()) << k;
  }
}

// Over many seeds the final pose's error is distributed as the covariance says: the mean
// squared Mahalanobis distance over the planar axes (x, y, yaw) is 3.
TEST(Odometry, CovarianceMatchesTheDrift) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  sim::OdometryModel m = *s->odometry;
  m.noise_m = 0.0;
  m.noise_rad = 0.0;
  const auto T0_inv = s->poses.front().T_world_base.inverse();
  const int last = static_cast<int>(s->poses.size()) - 1;
  const auto truth = T0_inv * s->poses.back().T_world_base;
  constexpr int kRuns = 600;
  double sum_d2 = 0.0, sum_dist = 0.0;
  Eigen::Matrix3d predicted = Eigen::Matrix3d::Zero();
  for (int r = 0; r < kRuns; ++r) {
    m.seed = 1000 + static_cast<std::uint64_t>(r);
    sim::OdometrySimulator odo(*s, m);
    const auto& p = odo.drifted(last);
    const auto e6 = left_error(p.T_odom_base, truth);
    const Eigen::Vector3d e(e6[0], e6[1], e6[5]);
    Eigen::Matrix3d C;
    const int idx[3] = {0, 1, 5};
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) C(i, j) = p.covariance(idx[i], idx[j]);
    }
    predicted += C / kRuns;
    sum_d2 += e.dot(C.ldlt().solve(e));
    sum_dist += e.head<2>().norm();
  }
  const double mean_d2 = sum_d2 / kRuns;
  EXPECT_GT(mean_d2, 2.6);
  EXPECT_LT(mean_d2, 3.4);
  // 2 % drift over a ~50 m loop: the end is off by a metre or so, not centimetres.
  EXPECT_GT(sum_dist / kRuns, 0.3);
  EXPECT_LT(sum_dist / kRuns, 4.0);
  EXPECT_GT(std::sqrt(predicted(2, 2)), lasercam::deg_to_rad(1.0));
}

// A message's white noise is the robot's jitter: in the base frame, the same few millimetres
// far from the odometry's origin as near it (it used to be applied in the odometry frame,
// where 0.1 degree moved a reading 26 m out by 4.5 cm), and the covariance it adds is that
// noise moved into the odometry frame.
TEST(Odometry, MessagesAddWhiteNoiseInTheBaseFrameAndItsCovariance) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  sim::OdometrySimulator odo(*s, *s->odometry);
  const int far = static_cast<int>(s->poses.size()) / 2;  // the far side of the loop
  const auto& base = odo.drifted(far);
  ASSERT_GT(base.T_odom_base.translation().norm(), 10.0);
  const Eigen::Matrix<double, 6, 6> A = sim::adjoint(base.T_odom_base);
  double sum_body = 0.0, sum_position = 0.0, sum_d2 = 0.0;
  constexpr int kN = 2000;
  for (int i = 0; i < kN; ++i) {
    const auto p = odo.sample(far);
    // Right error: base^-1 p, the jitter in the base frame.
    const lasercam::Isometry R = base.T_odom_base.inverse() * p.T_odom_base;
    sum_body += R.translation().x() * R.translation().x();
    sum_position += (p.T_odom_base.translation() - base.T_odom_base.translation()).squaredNorm();
    // The covariance added is the noise seen from the odometry frame; the error is consistent with it.
    const Eigen::Matrix<double, 6, 6> added = p.covariance - base.covariance;
    Eigen::Matrix<double, 6, 6> noise = Eigen::Matrix<double, 6, 6>::Zero();
    noise.diagonal() << Eigen::Vector3d::Constant(std::pow(s->odometry->noise_m, 2)),
        Eigen::Vector3d::Constant(std::pow(s->odometry->noise_rad, 2));
    EXPECT_LT((added - A * noise * A.transpose()).norm(), 1e-12);
    const auto e = left_error(p.T_odom_base, base.T_odom_base);
    sum_d2 += e.dot(added.ldlt().solve(e));
  }
  EXPECT_NEAR(std::sqrt(sum_body / kN), s->odometry->noise_m, 0.1 * s->odometry->noise_m);
  // The position jitters by the noise, not by the rotation noise times the distance out
  // (3 x noise_m^2 expected; 0.1 degree at 10 m alone would be 17 mm).
  EXPECT_LT(std::sqrt(sum_position / kN), 2.0 * std::sqrt(3.0) * s->odometry->noise_m);
  // Squared Mahalanobis over 6 dimensions averages 6.
  EXPECT_NEAR(sum_d2 / kN, 6.0, 0.6);
}

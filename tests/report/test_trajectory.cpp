#include "lasercam/ws/trajectory.hpp"

#include <cstdio>
#include <fstream>

#include <gtest/gtest.h>

#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {

Trajectory square_path() {
  Trajectory t;
  for (int i = 0; i < 6; ++i) {
    StampedPose p;
    p.t_s = 100.0 + i;
    p.T = make_transform_rpy(0, 0, deg_to_rad(15.0 * i), Eigen::Vector3d(i * 1.0, i * 0.5, 0));
    t.push_back(p);
  }
  return t;
}

TEST(Trajectory, TumRoundTrip) {
  const std::string path = (::lasercam::test::scratch_dir("trajectory") / "traj.tum").string();
  const Trajectory t = square_path();
  ASSERT_TRUE(write_tum(path, t));
  auto back = read_tum(path);
  ASSERT_TRUE(back) << back.error().message;
  ASSERT_EQ(back->size(), t.size());
  for (std::size_t i = 0; i < t.size(); ++i) {
    EXPECT_NEAR((*back)[i].t_s, t[i].t_s, 1e-6);
    EXPECT_TRUE((*back)[i].T.isApprox(t[i].T, 1e-6));
  }
}

TEST(Trajectory, BadLinesNameFileAndLine) {
  const std::string path = (::lasercam::test::scratch_dir("trajectory") / "bad.tum").string();
  std::ofstream(path) << "# header\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n";
  auto r = read_tum(path);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("bad.tum:3"), std::string::npos) << r.error().message;
  std::ofstream(path) << "1 0 0 0 0 0 0 2\n";
  auto q = read_tum(path);
  ASSERT_FALSE(q);
  EXPECT_NE(q.error().message.find("unit length"), std::string::npos);
}

TEST(Trajectory, ErrorsAgainstAReference) {
  const Trajectory truth = square_path();
  // Identical up to a different map frame: no error.
  Trajectory same = truth;
  const Isometry G = make_transform_rpy(0.1, 0.2, 0.3, Eigen::Vector3d(5, -2, 1));
  for (auto& p : same) p.T = G * p.T;
  auto e0 = compare_trajectories(same, truth);
  ASSERT_TRUE(e0);
  EXPECT_EQ(e0->matched, 6);
  EXPECT_LT(e0->ate_rmse_m, 1e-9);
  EXPECT_LT(e0->rpe_trans_max_m, 1e-9);

  // One relative step off by 3 cm along x and 0.5 degree of yaw.
  Trajectory drift = truth;
  const Isometry bump = make_transform_rpy(0, 0, deg_to_rad(0.5), Eigen::Vector3d(0.03, 0, 0));
  for (std::size_t i = 3; i < drift.size(); ++i) {
    drift[i].T = truth[3].T * bump * truth[3].T.inverse() * truth[i].T;
  }
  auto e = compare_trajectories(drift, truth);
  ASSERT_TRUE(e);
  ASSERT_EQ(e->rpe.size(), 5u);
  EXPECT_NEAR(e->rpe[2].translation_m, 0.03, 1e-9);
  EXPECT_NEAR(e->rpe[2].rotation_deg, 0.5, 1e-9);
  EXPECT_LT(e->rpe[1].translation_m, 1e-9);
  EXPECT_LT(e->rpe[3].translation_m, 1e-9);
  EXPECT_GT(e->ate_rmse_m, 0.01);
  EXPECT_LE(e->ate_aligned_rmse_m, e->ate_rmse_m + 1e-12);

  // A sensor turned 0.3 degree about the vertical on the robot: each estimated pose is the
  // true one seen through that turn (X T X^-1), so every position is turned about the first
  // pose. In the first pose's frame that is an error that grows with the distance; the
  // aligned ATE removes it and the alignment says by how much it turned.
  Trajectory turned = truth;
  const Isometry X = make_transform_rpy(0, 0, deg_to_rad(0.3), Eigen::Vector3d(0, 0, 0.1));
  for (auto& p : turned) p.T = X * (truth.front().T.inverse() * p.T) * X.inverse();
  auto t = compare_trajectories(turned, truth);
  ASSERT_TRUE(t);
  EXPECT_GT(t->ate_rmse_m, 0.005);
  EXPECT_LT(t->ate_aligned_rmse_m, 1e-6);
  EXPECT_NEAR(t->alignment_yaw_deg, -0.3, 1e-6);

  Trajectory late = truth;
  for (auto& p : late) p.t_s += 10.0;
  EXPECT_FALSE(compare_trajectories(late, truth));
}

}  // namespace
}  // namespace lasercam::ws

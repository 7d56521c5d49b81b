#include "lasercam/transform.hpp"

#include <gtest/gtest.h>

namespace lasercam {
namespace {

TEST(Transform, ComposesByFrameNames) {
  const Isometry T_arm_laser = make_transform_rpy(0, 0, 0, Eigen::Vector3d(0, 0, 0.1));
  const Isometry T_base_arm = tilt_transform(Eigen::Vector3d::UnitY(), deg_to_rad(90));
  const Eigen::Vector3d p_laser(1, 0, 0);
  const Eigen::Vector3d p_base = T_base_arm * T_arm_laser * p_laser;
  // Rotating (1, 0, 0.1) by +90 degrees about y gives (0.1, 0, -1).
  EXPECT_NEAR(p_base.x(), 0.1, 1e-12);
  EXPECT_NEAR(p_base.y(), 0.0, 1e-12);
  EXPECT_NEAR(p_base.z(), -1.0, 1e-12);
}

TEST(Transform, RowMajorRoundTripAndRigidity) {
  const Isometry T = make_transform_rpy(0.1, -0.2, 0.3, Eigen::Vector3d(1, 2, 3));
  const auto m = transform_to_row_major(T);
  EXPECT_EQ(m[3], 1.0);
  EXPECT_EQ(m[7], 2.0);
  const Isometry back = transform_from_row_major(m.data());
  EXPECT_TRUE(back.isApprox(T));
  EXPECT_TRUE(is_rigid(back.matrix()));
  Eigen::Matrix4d scaled = T.matrix();
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_FALSE(is_rigid(scaled));
}

TEST(Transform, ErrorsBetweenTransforms) {
  const Isometry A = Isometry::Identity();
  const Isometry B = make_transform_rpy(0, 0, deg_to_rad(2), Eigen::Vector3d(0.03, 0.04, 0));
  EXPECT_NEAR(rad_to_deg(rotation_angle_between(A, B)), 2.0, 1e-9);
  EXPECT_NEAR(translation_between(A, B), 0.05, 1e-12);
}

}  // namespace
}  // namespace lasercam

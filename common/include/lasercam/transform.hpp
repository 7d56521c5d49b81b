// Rigid transforms named by frames: T_a_b maps points in frame b into frame a, so
// T_a_c = T_a_b * T_b_c and p_a = T_a_b * p_b. Frames are those of docs/ARCHITECTURE.md:
// laser, arm, base, camera, map.
#pragma once

#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Geometry>

namespace lasercam {

using Isometry = Eigen::Isometry3d;

[[nodiscard]] inline double deg_to_rad(double deg) { return deg * std::numbers::pi / 180.0; }
[[nodiscard]] inline double rad_to_deg(double rad) { return rad * 180.0 / std::numbers::pi; }

// From rotation and translation.
[[nodiscard]] inline Isometry make_transform(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Isometry T = Isometry::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

// From roll, pitch, yaw (radians, applied as Rz(yaw) * Ry(pitch) * Rx(roll)) and translation.
[[nodiscard]] inline Isometry make_transform_rpy(double roll, double pitch, double yaw,
                                                 const Eigen::Vector3d& t) {
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  return make_transform(R, t);
}

// A row-major 4x4 (as in rig_t and calibration files) to a transform. The bottom row is
// not checked here; callers that read outside input validate it (see is_rigid()).
[[nodiscard]] inline Isometry transform_from_row_major(const double* m16) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) M(r, c) = m16[r * 4 + c];
  }
  Isometry T;
  T.matrix() = M;
  return T;
}

[[nodiscard]] inline std::array<double, 16> transform_to_row_major(const Isometry& T) {
  std::array<double, 16> m{};
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m[r * 4 + c] = T.matrix()(r, c);
  }
  return m;
}

// True when M is a rigid transform: orthonormal rotation with det +1 and bottom row 0 0 0 1.
[[nodiscard]] inline bool is_rigid(const Eigen::Matrix4d& M, double tol = 1e-6) {
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  return (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < tol &&
         std::abs(R.determinant() - 1.0) < tol &&
         (M.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).norm() < tol;
}

// T_base_arm(phi): the tilt unit rotates the arm about `axis` (unit, in the base frame, through
// the base origin) by the tilt angle phi (radians).
[[nodiscard]] inline Isometry tilt_transform(const Eigen::Vector3d& axis, double phi_rad) {
  Isometry T = Isometry::Identity();
  T.linear() = Eigen::AngleAxisd(phi_rad, axis.normalized()).toRotationMatrix();
  return T;
}

// Angle of the rotation between two transforms, radians.
[[nodiscard]] inline double rotation_angle_between(const Isometry& A, const Isometry& B) {
  const Eigen::AngleAxisd aa(A.linear().transpose() * B.linear());
  return std::abs(aa.angle());
}

// Distance between the translations of two transforms (same units as the transforms).
[[nodiscard]] inline double translation_between(const Isometry& A, const Isometry& B) {
  return (A.translation() - B.translation()).norm();
}

}  // namespace lasercam

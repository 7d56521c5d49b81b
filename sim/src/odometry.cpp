#include "lasercam/sim/odometry.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

namespace lasercam::sim {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

// The rotation of a small rotation vector (exact: angle-axis).
Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

}  // namespace

Matrix6 adjoint(const Isometry& T) {
  Matrix6 A = Matrix6::Zero();
  const Eigen::Matrix3d R = T.linear();
  A.topLeftCorner<3, 3>() = R;
  A.topRightCorner<3, 3>() = skew(T.translation()) * R;
  A.bottomRightCorner<3, 3>() = R;
  return A;
}

OdometrySimulator::OdometrySimulator(const Scene& scene, const OdometryModel& model)
    : model_(model), noise_rng_(model.seed * 0x9E3779B97F4A7C15ull + 0x0D0Bu) {
  std::mt19937_64 rng(model.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  OdometryPose cur;
  drifted_.push_back(cur);
  for (std::size_t k = 1; k < scene.poses.size(); ++k) {
    const Isometry D = scene.poses[k - 1].T_world_base.inverse() * scene.poses[k].T_world_base;
    const Eigen::Vector3d t = D.translation();
    const double L = t.norm();
    const Eigen::AngleAxisd turn(D.linear());
    const double theta = std::abs(turn.angle());
    const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d zxt = z.cross(t);
    const Eigen::Vector3d n = zxt.norm() > 1e-12 ? Eigen::Vector3d(zxt.normalized()) : Eigen::Vector3d::Zero();
    const double sd_s = model_.drift_translation;
    const double sd_l = model_.drift_translation * L;
    const double sd_psi = std::hypot(model_.drift_yaw_rad_per_m * L, model_.drift_translation * theta);
    // Always three draws per step, so that the steps' errors do not depend on which are zero.
    const double s = sd_s * unit(rng);
    const double l = sd_l * unit(rng);
    const double psi = sd_psi * unit(rng);
    Isometry D_odo = Isometry::Identity();
    D_odo.translation() = (1.0 + s) * t + l * n;
    D_odo.linear() = Eigen::AngleAxisd(psi, z).toRotationMatrix() * D.linear();
    // First order: E = D_odo D^-1 ~ Exp([rho; phi]) in frame k-1 with
    // rho = t_D s + n l - (z x t_D) psi, phi = z psi.
    Eigen::Matrix<double, 6, 3> J = Eigen::Matrix<double, 6, 3>::Zero();
    J.block<3, 1>(0, 0) = t;
    J.block<3, 1>(0, 1) = n;
    J.block<3, 1>(0, 2) = -zxt;
    J.block<3, 1>(3, 2) = z;
    const Eigen::Vector3d var(sd_s * sd_s, sd_l * sd_l, sd_psi * sd_psi);
    const Matrix6 step_cov = J * var.asDiagonal() * J.transpose();
    const Matrix6 A = adjoint(cur.T_odom_base);
    cur.covariance += A * step_cov * A.transpose();
    cur.T_odom_base = cur.T_odom_base * D_odo;
    drifted_.push_back(cur);
  }
}

const OdometryPose& OdometrySimulator::drifted(int k) const {
  k = std::clamp(k, 0, static_cast<int>(drifted_.size()) - 1);
  return drifted_[static_cast<std::size_t>(k)];
}

OdometryPose OdometrySimulator::sample(int k) {
  OdometryPose p = drifted(k);
  std::normal_distribution<double> unit(0.0, 1.0);
  Eigen::Vector3d dp, dw;
  for (int i = 0; i < 3; ++i) dp[i] = model_.noise_m * unit(noise_rng_);
  for (int i = 0; i < 3; ++i) dw[i] = model_.noise_rad * unit(noise_rng_);
  // In the base frame (a right perturbation, T Exp([dp; dw])): a reading jitters about the
  // robot, by the same few millimetres wherever it is. (Applied on the left, in the
  // odometry frame, a tenth of a degree would move a reading 26 m from the origin by 4.5 cm.)
  // Its covariance, carried on the left in the odometry frame: Ad(T) diag(noise) Ad(T)^T.
  Isometry N = Isometry::Identity();
  N.linear() = exp_so3(dw);
  N.translation() = dp;
  Matrix6 noise = Matrix6::Zero();
  for (int i = 0; i < 3; ++i) {
    noise(i, i) = model_.noise_m * model_.noise_m;
    noise(i + 3, i + 3) = model_.noise_rad * model_.noise_rad;
  }
  const Matrix6 A = adjoint(p.T_odom_base);
  p.covariance += A * noise * A.transpose();
  p.T_odom_base = p.T_odom_base * N;
  return p;
}

}  // namespace lasercam::sim

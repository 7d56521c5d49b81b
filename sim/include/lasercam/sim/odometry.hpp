// Simulated wheel odometry (docs/odometry.md): the scene's poses seen through an odometry
// that drifts. Pure and deterministic given the model's seed.
//
// The odometry frame is the first pose's base frame (the frame of poses.tum), so that
// T_odom_base(0) = I. For each switch from pose k-1 to pose k the true increment
// D = T_world_base(k-1)^-1 T_world_base(k) (length L, turn theta) is measured as
//   t_odo = (1 + s) t_D + l n,   R_odo = Rz(psi) R_D,   n = unit(z x t_D)
// with s ~ N(0, drift_translation), l ~ N(0, drift_translation * L),
// psi ~ N(0, sqrt((drift_yaw * L)^2 + (drift_translation * theta)^2)), and
// T_odom_base(k) = T_odom_base(k-1) * D_odo. The covariance is carried on the left tangent
// [x y z rx ry rz] in the odometry frame: each increment's error E = D_odo D^-1 (a left
// perturbation in frame k-1) has covariance J diag(s, l, psi) J^T to first order, moved
// into the odometry frame by the adjoint of T_odom_base(k-1) and added (a random walk).
// A published message adds white noise (noise_m, noise_rad per axis) in the base frame,
// T_odom_base Exp([dp; dw]), and its covariance moved to the left, Ad(T) diag Ad(T)^T.
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "lasercam/sim/scene.hpp"

namespace lasercam::sim {

using Matrix6 = Eigen::Matrix<double, 6, 6>;

struct OdometryPose {
  Isometry T_odom_base = Isometry::Identity();
  Matrix6 covariance = Matrix6::Zero();  // row-major when flattened; [x y z rx ry rz]
};

// The adjoint of T for left perturbations ordered [translation; rotation]:
// Exp(Ad_T xi) T = T Exp(xi).
Matrix6 adjoint(const Isometry& T);

class OdometrySimulator {
 public:
  // The drifted pose of each of the scene's poses, drawn once from model.seed.
  OdometrySimulator(const Scene& scene, const OdometryModel& model);

  [[nodiscard]] const OdometryModel& model() const { return model_; }
  [[nodiscard]] int poses() const { return static_cast<int>(drifted_.size()); }
  // The drifted pose of scene pose k (clamped), without the per-message noise.
  [[nodiscard]] const OdometryPose& drifted(int k) const;
  // One message's pose at scene pose k: drifted(k) with fresh white noise (advances the
  // noise stream, which is seeded from model.seed too).
  [[nodiscard]] OdometryPose sample(int k);

 private:
  OdometryModel model_;
  std::vector<OdometryPose> drifted_;
  std::mt19937_64 noise_rng_;
};

}  // namespace lasercam::sim

// Odometry at the sweeps: the robot's own estimate of its motion (ODOMETRY, docs/odometry.md),
// one reading per sweep, as the map graph takes it for its motion prior.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::ws {

// The base in the odometry frame, with the covariance of that pose (tangent [x y z rx ry rz],
// a left perturbation in the odometry frame), as ODOMETRY carries it.
struct OdometryPose {
  Eigen::Isometry3d T_odom_base = Eigen::Isometry3d::Identity();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Identity() * 1e-6;
  // This pose's own error, shared with no other reading (same tangent and frame as
  // covariance): a difference of two readings' accumulated covariances leaves it out. Zero
  // when unknown.
  Eigen::Matrix<double, 6, 6> reading_noise = Eigen::Matrix<double, 6, 6>::Zero();
  int readings = 1;  // how many readings were averaged into the pose
};

// For each sweep, the robot's pose while it stood for the sweep:
// - with at least `min_readings` readings inside the sweep, their mean (about the one at the
//   sweep's middle, in the base frame), the covariance of the middle reading, and as
//   reading_noise the scatter of those readings (their jitter, in the base frame) over their
//   number, moved into the odometry frame;
// - else the last reading at or before the middle of the sweep, when one lies within
//   max_age_us of it, with no reading_noise;
// - else nullopt. Empty when the log has no ODOMETRY.
[[nodiscard]] std::vector<std::optional<OdometryPose>> odometry_at_sweeps(
    const Log& log, const std::vector<Sweep>& sweeps, std::int64_t max_age_us = 1000000, int min_readings = 3);

// The relative motion from reading a to reading b (b in a's base frame) and its covariance:
// the growth of the accumulated covariance (C_b - C_a, exact for a random-walk drift; made
// positive semi-definite) plus both readings' own noise, moved into a's base frame (left
// perturbation).
[[nodiscard]] OdometryPose odometry_between(const OdometryPose& a, const OdometryPose& b);

}  // namespace lasercam::ws

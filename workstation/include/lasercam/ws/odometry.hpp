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
};

// For each sweep, the last reading at or before the middle of the sweep, when one lies within
// max_age_us of it (nullopt otherwise). Empty when the log has no ODOMETRY.
[[nodiscard]] std::vector<std::optional<OdometryPose>> odometry_at_sweeps(
    const Log& log, const std::vector<Sweep>& sweeps, std::int64_t max_age_us = 1000000);

}  // namespace lasercam::ws

// odometry_t from a simulated odometry pose: the one conversion, shared by the real-time
// simulator (published over LCM) and the offline recorder (written to the log).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "lasercam/clock.hpp"
#include "lasercam/odometry_t.hpp"
#include "lasercam/sim/odometry.hpp"

namespace lasercam::sim {

inline lasercam::odometry_t odometry_message(const OdometryPose& p, Utime utime, std::int64_t seq,
                                             const std::string& frame) {
  lasercam::odometry_t m{};
  m.utime = utime;
  m.seq = seq;
  const Eigen::Vector3d t = p.T_odom_base.translation();
  for (int i = 0; i < 3; ++i) m.position[i] = t[i];
  Eigen::Quaterniond q(p.T_odom_base.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1.0;  // one of the two signs, always the same
  m.orientation[0] = q.w();
  m.orientation[1] = q.x();
  m.orientation[2] = q.y();
  m.orientation[3] = q.z();
  for (int r = 0; r < 6; ++r) {
    for (int c = 0; c < 6; ++c) m.covariance[r * 6 + c] = p.covariance(r, c);
  }
  m.frame = frame;
  return m;
}

}  // namespace lasercam::sim

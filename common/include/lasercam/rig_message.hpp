// The one conversion between the rig (rig.hpp) and its LCM message on LASERCAM_RIG (rig_t):
// the daemon publishes rig_message(config), the workstation reads rig_from_message(message).
// Header-only, so that common's library keeps no LCM dependency: whoever includes it links
// lasercam::lcmtypes (the daemon and the workstation do).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "lasercam/result.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/transform.hpp"

namespace lasercam {

// The message of a rig (utime left 0: the publisher stamps it).
[[nodiscard]] inline rig_t rig_message(const Rig& rig) {
  rig_t m{};
  const auto T = transform_to_row_major(rig.T_arm_laser);
  std::copy(T.begin(), T.end(), m.T_arm_laser);
  for (int i = 0; i < 3; ++i) m.tilt_axis[i] = rig.tilt_axis[i];
  m.fov_deg = static_cast<std::int16_t>(rig.fov_deg);
  m.resolution_cdeg = static_cast<std::int16_t>(rig.resolution_cdeg);
  m.measuring_mode = static_cast<std::int8_t>(rig.measuring_mode);
  m.units_mm = rig.units_mm ? 1 : 0;
  m.tilt_min_rad = static_cast<float>(rig.tilt_min_rad);
  m.tilt_max_rad = static_cast<float>(rig.tilt_max_rad);
  m.laser_model = rig.laser_model;
  m.encoder_offset_rad = static_cast<float>(rig.encoder_offset_rad);
  m.backlash_rad = static_cast<float>(rig.backlash_rad);
  return m;
}

// The rig a message describes, checked as a rig file is; errors name the field.
[[nodiscard]] inline Result<Rig> rig_from_message(const rig_t& m) {
  Rig r;
  Eigen::Matrix4d M;
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m.T_arm_laser[i];
  if (!M.allFinite() || !is_rigid(M, 1e-4))
    return fail("LASERCAM_RIG: field T_arm_laser is not a rigid transform");
  r.T_arm_laser.matrix() = M;
  const Eigen::Vector3d axis(m.tilt_axis[0], m.tilt_axis[1], m.tilt_axis[2]);
  if (!axis.allFinite() || axis.norm() < 1e-9) return fail("LASERCAM_RIG: field tilt_axis is zero");
  r.tilt_axis = axis.normalized();
  r.fov_deg = m.fov_deg;
  r.resolution_cdeg = m.resolution_cdeg;
  if (auto g = scan_geometry(r.fov_deg, r.resolution_cdeg); !g)
    return fail("LASERCAM_RIG: fields fov_deg/resolution_cdeg: ", g.error().message);
  r.measuring_mode = m.measuring_mode;
  r.units_mm = m.units_mm != 0;
  r.tilt_min_rad = m.tilt_min_rad;
  r.tilt_max_rad = m.tilt_max_rad;
  if (!std::isfinite(r.tilt_min_rad) || !std::isfinite(r.tilt_max_rad))
    return fail("LASERCAM_RIG: fields tilt_min_rad/tilt_max_rad are not finite");
  r.laser_model = m.laser_model;
  if (!std::isfinite(m.encoder_offset_rad) || std::abs(m.encoder_offset_rad) > deg_to_rad(10.0))
    return fail("LASERCAM_RIG: field encoder_offset_rad is not within +-10 degrees");
  if (!std::isfinite(m.backlash_rad) || m.backlash_rad < 0.0f || m.backlash_rad > deg_to_rad(5.0))
    return fail("LASERCAM_RIG: field backlash_rad is not within 0 to 5 degrees");
  r.encoder_offset_rad = m.encoder_offset_rad;
  r.backlash_rad = m.backlash_rad;
  return r;
}

}  // namespace lasercam

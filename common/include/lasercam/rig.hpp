// The rig: how the laser sits on the tilt unit, and the SICK scan geometry and beam timing.
// Shared by the daemon (its [rig] config, published as rig_t), the simulator (the scene's
// rig) and the workstation (sweep assembly).
//
// Frames (docs/ARCHITECTURE.md): laser (scan plane z = 0, x forward at the centre beam,
// y left), arm (T_arm_laser fixed), base (T_base_arm(phi) = rotation about tilt_axis by phi).
#pragma once

#include <string>

#include <Eigen/Core>

#include "lasercam/config.hpp"
#include "lasercam/result.hpp"
#include "lasercam/transform.hpp"

namespace lasercam {

// The LMS mirror turns at 75 Hz (reference: Timing).
inline constexpr double kSickRevolutionS = 1.0 / 75.0;

// Where beam j points and when the mirror swept it.
struct ScanGeometry {
  int nbeams = 0;
  double start_angle_rad = 0.0;  // beam 0 (rightmost), laser frame
  double step_rad = 0.0;         // angle between consecutive beams
  int interlace = 1;             // revolutions per scan: 1 (1 deg), 2 (0.5 deg), 4 (0.25 deg)
  double revolution_s = kSickRevolutionS;
  double beam_dt_s = 0.0;        // time between beams swept within one revolution

  [[nodiscard]] double angle_rad(int j) const { return start_angle_rad + j * step_rad; }
  // Seconds after beam 0 at which the mirror swept beam j.
  [[nodiscard]] double beam_time_s(int j) const {
    return (j % interlace) * revolution_s + (j / interlace) * beam_dt_s;
  }
  // Time from beam 0 to the last beam swept.
  [[nodiscard]] double duration_s() const;
  // The middle of the scan's time span (where the scan's tilt_mid is taken).
  [[nodiscard]] double mid_time_s() const { return 0.5 * duration_s(); }
  // Time between scans when the line is fast enough: interlace revolutions.
  [[nodiscard]] double scan_period_s() const { return interlace * revolution_s; }
};

// fov_deg 100 or 180, resolution_cdeg 25 (100 deg only), 50 or 100 (reference: 0x3B).
Result<ScanGeometry> scan_geometry(int fov_deg, int resolution_cdeg);

struct Rig {
  Isometry T_arm_laser = Isometry::Identity();
  Eigen::Vector3d tilt_axis = Eigen::Vector3d::UnitY();  // unit, base frame
  int fov_deg = 180;
  int resolution_cdeg = 50;
  int measuring_mode = 0x03;  // 16 m, 2 reflector bits: the paper's four intensity values
  bool units_mm = true;
  double tilt_min_rad = -0.6;  // nodding limits
  double tilt_max_rad = 0.3;
  std::string laser_model = "LMS200";
  // The tilt unit's own errors (docs/rig-calibration.md). The PowerCube reports
  //   reported = phi + encoder_offset_rad + s * backlash_rad / 2
  // for the arm's true angle phi, where s = +1 when its last motion was towards positive
  // angles and -1 towards negative ones (the gears' play: the arm trails the motor by half
  // the backlash each way). Both are zero on a nominal rig.
  double encoder_offset_rad = 0.0;
  double backlash_rad = 0.0;

  // The arm's true angle for a reported one, the last motion having been in `direction`
  // (+1 towards positive angles, -1 towards negative, 0 unknown: no backlash term).
  [[nodiscard]] double arm_angle(double reported_rad, int direction) const {
    return reported_rad - encoder_offset_rad - 0.5 * backlash_rad * direction;
  }
  [[nodiscard]] Isometry T_base_arm(double phi_rad) const {
    return tilt_transform(tilt_axis, phi_rad);
  }
  // A laser-frame point of beam j at range r, in the arm frame.
  [[nodiscard]] Eigen::Vector3d arm_point(const ScanGeometry& g, int j, double range_m) const {
    const double a = g.angle_rad(j);
    return T_arm_laser * Eigen::Vector3d(range_m * std::cos(a), range_m * std::sin(a), 0.0);
  }
};

// Reads a rig table:
//   T_arm_laser = { translation = [0, 0, 0.1], rpy_deg = [0, 0, 0] }   (or a 4x4)
//   tilt_axis = [0, 1, 0]
//   fov_deg = 180, resolution_cdeg = 50, measuring_mode = 3, units = "mm"
//   tilt_min_deg = -35, tilt_max_deg = 15, laser_model = "LMS200"
//   encoder_offset_deg = 0, backlash_deg = 0   (the tilt unit's errors, from calibrate-rig)
// Every key is optional (defaults above); values are range-checked.
Rig parse_rig(config::Table& t);

// A rig TOML file (every --rig option, the daemon's config, a scene's robot.toml): its [rig]
// table when it has one (other tables are left alone), else the whole file as the rig table.
// Errors name the file, line and key.
Result<Rig> load_rig(const std::string& path);

// The rig as a TOML [rig] table that load_rig, every --rig option and the daemon's config
// accept; `comment` (may be several lines) heads it as # lines.
[[nodiscard]] std::string rig_toml(const Rig& rig, const std::string& comment);

}  // namespace lasercam

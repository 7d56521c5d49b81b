// The simulator's own beam geometry and timing: where the SICK's beam j points and when its
// mirror sweeps it, the rotation of the arm about the tilt axis, and the laser's pose in the
// world. Written apart from common/'s ScanGeometry, tilt_transform and Rig::T_base_arm on
// purpose (issue 16): the daemon and the workstation use those, and a sign or timing error
// there must not be in the simulator's truth as well. tests/sim/test_beam_geometry.cpp holds
// both against a hand-worked example. Pure.
//
// Frames (docs/ARCHITECTURE.md): laser (scan plane z = 0, x along the centre beam, y left),
// arm (the laser sits at T_arm_laser on it), base (x forward, y left, z up, origin on the tilt
// axis). The arm turns about the tilt axis by the tilt angle, right-handed: with the axis +y
// a positive tilt turns +x towards -z, so the arm pitches DOWN.
#pragma once

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/transform.hpp"

namespace lasercam::sim {

// The LMS-200's mirror (../shared/reference/sick-lms2xx-protocol.md, "Timing"): it turns at
// 75 Hz, and one revolution sweeps the beams of one revolution 1 degree apart. Finer
// resolutions interlace revolutions: at 0.5 degree beams 0, 2, 4, .. are swept in the first
// revolution and 1, 3, 5, .. in the next; at 0.25 degree beam j in revolution j mod 4.
inline constexpr double kMirrorHz = 75.0;

class SickSweep {
 public:
  // fov_deg 100 or 180; resolution_cdeg 25 (100 degrees only), 50 or 100.
  static Result<SickSweep> make(int fov_deg, int resolution_cdeg);

  [[nodiscard]] int fov_deg() const { return fov_deg_; }
  [[nodiscard]] int resolution_cdeg() const { return res_cdeg_; }
  [[nodiscard]] int nbeams() const { return nbeams_; }
  // Revolutions a scan takes (1 at 1 degree, 2 at 0.5, 4 at 0.25).
  [[nodiscard]] int revolutions() const { return revolutions_; }
  [[nodiscard]] static double revolution_s() { return 1.0 / kMirrorHz; }

  // Bearing of beam j in the laser frame: beam 0 the rightmost (-fov/2), the centre beam 0.
  [[nodiscard]] double angle_rad(int j) const;
  // Seconds after beam 0 at which the mirror sweeps beam j: its revolution's start, plus the
  // mirror's turn from that revolution's first beam to beam j.
  [[nodiscard]] double time_s(int j) const;
  // From beam 0 to the last beam swept (the end of the last revolution's beams).
  [[nodiscard]] double duration_s() const;
  [[nodiscard]] double mid_time_s() const { return 0.5 * duration_s(); }
  // A new scan begins every `revolutions` turns of the mirror.
  [[nodiscard]] double period_s() const { return revolutions_ * revolution_s(); }

 private:
  SickSweep() = default;
  int fov_deg_ = 180;
  int res_cdeg_ = 50;
  int nbeams_ = 0;
  int revolutions_ = 1;
};

// The rotation by angle_rad about unit_axis, right-handed (Rodrigues' formula).
[[nodiscard]] Eigen::Matrix3d rotation_about(const Eigen::Vector3d& unit_axis, double angle_rad);

// T_base_arm: the arm turned about the tilt axis (base frame, through the base origin) by the
// arm's TRUE tilt angle.
[[nodiscard]] Isometry arm_in_base(const Eigen::Vector3d& tilt_axis, double tilt_rad);

// The unit direction of a ray at bearing angle_rad in the scan plane, raised by elevation_rad
// out of it (towards laser +z), in the laser frame.
[[nodiscard]] Eigen::Vector3d beam_direction(double angle_rad, double elevation_rad = 0.0);

// The point of a beam at bearing angle_rad and range_m, in the laser frame.
[[nodiscard]] Eigen::Vector3d beam_point(double angle_rad, double range_m);

// T_world_laser = T_world_base * T_base_arm(tilt) * T_arm_laser.
[[nodiscard]] Isometry laser_in_world(const Isometry& T_world_base,
                                      const Eigen::Vector3d& tilt_axis, double tilt_rad,
                                      const Isometry& T_arm_laser);

}  // namespace lasercam::sim

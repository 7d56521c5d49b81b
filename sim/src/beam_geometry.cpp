#include "lasercam/sim/beam_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

namespace lasercam::sim {
namespace {
// Hundredths of a degree to radians.
double cdeg_to_rad(double cdeg) { return cdeg * std::numbers::pi / 18000.0; }
}  // namespace

Result<SickSweep> SickSweep::make(int fov_deg, int resolution_cdeg) {
  if (fov_deg != 100 && fov_deg != 180) {
    return fail("scan field ", std::to_string(fov_deg), " degrees: the LMS-200 has 100 or 180");
  }
  if (resolution_cdeg != 25 && resolution_cdeg != 50 && resolution_cdeg != 100) {
    return fail("resolution ", std::to_string(resolution_cdeg),
                " hundredths of a degree: the LMS-200 has 25, 50 or 100");
  }
  if (resolution_cdeg == 25 && fov_deg == 180) {
    return fail("0.25 degree resolution exists only in the 100 degree field");
  }
  SickSweep s;
  s.fov_deg_ = fov_deg;
  s.res_cdeg_ = resolution_cdeg;
  s.nbeams_ = fov_deg * 100 / resolution_cdeg + 1;
  // One revolution measures 1 degree (100 cdeg) apart; a finer grid needs more turns.
  s.revolutions_ = 100 / resolution_cdeg;
  return s;
}

double SickSweep::angle_rad(int j) const {
  // Beam 0 at -fov/2 (the right edge), in whole hundredths of a degree.
  const int cdeg = j * res_cdeg_ - fov_deg_ * 50;
  return cdeg_to_rad(cdeg);
}

double SickSweep::time_s(int j) const {
  const int rev = j % revolutions_;  // the revolution that sweeps beam j
  const int first = rev;             // that revolution's first beam
  // The mirror turns 36000 cdeg a revolution; from beam `first` to beam j it turns
  // (j - first) * resolution.
  const double turn = static_cast<double>((j - first) * res_cdeg_) / 36000.0;
  return (rev + turn) * revolution_s();
}

double SickSweep::duration_s() const {
  double last = 0.0;
  for (int j = 0; j < nbeams_; ++j) last = std::max(last, time_s(j));
  return last;
}

Eigen::Matrix3d rotation_about(const Eigen::Vector3d& unit_axis, double angle_rad) {
  // R = I + sin(a) K + (1 - cos(a)) K^2, K the cross-product matrix of the axis.
  Eigen::Matrix3d K;
  K << 0.0, -unit_axis.z(), unit_axis.y(),  //
      unit_axis.z(), 0.0, -unit_axis.x(),   //
      -unit_axis.y(), unit_axis.x(), 0.0;
  return Eigen::Matrix3d::Identity() + std::sin(angle_rad) * K +
         (1.0 - std::cos(angle_rad)) * (K * K);
}

Isometry arm_in_base(const Eigen::Vector3d& tilt_axis, double tilt_rad) {
  Isometry T = Isometry::Identity();
  T.linear() = rotation_about(tilt_axis.normalized(), tilt_rad);
  return T;
}

Eigen::Vector3d beam_direction(double angle_rad, double elevation_rad) {
  const double ce = std::cos(elevation_rad);
  return {std::cos(angle_rad) * ce, std::sin(angle_rad) * ce, std::sin(elevation_rad)};
}

Eigen::Vector3d beam_point(double angle_rad, double range_m) {
  return range_m * beam_direction(angle_rad, 0.0);
}

Isometry laser_in_world(const Isometry& T_world_base, const Eigen::Vector3d& tilt_axis,
                        double tilt_rad, const Isometry& T_arm_laser) {
  return T_world_base * arm_in_base(tilt_axis, tilt_rad) * T_arm_laser;
}

}  // namespace lasercam::sim

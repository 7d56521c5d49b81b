// Self-calibration of the rig from ordinary sweeps of a scene with planes (no targets): the
// laser's mount on the arm, the tilt encoder's zero offset and the gears' backlash, found by
// making every large plane the sweeps see flat and the same plane in every sweep, up and
// down nods alike. In the spirit of Sheehan, Harrison and Newman ("Self-calibration for a 3D
// laser", IJRR 2012) and of Alismail and Browning (JFR 2015), with planes for the surfaces
// (docs/rig-calibration.md).
//
// The model, for a beam of range r at angle a whose tilt reading is phi_rep, the unit's last
// motion having been in direction s (+1 / -1):
//   p_laser = (r cos a, r sin a, 0)
//   p_arm   = R(w) (T_arm_laser_nominal p_laser) + tau      (the mount's correction, arm frame)
//   phi     = phi_rep - o - s b / 2                          (Rig::arm_angle)
//   p_world = T_world_base_k  Rot(tilt_axis, phi)  p_arm     (sweep k's robot pose)
// and for every point assigned to plane (n_g, d_g): n_g . p_world - d_g = 0. The unknowns:
// w and tau (their components across the tilt axis), o, b, every sweep's pose but the
// first's, every plane. Solved with Ceres under a Cauchy loss, twice: the second time with
// planes found again in sweeps rebuilt with the first estimate.
//
// What the data cannot tell:
//   - the mount's translation along the tilt axis and its rotation about it: for every tilt
//     they move the whole sweep rigidly, which the robot's pose absorbs. The rotation about
//     the axis is the same as the encoder's offset; both go into o, and the mount keeps its
//     nominal value there (so o is the mount's pitch error and the encoder's zero together).
//   - o itself unless the robot moves on a level floor (planar motion: each pose x, y, yaw):
//     with free 6-DoF poses, or a robot that did not move, it is a rotation of every sweep.
//   - b unless the sweeps nod both ways.
// Each is then held at its nominal value and named in RigCalibration::held.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lasercam/result.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::ws {

// The raw beams of a sweep's points: what the laser and the tilt unit reported, so the sweep
// can be rebuilt under any rig. Recovered exactly from the assembled sweep (its rig and the
// tilt track that built it).
struct RigSweepBeams {
  int id = -1;
  int group = 0;  // sweeps of one log share a world; planes are never shared across groups
  std::vector<float> range_m;
  std::vector<float> angle_rad;        // beam angle, laser frame
  std::vector<float> reported_rad;     // the tilt reading at the beam's time
  std::vector<std::int8_t> direction;  // TiltTrack::direction there
  std::vector<std::uint16_t> row, col; // the sweep's grid
  int grid_rows = 0, grid_cols = 0;
};

[[nodiscard]] RigSweepBeams sweep_beams(const Sweep& sweep, const TiltTrack& tilt);

// The sweep's points in its base frame under `rig` (organised like the sweep).
[[nodiscard]] Cloud rebuild_in_base(const RigSweepBeams& beams, const Rig& rig);

struct RigCalibrationOptions {
  bool planar_motion = true;         // the robot moves on a level floor (poses x, y, yaw)
  std::size_t points_per_patch = 4000;// sampled from each plane patch of each sweep
  double loss_scale_m = 0.02;        // Cauchy scale of the point-to-plane residuals
  double max_plane_gate_m = 0.12;    // first pass: a patch joins a plane this close...
  double max_plane_angle_deg = 4.0;  // ... and this parallel; the second pass halves both
  double min_patch_area_m2 = 0.5;
  std::size_t min_planes = 4;        // planes seen by two sweeps or more
  double min_direction_ratio = 0.02; // smallest / largest eigenvalue of the planes' normals
  double min_tilt_range_deg = 2.0;
  // A parameter whose standard deviation exceeds its limit is held at its nominal value.
  double max_sigma_m = 0.001;
  double max_sigma_deg = 0.02;
  // How far a held parameter may plausibly be from its nominal value (one standard deviation:
  // a mount measured by hand, an encoder zeroed by eye). They do not move the result; they
  // give each estimated parameter's sigma_with_held, its uncertainty when the held ones are
  // that far off (a held parameter correlated with an estimated one shifts it).
  double held_rotation_sigma_deg = 0.5;
  double held_translation_sigma_m = 0.005;
  double held_offset_sigma_deg = 0.5;
  double held_backlash_sigma_deg = 0.2;
  unsigned seed = 1;
};

struct RigParameter {
  std::string name;   // "mount_rx" ... as in the report
  double value = 0.0; // metres or degrees (the unit is in `unit`)
  double sigma = 0.0; // formal standard deviation (same unit); 0 when held
  // With the held parameters' plausible errors (RigCalibrationOptions::held_*_sigma) added
  // through their correlation with this one (a consider analysis): the honest uncertainty
  // when something it depends on was held. sigma when nothing is held; 0 when held itself.
  double sigma_with_held = 0.0;
  std::string unit;
  bool estimated = false;
  std::string note;   // why it was held, when it was
};

struct RigCalibration {
  Rig rig;                         // the calibrated rig
  Rig nominal;
  Eigen::Vector3d rotation_arm = Eigen::Vector3d::Zero();     // w, radians
  Eigen::Vector3d translation_arm = Eigen::Vector3d::Zero();  // tau, metres
  // The directions of the *_u and *_v parameters (arm frame, unit, across the tilt axis).
  Eigen::Vector3d axis_u = Eigen::Vector3d::UnitX(), axis_v = -Eigen::Vector3d::UnitZ();
  std::vector<RigParameter> parameters;
  std::vector<std::string> held;      // each unobservable quantity and why
  std::vector<std::string> warnings;
  std::vector<Isometry> T_world_base; // per sweep, refined
  std::size_t planes = 0, points = 0, sweeps = 0;
  double rms_before_m = 0.0, rms_after_m = 0.0;  // point-to-plane, inliers, nominal vs result
  int up_sweeps = 0, down_sweeps = 0;
};

// `sweeps` with their raw beams; `T_world_base`: the first estimate of each sweep's pose
// (e.g. from the map graph with the nominal rig). Fails with the reason when the data cannot
// calibrate the rig: too few planes, planes in too few directions, no tilt motion.
Result<RigCalibration> calibrate_rig(const std::vector<RigSweepBeams>& sweeps,
                                     const std::vector<Isometry>& T_world_base, const Rig& nominal,
                                     const RigCalibrationOptions& opt = {});

// Flatness of the scene's big planes under a rig: the inlier RMS distance of the sampled
// points to their planes after the poses and the planes are optimised with the rig held
// (metres): doubled or bent surfaces raise it. For comparing rigs on the same sweeps.
[[nodiscard]] double planarity_rms(const std::vector<RigSweepBeams>& sweeps,
                                   const std::vector<Isometry>& T_world_base, const Rig& rig,
                                   const RigCalibrationOptions& opt = {});

// Two rigs compared where the sweeps can tell them apart. The data see each rig through
// C = Rot(tilt_axis, -encoder_offset) * T_arm_laser, up to a translation along the tilt axis,
// and through its backlash. Of C_a C_b^-1: the rotation across the tilt axis, the rotation
// about it (the encoder offset and the mount's pitch together) and the translation across it.
struct RigDifference {
  double across_axis_deg = 0.0;
  double about_axis_deg = 0.0;   // signed
  double translation_m = 0.0;    // across the axis
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();  // a - b, across the axis, arm frame
  double backlash_deg = 0.0;     // signed, a - b
};
[[nodiscard]] RigDifference observable_difference(const Rig& a, const Rig& b);

using lasercam::rig_toml;  // lasercam/rig.hpp

}  // namespace lasercam::ws

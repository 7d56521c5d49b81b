// The simulator's world: surfaces with colours and materials, the robot's rig and poses, the
// sensors' imperfections. Read from TOML (docs/simulator.md) with lasercam::config, so errors
// name the file, line and key. Pure: no I/O besides reading the scene files.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/transform.hpp"

namespace lasercam::sim {

using Colour = Eigen::Vector3d;  // linear RGB, 0..1

enum class Material { Ordinary, Retro };

struct Texture {
  enum class Kind { Solid, Checker, Stripes, Noise, Chessboard };
  Kind kind = Kind::Solid;
  Colour colour = Colour(0.6, 0.6, 0.6);
  Colour colour2 = Colour(0.2, 0.2, 0.2);
  double period_m = 0.5;   // checker square / stripe period / noise scale
  double amplitude = 0.3;  // noise: relative brightness variation
  // Chessboard: inner corners cols x rows, squares of period_m, a white margin around.
  int cols = 0;
  int rows = 0;
  double margin_m = 0.0;

  // Colour at surface coordinates (u, v) in metres.
  [[nodiscard]] Colour at(double u, double v) const;
};

// A flat surface primitive: a rectangle (half sizes along u and v) or a disc (radius).
struct Primitive {
  enum class Shape { Rect, Disc };
  Shape shape = Shape::Rect;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d u = Eigen::Vector3d::UnitX();  // unit, in plane
  Eigen::Vector3d v = Eigen::Vector3d::UnitY();  // unit, in plane
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // u x v
  double half_u = 0.5;  // rect; disc: radius in half_u
  double half_v = 0.5;
  int object = 0;  // index into Scene::objects
  // Surface coordinates of the texture: u, v from the object's own origin.
  Eigen::Vector2d tex_offset = Eigen::Vector2d::Zero();
};

struct Object {
  enum class Kind { Plane, Box, Reflector, Chessboard };
  Kind kind = Kind::Plane;
  std::string name;
  Material material = Material::Ordinary;
  Texture texture;
  // Reflectors: the centre and normal (for tests and ground truth).
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double size_m = 0.0;
};

struct CameraModel {
  int width = 640;
  int height = 480;
  double fps = 10.0;
  double fx = 525.0, fy = 525.0, cx = 319.5, cy = 239.5;
  std::array<double, 5> distortion{};  // k1 k2 p1 p2 k3 (OpenCV order)
  Isometry T_camera_arm = Isometry::Identity();
  int exposure_us = 8000;
  int jpeg_quality = 90;
  double vignetting = 0.3;   // brightness loss at the image corner (cos^4-like falloff blend)
  double noise_sigma = 2.0;  // image noise, 8-bit grey levels
  double ambient = 0.35;     // light that reaches every surface
  Eigen::Vector3d light_dir = Eigen::Vector3d(0.3, 0.2, 1.0).normalized();  // world, towards light
};

struct LaserModel {
  double range_noise_m = 0.01;      // 1 sigma of the range noise
  double beam_divergence_rad = 0.0044;  // full angle of the beam footprint
  bool mixed_pixels = true;
  double reflector_max_range_m = 30.0;  // beyond it a reflector reads as an ordinary surface
  double no_return_range_m = 80.0;      // nothing hit within it: no return
};

struct PowerCubeModel {
  int module_id = 11;
  double home_velocity = 0.3;  // rad/s, speed of the home search
  double power_up_position = 0.05;  // rad, where the unit is before homing
  double max_velocity = 1.5;
  double max_acceleration = 3.0;
  double ramp_velocity = 0.5;
  double ramp_acceleration = 1.0;
  double min_position = -1.0;  // rad (defaults to rig limits widened)
  double max_position = 1.0;
  double max_current = 4.0;
  std::uint16_t firmware = 0x3518;
};

// [rig_error] of the rig file (docs/simulator.md, "Rig errors"): how the true robot differs
// from the nominal rig the daemon is configured with. Every member zero (the default) is the
// nominal robot, bit for bit. Sign conventions:
// - mount: T_arm_laser_true = T_arm_laser_nominal * mount (the error in the laser frame).
// - The tilt. cmd(t) is the PowerCube's commanded trapezoid (TiltMotion, which the module's
//   state machine follows: motion end, state bits). The motor follows it late:
//   motor(t) = cmd(t - following_lag_s). The encoder (the module's actual position, the
//   recorder's tilt readings) reads motor(t). The arm's TRUE angle (what poses the laser and
//   the camera) is true(t) = motor(t) - encoder_zero_rad - s(t) * backlash_rad / 2, with s(t)
//   the sign of the most recent nonzero motor velocity at or before t (+1 before any motion):
//   reported - true = encoder_zero + s * backlash / 2.
// - Range: measured = true + bias + range_bias_incidence_m * (1 - cos(incidence)), bias =
//   range_bias_retro_m on retro-reflective material, else range_bias_m (added before the
//   noise and the quantisation; incidence and material from the centre ray's hit).
// - Camera: a frame's stamped exposure start = its true exposure start + camera_latency_s.
struct RigError {
  Isometry mount = Isometry::Identity();  // T_laser_nominal_laser_true
  double encoder_zero_rad = 0.0;
  double backlash_rad = 0.0;              // total play
  double following_lag_s = 0.0;
  double range_bias_m = 0.0;
  double range_bias_incidence_m = 0.0;
  double range_bias_retro_m = 0.0;
  double camera_latency_s = 0.0;
};

struct SweepLight {
  double gain = 1.0;
  Colour white_balance = Colour(1, 1, 1);
};

// [odometry] (docs/odometry.md): what a wheel odometry would report of the scene's poses.
// Each switch from pose k-1 to pose k (a step of length L, turning by theta) adds an increment
// error: a scale error ~ N(0, drift_translation) along the step, a lateral error
// ~ N(0, drift_translation * L), a heading error ~ N(0, drift_yaw * L (+) drift_translation *
// |theta|); the errors accumulate (a random walk over the distance travelled). Each message
// adds white noise (noise_m on x y z, noise_deg on each rotation axis) that does not.
struct OdometryModel {
  double rate_hz = 10.0;
  double drift_translation = 0.02;    // fraction of the distance travelled (1 sigma)
  double drift_yaw_rad_per_m = 0.0043633231299858239;  // 0.25 deg per metre (1 sigma)
  double noise_m = 0.003;             // per message, 1 sigma
  double noise_rad = 0.0017453292519943296;  // 0.1 deg per message, 1 sigma
  std::uint64_t seed = 1;             // default: the scene's seed
  std::string frame = "odom";
};

struct RobotPose {
  Isometry T_world_base = Isometry::Identity();
  SweepLight light;
};

struct Scene {
  std::string file;
  std::string rig_file;
  Rig rig;              // the NOMINAL rig: what the daemon is configured with (rig_t)
  RigError rig_error;   // [rig_error]: the true robot's difference from it
  CameraModel camera;
  LaserModel laser;
  PowerCubeModel powercube;
  std::vector<Object> objects;
  std::vector<Primitive> primitives;
  std::vector<RobotPose> poses;  // at least one
  std::uint64_t seed = 1;
  Colour background = Colour(0.05, 0.05, 0.08);  // what the camera sees where nothing is hit
  std::optional<OdometryModel> odometry;          // [odometry]; none: no odometry published

  // The laser's true mount on the arm.
  [[nodiscard]] Isometry T_arm_laser_true() const { return rig.T_arm_laser * rig_error.mount; }

  [[nodiscard]] const RobotPose& pose(int k) const {
    if (k < 0) k = 0;
    if (k >= static_cast<int>(poses.size())) k = static_cast<int>(poses.size()) - 1;
    return poses[static_cast<std::size_t>(k)];
  }
};

// Reads a scene file and the rig file it names (relative to it), or `rig_override` (a path as
// given, e.g. lasercam-sim --rig) instead of the one it names.
Result<Scene> load_scene(const std::string& path, const std::string& rig_override = "");
// Parses scene text; `dir` resolves the rig file; `name` stands for the file in errors.
Result<Scene> parse_scene(const std::string& text, const std::string& name, const std::string& dir,
                          const std::string& rig_override = "");

// Adds the primitives of an object (called by the parser; tests build scenes with it).
void add_rect(Scene& s, int object, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
              const Eigen::Vector3d& u_hint, double size_u, double size_v);
void add_disc(Scene& s, int object, const Eigen::Vector3d& centre, const Eigen::Vector3d& normal,
              double radius);
void add_box(Scene& s, int object, const Eigen::Vector3d& centre, const Eigen::Vector3d& size,
             double yaw_rad);

}  // namespace lasercam::sim

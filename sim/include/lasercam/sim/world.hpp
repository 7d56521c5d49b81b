// The simulated robot in its scene: the tilt unit's true motion, the sweeps it makes, the
// robot pose of each instant, and the sensors' true poses. The emulators drive it (the
// PowerCube moves the tilt) and query it (the SICK casts beams, the camera renders). Pure.
//
// Sweeps (team convention): a sweep is a FRAMP move that starts where the previous FRAMP
// ended; the first FRAMP after homing positions the arm and is not a sweep. Sweep k is
// scanned from scene pose k (clamped to the last); the robot switches to pose k+1 at the
// instant sweep k's move ends.
//
// The tilt has three angles (the scene's RigError, whose header gives the sign conventions):
// the commanded trapezoid cmd(t) (tilt(), the PowerCube's state machine), the encoder's
// reading cmd(t - following_lag) (what the module reports), and the arm's true angle (encoder
// - encoder_zero - s * backlash / 2), which poses the laser and the camera. A sweep's times
// are the arm's: its command's plus the following lag; its tilts are the encoder's.
#pragma once

#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "lasercam/sim/motion.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"

namespace lasercam::sim {

struct SweepRecord {
  int index = 0;
  // seconds (simulator time = CLOCK_MONOTONIC): when the arm (and its encoder) starts and
  // ends the move, the command's times + following_lag_s
  double start = 0.0, end = 0.0;
  double start_tilt = 0.0, end_tilt = 0.0;  // rad, encoder (= commanded) positions
  int pose = 0;
};

// One beam as the scanner measures it.
struct BeamSample {
  enum class Kind { Valid, NoReturn, TooFar, Weak };
  Kind kind = Kind::NoReturn;
  double range_m = 0.0;       // measured (noisy, maybe a mixed pixel)
  double true_range_m = 0.0;  // the centre ray's true range (0 without a hit)
  double reflect = 0.0;       // 0 ordinary; (0, 1] retro strength by range and incidence
  bool mixed = false;         // a blend of two surfaces
};

class World {
 public:
  explicit World(const Scene& scene);

  const Scene& scene() const { return scene_; }
  const RayCaster& caster() const { return caster_; }
  TiltMotion& tilt() { return tilt_; }
  const TiltMotion& tilt() const { return tilt_; }

  // The PowerCube reports its moves here.
  void on_home(double t);  // the next FRAMP positions
  // A FRAMP from t to t_end (planned); interrupts a sweep in progress.
  void on_ramp(double t, double t_end, double target);
  // Any other motion command (FSTEP, halt, reset, power loss): a sweep in progress ends at t.
  void on_interrupt(double t);

  [[nodiscard]] const std::vector<SweepRecord>& sweeps() const { return sweeps_; }
  // Index of the sweep whose move contains t, or -1.
  [[nodiscard]] int sweep_at(double t) const;
  // The scene pose in force at t: the number of sweeps ended by t, clamped.
  [[nodiscard]] int pose_index(double t) const;

  // The commanded tilt cmd(t) (rad), the encoder's reading motor(t) = cmd(t - lag) and its
  // velocity, the side of the play s(t) (+1 / -1), and the arm's true angle
  // motor(t) - encoder_zero - s(t) * backlash / 2.
  [[nodiscard]] double commanded_tilt(double t) const { return tilt_.position(t); }
  [[nodiscard]] double encoder_tilt(double t) const;
  [[nodiscard]] double encoder_velocity(double t) const;
  [[nodiscard]] int backlash_side(double t) const;
  [[nodiscard]] double true_tilt(double t) const;
  // The arm (and the motor) moves at t.
  [[nodiscard]] bool arm_moving(double t) const;

  [[nodiscard]] Isometry T_world_base(double t) const;
  [[nodiscard]] Isometry T_world_arm(double t) const;
  [[nodiscard]] Isometry T_world_laser(double t) const;
  [[nodiscard]] Isometry T_world_camera(double t) const;

  // Casts beam `angle` (laser frame, radians) from the laser pose at t, with the footprint,
  // the range bias (RigError), the range noise and the reflectivity model of the scene's laser.
  [[nodiscard]] BeamSample cast_beam(double t, double angle, double max_range_m,
                                     std::mt19937_64& rng) const;
  [[nodiscard]] BeamSample cast_beam_from(const Isometry& T_world_laser, double angle,
                                          double max_range_m, std::mt19937_64& rng) const;

 private:
  const Scene& scene_;
  RayCaster caster_;
  TiltMotion tilt_;
  std::vector<SweepRecord> sweeps_;
  bool next_is_positioning_ = true;
  bool have_ramp_ = false;  // a FRAMP (positioning or sweep) is the last move
};

}  // namespace lasercam::sim

// The tilt unit's true motion: a history of constant-acceleration pieces, so the position,
// velocity and acceleration are known at any instant (the laser and the camera ask about
// instants slightly in the past). Pure.
#pragma once

#include <cstdint>
#include <deque>

namespace lasercam::sim {

struct MotionPiece {
  double t0 = 0.0;  // seconds (simulator time)
  double p0 = 0.0;  // rad
  double v0 = 0.0;  // rad/s
  double a = 0.0;   // rad/s^2
  double duration = 0.0;  // the piece holds for t in [t0, t0 + duration); the last one forever
};

class TiltMotion {
 public:
  explicit TiltMotion(double position = 0.0) { reset(0.0, position); }

  // Discards every piece and holds `position` from t.
  void reset(double t, double position);
  // A trapezoidal move to `target` from time t, starting from the motion's state at t (which
  // may be moving), cruising at most v_max with acceleration a_max. Returns the end time.
  double ramp_to(double t, double target, double v_max, double a_max);
  // A move to `target` arriving after `duration` seconds if feasible within a_max (FSTEP):
  // a trapezoid whose cruise speed is chosen for that duration (capped at v_max).
  double step_to(double t, double target, double duration, double v_max, double a_max);
  // Decelerates to rest at a_max from t (halt). Returns the time it stops.
  double stop(double t, double a_max);

  [[nodiscard]] double position(double t) const;
  [[nodiscard]] double velocity(double t) const;
  [[nodiscard]] double acceleration(double t) const;
  // True while the unit moves at t.
  [[nodiscard]] bool moving(double t) const;
  // The sign of the most recent nonzero velocity at or before t: +1 or -1 (+1 before any
  // motion). Which side of the gear's play the load rests on (backlash, RigError).
  [[nodiscard]] int direction(double t) const;
  // When the current command's motion ends (the last piece's start if it is at rest).
  [[nodiscard]] double end_time() const;
  [[nodiscard]] double end_position() const;
  // Forget pieces that ended before t (keeps memory bounded).
  void forget_before(double t);

 private:
  [[nodiscard]] const MotionPiece& piece_at(double t) const;
  void truncate(double t);  // cut the history at t and return the state there
  void push(double t0, double p0, double v0, double a, double duration);
  // Trapezoid from rest-or-moving state (p, v) at t to target.
  double plan(double t, double p, double v, double target, double v_max, double a_max);

  std::deque<MotionPiece> pieces_;
  int direction_before_ = 1;  // direction() before the first piece kept (reset, forget_before)
};

}  // namespace lasercam::sim

#include "lasercam/sim/motion.hpp"

#include <algorithm>
#include <cmath>

namespace lasercam::sim {
namespace {
double eval_p(const MotionPiece& m, double t) {
  const double dt = t - m.t0;
  return m.p0 + m.v0 * dt + 0.5 * m.a * dt * dt;
}
double eval_v(const MotionPiece& m, double t) { return m.v0 + m.a * (t - m.t0); }

// The sign of the most recent nonzero velocity of piece m over [m.t0, until], 0 if it rests
// all the while. Below kStill a velocity counts as zero (rounding at the ends of a ramp).
int piece_direction(const MotionPiece& m, double until) {
  constexpr double kStill = 1e-9;  // rad/s
  const double last = m.duration > 0.0 ? std::min(until, m.t0 + m.duration) : until;
  const double end = std::max(m.t0, last);
  const double v_end = eval_v(m, end);
  if (std::abs(v_end) > kStill) return v_end > 0 ? 1 : -1;
  // At rest at `end`: it came to rest from v0 (decelerating), or it is only starting (from
  // rest, accelerating by a).
  if (std::abs(m.v0) > kStill) return m.v0 > 0 ? 1 : -1;
  if (m.a != 0.0 && end > m.t0) return m.a > 0 ? 1 : -1;
  return 0;
}
}  // namespace

int TiltMotion::direction(double t) const {
  for (auto it = pieces_.rbegin(); it != pieces_.rend(); ++it) {
    if (it->t0 > t) continue;
    if (const int d = piece_direction(*it, t)) return d;
  }
  return direction_before_;
}

void TiltMotion::reset(double t, double position) {
  // The load stays on the side of the play where the last motion left it.
  if (!pieces_.empty()) direction_before_ = direction(t);
  pieces_.clear();
  push(t, position, 0.0, 0.0, 0.0);
}

void TiltMotion::push(double t0, double p0, double v0, double a, double duration) {
  if (!pieces_.empty() && duration <= 0.0 && pieces_.back().a == 0.0 && pieces_.back().v0 == 0.0 &&
      v0 == 0.0 && a == 0.0 && pieces_.back().duration == 0.0) {
    return;  // already at rest there
  }
  if (!pieces_.empty()) pieces_.back().duration = t0 - pieces_.back().t0;
  pieces_.push_back({t0, p0, v0, a, duration});
}

const MotionPiece& TiltMotion::piece_at(double t) const {
  for (auto it = pieces_.rbegin(); it != pieces_.rend(); ++it) {
    if (it->t0 <= t) return *it;
  }
  return pieces_.front();
}

double TiltMotion::position(double t) const {
  const MotionPiece& m = piece_at(t);
  if (&m == &pieces_.back() && m.duration > 0.0 && t > m.t0 + m.duration) {
    return eval_p(m, m.t0 + m.duration);
  }
  return eval_p(m, std::max(t, m.t0));
}

double TiltMotion::velocity(double t) const {
  const MotionPiece& m = piece_at(t);
  if (&m == &pieces_.back() && m.duration > 0.0 && t > m.t0 + m.duration) return 0.0;
  return eval_v(m, std::max(t, m.t0));
}

double TiltMotion::acceleration(double t) const {
  const MotionPiece& m = piece_at(t);
  if (&m == &pieces_.back() && m.duration > 0.0 && t > m.t0 + m.duration) return 0.0;
  return m.a;
}

bool TiltMotion::moving(double t) const {
  return std::abs(velocity(t)) > 1e-9 || std::abs(acceleration(t)) > 1e-9;
}

double TiltMotion::end_time() const {
  const MotionPiece& m = pieces_.back();
  return m.t0 + m.duration;
}

double TiltMotion::end_position() const {
  const MotionPiece& m = pieces_.back();
  return eval_p(m, m.t0 + m.duration);
}

void TiltMotion::truncate(double t) {
  // Drop pieces starting after t; the piece holding at t ends at t.
  while (pieces_.size() > 1 && pieces_.back().t0 > t) pieces_.pop_back();
  MotionPiece& m = pieces_.back();
  if (m.t0 > t) {  // t precedes the whole history: hold the first state
    m.t0 = t;
    m.v0 = 0.0;
    m.a = 0.0;
    m.duration = 0.0;
    return;
  }
  const double end = m.duration > 0.0 ? std::min(t, m.t0 + m.duration) : t;
  const double p = eval_p(m, end), v = m.duration > 0.0 && t > m.t0 + m.duration ? 0.0 : eval_v(m, end);
  m.duration = t - m.t0;
  // A zero-length continuation carries the state at t.
  pieces_.push_back({t, p, v, 0.0, 0.0});
}

double TiltMotion::plan(double t, double p, double v, double target, double v_max,
                        double a_max) {
  // The last piece (a zero-duration state holder at t) is replaced by the plan.
  pieces_.pop_back();
  auto add = [&](double a, double dur) {
    if (dur <= 1e-12) return;
    pieces_.push_back({t, p, v, a, dur});
    p = p + v * dur + 0.5 * a * dur * dur;
    v = v + a * dur;
    t += dur;
  };
  double d = target - p;
  const double dir = d >= 0 ? 1.0 : -1.0;
  // Moving away from the target, or too fast to stop before it: first come to rest.
  if (v * dir < 0.0 || v * v / (2 * a_max) > std::abs(d) + 1e-12) {
    add(v > 0 ? -a_max : a_max, std::abs(v) / a_max);
    v = 0.0;
    d = target - p;
  }
  const double s = d >= 0 ? 1.0 : -1.0;
  const double dist = std::abs(d);
  double u = std::abs(v);  // speed towards the target (v has the sign s or is 0)
  if (dist > 1e-12) {
    // Peak speed reachable: accelerate from u then decelerate to 0 within dist.
    const double vpeak = std::sqrt(std::max(0.0, a_max * dist + 0.5 * u * u));
    if (u > v_max) {  // slow down to v_max first
      add(-s * a_max, (u - v_max) / a_max);
      u = v_max;
    }
    const double vc = std::min(v_max, std::max(vpeak, u));
    const double d_acc = (vc * vc - u * u) / (2 * a_max);
    const double d_dec = vc * vc / (2 * a_max);
    const double remaining = std::abs(target - p);
    const double d_cruise = std::max(0.0, remaining - d_acc - d_dec);
    add(s * a_max, (vc - u) / a_max);
    add(0.0, vc > 0 ? d_cruise / vc : 0.0);
    add(-s * a_max, vc / a_max);
  }
  // Rest exactly at the target.
  pieces_.push_back({t, target, 0.0, 0.0, 0.0});
  return t;
}

double TiltMotion::ramp_to(double t, double target, double v_max, double a_max) {
  truncate(t);
  const MotionPiece& m = pieces_.back();
  return plan(t, m.p0, m.v0, target, v_max, a_max);
}

double TiltMotion::step_to(double t, double target, double duration, double v_max,
                           double a_max) {
  truncate(t);
  const MotionPiece& m = pieces_.back();
  const double dist = std::abs(target - m.p0);
  // Cruise speed vc with T = dist / vc + vc / a (from rest); the smaller root.
  double vc = v_max;
  if (duration > 0.0 && dist > 0.0) {
    const double disc = duration * duration - 4.0 * dist / a_max;
    vc = disc >= 0.0 ? 0.5 * a_max * (duration - std::sqrt(disc)) : std::sqrt(a_max * dist);
    vc = std::clamp(vc, 1e-6, v_max);
  }
  return plan(t, m.p0, m.v0, target, vc, a_max);
}

double TiltMotion::stop(double t, double a_max) {
  truncate(t);
  MotionPiece m = pieces_.back();
  if (std::abs(m.v0) < 1e-12) return t;
  pieces_.pop_back();
  const double dur = std::abs(m.v0) / a_max;
  pieces_.push_back({t, m.p0, m.v0, m.v0 > 0 ? -a_max : a_max, dur});
  const double p = m.p0 + 0.5 * m.v0 * dur;
  pieces_.push_back({t + dur, p, 0.0, 0.0, 0.0});
  return t + dur;
}

void TiltMotion::forget_before(double t) {
  while (pieces_.size() > 2 && pieces_[1].t0 + pieces_[1].duration < t &&
         pieces_[1].duration > 0.0) {
    const MotionPiece& gone = pieces_[0];
    if (const int d = piece_direction(gone, gone.t0 + gone.duration)) direction_before_ = d;
    pieces_.pop_front();
  }
}

}  // namespace lasercam::sim

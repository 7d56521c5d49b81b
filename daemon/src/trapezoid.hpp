// A FRAMP move as the PowerCube makes it: a trapezoidal (or, when short, triangular) velocity
// profile from p0 to p1 within the ramp velocity and acceleration. Pure.
#pragma once

#include <algorithm>
#include <cmath>

namespace lasercamd {

struct Trapezoid {
  double p0 = 0, p1 = 0;  // rad
  double v = 1, a = 1;    // ramp velocity (rad/s), acceleration (rad/s^2), > 0

  [[nodiscard]] double distance() const { return std::fabs(p1 - p0); }
  [[nodiscard]] double sign() const { return p1 >= p0 ? 1.0 : -1.0; }
  [[nodiscard]] double peak_velocity() const { return std::min(v, std::sqrt(a * distance())); }
  [[nodiscard]] double ramp_time() const { return peak_velocity() / a; }
  [[nodiscard]] double duration() const {
    const double vp = peak_velocity();
    if (vp <= 0) return 0;
    const double ramp_dist = vp * vp / a;  // both ramps
    return 2 * vp / a + (distance() - ramp_dist) / vp;
  }
  // Distance covered after t seconds.
  [[nodiscard]] double covered(double t) const {
    const double T = duration(), ta = ramp_time(), vp = peak_velocity();
    if (t <= 0) return 0;
    if (t >= T) return distance();
    if (t < ta) return 0.5 * a * t * t;
    if (t <= T - ta) return 0.5 * vp * ta + vp * (t - ta);
    const double u = T - t;
    return distance() - 0.5 * a * u * u;
  }
  [[nodiscard]] double position(double t) const { return p0 + sign() * covered(t); }
  // The time at which the move is at position p (clamped to [0, duration]).
  [[nodiscard]] double time_at(double p) const {
    const double x = std::clamp(sign() * (p - p0), 0.0, distance());
    const double T = duration(), ta = ramp_time(), vp = peak_velocity();
    const double xa = 0.5 * a * ta * ta;
    if (vp <= 0) return 0;
    if (x < xa) return std::sqrt(2 * x / a);
    if (x <= distance() - xa) return ta + (x - xa) / vp;
    return T - std::sqrt(std::max(0.0, 2 * (distance() - x) / a));
  }
};

}  // namespace lasercamd

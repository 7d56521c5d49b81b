#include <gtest/gtest.h>

#include <cmath>

#include "lasercam/sim/motion.hpp"

using lasercam::sim::TiltMotion;

namespace {
// Largest |dv/dt| and |v| sampled at 1 ms over [a, b].
void extremes(const TiltMotion& m, double a, double b, double* vmax, double* amax) {
  *vmax = *amax = 0;
  for (double t = a; t < b; t += 1e-3) {
    *vmax = std::max(*vmax, std::abs(m.velocity(t)));
    *amax = std::max(*amax, std::abs(m.velocity(t + 1e-3) - m.velocity(t)) / 1e-3);
  }
}
}  // namespace

TEST(TiltMotion, TrapezoidFromRest) {
  TiltMotion m(-0.25);
  const double end = m.ramp_to(10.0, 0.25, 0.5, 1.5);
  EXPECT_NEAR(end - 10.0, 1.0 / 3.0 + 2.0 / 3.0 + 1.0 / 3.0, 1e-9);
  EXPECT_NEAR(m.position(10.0), -0.25, 1e-12);
  EXPECT_NEAR(m.position(end), 0.25, 1e-12);
  EXPECT_NEAR(m.position(end + 5), 0.25, 1e-12);
  EXPECT_NEAR(m.velocity(10.0 + 1.0 / 6.0), 0.25, 1e-9);  // accelerating at 1.5
  EXPECT_NEAR(m.velocity(10.0 + 0.7), 0.5, 1e-9);          // cruising
  EXPECT_NEAR(m.position(10.0 + 1.0 / 3.0), -0.25 + 0.5 * 1.5 / 9.0, 1e-9);
  double vmax, amax;
  extremes(m, 9.0, end + 1, &vmax, &amax);
  EXPECT_LE(vmax, 0.5 + 1e-9);
  EXPECT_LE(amax, 1.5 + 1e-6);
  EXPECT_FALSE(m.moving(end + 0.1));
  EXPECT_TRUE(m.moving(10.5));
}

TEST(TiltMotion, TriangleWhenShort) {
  TiltMotion m(0.0);
  const double end = m.ramp_to(0.0, 0.01, 0.5, 1.0);
  // Peak speed sqrt(a d) = 0.1, never cruise: 2 * 0.1 / 1.0 s.
  EXPECT_NEAR(end, 0.2, 1e-9);
  EXPECT_NEAR(m.velocity(0.1), 0.1, 1e-9);
  EXPECT_NEAR(m.position(end), 0.01, 1e-12);
}

TEST(TiltMotion, RetargetWhileMovingStaysWithinLimits) {
  TiltMotion m(0.0);
  m.ramp_to(0.0, 1.0, 0.5, 1.0);
  const double end = m.ramp_to(1.0, -0.5, 0.5, 1.0);  // reverse mid-cruise
  double vmax, amax;
  extremes(m, 0.0, end + 0.5, &vmax, &amax);
  EXPECT_LE(vmax, 0.5 + 1e-9);
  EXPECT_LE(amax, 1.0 + 1e-6);
  EXPECT_NEAR(m.position(end), -0.5, 1e-9);
  // The history before the retarget is kept.
  EXPECT_NEAR(m.velocity(0.25), 0.25, 1e-9);
}

TEST(TiltMotion, StopAndStep) {
  TiltMotion m(0.0);
  m.ramp_to(0.0, 1.0, 0.5, 1.0);
  const double stopped = m.stop(0.8, 2.0);
  EXPECT_NEAR(stopped, 0.8 + 0.25, 1e-9);
  EXPECT_FALSE(m.moving(stopped + 1e-3));
  const double p = m.position(stopped);
  const double end = m.step_to(2.0, p + 0.2, 1.0, 1.0, 2.0);
  EXPECT_NEAR(end, 3.0, 1e-6) << "FSTEP arrives after the given time";
  EXPECT_NEAR(m.position(end), p + 0.2, 1e-9);
}

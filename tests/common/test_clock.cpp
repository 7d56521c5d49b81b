#include "lasercam/clock.hpp"

#include <cstdlib>

#include <gtest/gtest.h>

namespace lasercam {
namespace {

TEST(DaemonClock, MatchesWallClockWithinAMillisecondAtStart) {
  const DaemonClock clock;
  const std::int64_t wall = realtime_us();
  const Utime now = clock.now();
  EXPECT_LT(std::llabs(now - wall), 1000) << "daemon " << now << " wall " << wall;
}

TEST(DaemonClock, IsMonotonic) {
  const DaemonClock clock;
  Utime prev = clock.now();
  for (int i = 0; i < 200000; ++i) {
    const Utime t = clock.now();
    ASSERT_GE(t, prev);
    prev = t;
  }
}

TEST(DaemonClock, MapsMonotonicTimestampsByTheFixedOffset) {
  const DaemonClock clock(1'000'000);
  timespec ts{};
  ts.tv_sec = 5;
  ts.tv_nsec = 250'000'000;
  EXPECT_EQ(clock.from_monotonic(ts), 6'250'000);
  EXPECT_EQ(clock.to_monotonic_us(clock.from_monotonic_us(42)), 42);

  const DaemonClock live;
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  EXPECT_LT(std::llabs(live.from_monotonic(now) - realtime_us()), 1000);
}

}  // namespace
}  // namespace lasercam

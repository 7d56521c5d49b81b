// The daemon clock: CLOCK_MONOTONIC mapped to LCM utime (microseconds since the epoch) by an
// offset fixed once at start, so that scans, tilt readings and camera frames (whose V4L2
// timestamps are CLOCK_MONOTONIC) can be interpolated against each other and never jump when
// NTP steps the wall clock.
#pragma once

#include <cstdint>
#include <ctime>

namespace lasercam {

// Microseconds since the epoch, the unit of every `utime` field.
using Utime = std::int64_t;

class DaemonClock {
 public:
  // Samples the realtime and monotonic clocks (the closest of a few bracketed readings) and
  // fixes the offset between them.
  DaemonClock();
  // A clock with a given offset (tests, replays).
  explicit DaemonClock(std::int64_t offset_us) : offset_us_(offset_us) {}

  // Now, on the daemon clock.
  [[nodiscard]] Utime now() const;
  // A CLOCK_MONOTONIC reading (for example a V4L2 buffer timestamp) on the daemon clock.
  [[nodiscard]] Utime from_monotonic(const timespec& ts) const;
  [[nodiscard]] Utime from_monotonic_us(std::int64_t monotonic_us) const {
    return monotonic_us + offset_us_;
  }
  // The inverse: a daemon-clock time as CLOCK_MONOTONIC microseconds.
  [[nodiscard]] std::int64_t to_monotonic_us(Utime utime) const { return utime - offset_us_; }
  [[nodiscard]] std::int64_t offset_us() const { return offset_us_; }

 private:
  std::int64_t offset_us_ = 0;
};

// CLOCK_MONOTONIC now, in microseconds.
[[nodiscard]] std::int64_t monotonic_us();
// CLOCK_REALTIME now, in microseconds since the epoch.
[[nodiscard]] std::int64_t realtime_us();

}  // namespace lasercam

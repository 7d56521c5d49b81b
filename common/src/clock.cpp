#include "lasercam/clock.hpp"

#include <limits>

namespace lasercam {
namespace {

std::int64_t to_us(const timespec& ts) {
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000 + ts.tv_nsec / 1000;
}

}  // namespace

std::int64_t monotonic_us() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return to_us(ts);
}

std::int64_t realtime_us() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return to_us(ts);
}

DaemonClock::DaemonClock() {
  // Bracket a realtime reading between two monotonic ones and keep the tightest bracket:
  // the offset is then known to within half of that bracket (well under a microsecond).
  std::int64_t best_gap = std::numeric_limits<std::int64_t>::max();
  for (int i = 0; i < 8; ++i) {
    const std::int64_t m0 = monotonic_us();
    const std::int64_t r = realtime_us();
    const std::int64_t m1 = monotonic_us();
    if (m1 - m0 < best_gap) {
      best_gap = m1 - m0;
      offset_us_ = r - (m0 + (m1 - m0) / 2);
    }
  }
}

Utime DaemonClock::now() const { return monotonic_us() + offset_us_; }

Utime DaemonClock::from_monotonic(const timespec& ts) const { return to_us(ts) + offset_us_; }

}  // namespace lasercam

// The status's rates by the messages' stamps (rate_meter.hpp): a burst delayed across a status
// boundary, as a loaded host gives, must not move the rate.
#include <gtest/gtest.h>

#include <cstdint>

#include "rate_meter.hpp"

namespace lasercamd {
namespace {

constexpr std::int64_t kScanUs = 26'667;  // 37.5 Hz

TEST(RateMeter, ABurstDelayedAcrossTheBoundaryKeepsTheRate) {
  RateMeter m;
  // Period 1: scans stamped 0..1 s arrive on time except the last six, which the loop only
  // publishes after the status (period 2 gets them, late).
  std::int64_t t = 0;
  int i = 0;
  for (; t + 6 * kScanUs < 1'000'000; t += kScanUs, ++i) m.add(t);
  const double first = m.period(1.0);
  for (int k = 0; k < 6 + 37; ++k, t += kScanUs) m.add(t);
  const double second = m.period(1.0);
  for (int k = 0; k < 37; ++k, t += kScanUs) m.add(t);
  const double third = m.period(1.0);
  // Counted by publish time these are 32, 43 and 37 scans a second.
  EXPECT_NEAR(first, 37.5, 0.01);
  EXPECT_NEAR(second, 37.5, 0.01);
  EXPECT_NEAR(third, 37.5, 0.01);
}

TEST(RateMeter, ASilentPeriodIsZeroAndTheNextIsMeasuredAfresh) {
  RateMeter m;
  for (int k = 0; k < 10; ++k) m.add(k * 20'000);  // 50 Hz
  EXPECT_NEAR(m.period(1.0), 50.0, 1e-9);
  EXPECT_EQ(m.period(1.0), 0.0);
  // After the gap: the gap is not part of the next rate.
  for (int k = 0; k < 10; ++k) m.add(5'000'000 + k * 10'000);  // 100 Hz
  EXPECT_NEAR(m.period(1.0), 100.0, 1e-9);
}

// The shutdown's status comes at any moment after the last periodic one: 6 ms after it, a
// 25 Hz stream has had no reading yet, which is not a rate of zero (CI saw 0 Hz there).
TEST(RateMeter, APeriodTooShortForTheNextMessageKeepsTheRate) {
  // A 25 Hz stream measured over one full period, then a short one with nothing in it.
  const auto at_25hz = [] {
    RateMeter r;
    for (int k = 0; k < 26; ++k) r.add(k * 40'000);
    EXPECT_NEAR(r.period(1.0), 25.0, 1e-9);
    return r;
  };
  RateMeter m = at_25hz();
  EXPECT_NEAR(m.period(0.006), 25.0, 1e-9);
  m = at_25hz();
  EXPECT_NEAR(m.period(0.079), 25.0, 1e-9);  // under two intervals: still nothing was due
  m = at_25hz();
  EXPECT_EQ(m.period(0.081), 0.0);  // over two: the stream is silent
  // A kept rate does not break the chain: the next period measures from the last stamp.
  RateMeter n = at_25hz();
  (void)n.period(0.010);
  n.add(26 * 40'000);
  EXPECT_NEAR(n.period(0.030), 25.0, 1e-9);
  // Short silent periods add up: two of 50 ms are 100 ms of silence, over two intervals.
  EXPECT_NEAR(n.period(0.050), 25.0, 1e-9);
  EXPECT_EQ(n.period(0.050), 0.0);
}

TEST(RateMeter, OneMessageWithNothingBeforeItIsCountOverThePeriod) {
  RateMeter m;
  m.add(123);
  EXPECT_NEAR(m.period(0.5), 2.0, 1e-12);
  // The next period measures from that stamp.
  m.add(123 + 250'000);
  EXPECT_NEAR(m.period(0.5), 4.0, 1e-9);
}

}  // namespace
}  // namespace lasercamd

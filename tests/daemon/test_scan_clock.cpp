// The scan clock (scan_clock.hpp): the lower envelope of arrival bounds on the mirror's grid.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <random>

#include "scan_clock.hpp"

using namespace lasercamd;

TEST(ScanClock, LowerEnvelopeAndIndex) {
  ScanClock c;
  const double P = 26'666.667;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> d(0, 20'000);
  double worst = 0;
  for (int i = 0; i < 500; ++i) {
    const double truth = 1e6 + i * P;
    const double delay = i % 10 == 0 ? 0.0 : d(rng);  // one in ten on time
    const auto got = c.correct(static_cast<std::int64_t>(truth + delay), P);
    if (i >= 10) worst = std::max(worst, std::abs(got - truth));
  }
  EXPECT_LT(worst, 2.0);
  // With an index, skipped scans (a slow line) land on the right grid point.
  ScanClock ci;
  worst = 0;
  for (int i = 0; i < 200; ++i) {
    const int k = i * 7;  // every 7th scan gets through
    const double truth = 5e6 + k * P;
    const auto got = ci.correct(static_cast<std::int64_t>(truth + d(rng) * 0.5 * (i % 3 != 0)), P,
                                static_cast<std::uint16_t>(65530 + k));  // wraps
    if (i >= 5) worst = std::max(worst, std::abs(got - truth));
  }
  EXPECT_LT(worst, 2.0);
}


TEST(ScanClock, RestartKeepsThePhaseOrRelocks) {
  const double P = 26'666.667;
  for (const double shift : {0.0, 9'000.0, -9'000.0}) {
    ScanClock c;
    for (int i = 0; i < 100; ++i) c.correct(static_cast<std::int64_t>(1e6 + i * P + (i % 5) * 700), P);
    ASSERT_TRUE(c.locked());
    c.restart();  // 3 s later, the scanner's phase moved by `shift`
    double worst = 0;
    for (int i = 0; i < 100; ++i) {
      const double truth = 1e6 + (212 + i) * P + shift;
      const auto got = c.correct(static_cast<std::int64_t>(truth + (i % 5) * 700), P);
      if (i >= 20) worst = std::max(worst, std::abs(got - truth));
    }
    EXPECT_LT(worst, 2.0) << "shift " << shift;
  }
}

// The SICK LMS driver against the in-process fake scanner (fakes.hpp): bring-up, the EEPROM
// written once, a wrong password, grid timing with late arrivals, corrupted telegrams, a
// silent stream.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "fakes.hpp"
#include "sick_driver.hpp"

using namespace lasercamd;
namespace sick = lasercam::sick;

namespace {

struct ScanRecorder final : SickListener {
  std::vector<ScanTiming> timings;
  std::vector<float> first_range;
  void on_scan(const sick::Scan& s, const ScanTiming& t) override {
    timings.push_back(t);
    first_range.push_back(s.range_m[0]);
  }
};

// Runs the driver against the fake until streaming (or steps run out); 10 ms steps.
std::int64_t bring_up(SickDriver& drv, fakes::FakeSick& dev, std::int64_t t, int steps = 2000) {
  for (int i = 0; i < steps && drv.state() != SickDriver::State::kStreaming; ++i) {
    t += 10'000;
    drv.tick(t);
    const auto b = dev.take();
    if (!b.empty()) drv.on_bytes(b, t + 1000);
  }
  return t;
}

}  // namespace

TEST(SickDriver, BringUpFromPowerOnAt9600WritesTheConfigurationOnce) {
  fakes::FakeSick dev;
  ScanRecorder rec;
  SickDriverConfig cfg;
  SickDriver drv(cfg, dev, rec);
  dev.host_baud = cfg.baud;
  std::int64_t t = bring_up(drv, dev, 0);
  drv.start(t, cfg.baud);
  t = bring_up(drv, dev, t);
  ASSERT_EQ(drv.state(), SickDriver::State::kStreaming);
  EXPECT_EQ(dev.scanner_baud, 500000);
  EXPECT_EQ(dev.host_baud, 500000);
  EXPECT_EQ(drv.baud(), 500000);
  EXPECT_TRUE(dev.streaming);
  EXPECT_EQ(dev.eeprom_writes, 1);
  EXPECT_EQ(drv.counters().eeprom_writes, 1u);
  EXPECT_EQ(dev.config.measuring_mode(), 0x03);
  EXPECT_TRUE(dev.config.units_mm());
  EXPECT_TRUE(dev.config.availability() & sick::kAvailabilityRealTimeIndex);
  // The order of the reference: status, stop, baud, status, variant, config, install, write, stream.
  const std::vector<std::uint8_t> expect = {0x31, 0x20, 0x20, 0x31, 0x3B, 0x74, 0x20, 0x77, 0x20};
  EXPECT_EQ(dev.commands, expect);

  // Restart (as after a reconnect): the scanner is already at 500000 and configured.
  dev.commands.clear();
  drv.start(t, cfg.baud);
  bring_up(drv, dev, t);
  EXPECT_EQ(drv.state(), SickDriver::State::kStreaming);
  EXPECT_EQ(dev.eeprom_writes, 1);  // EEPROM not written again
  const std::vector<std::uint8_t> again = {0x31, 0x20, 0x3B, 0x74, 0x20};
  EXPECT_EQ(dev.commands, again);
}

TEST(SickDriver, WrongPasswordIsReportedAndRetried) {
  fakes::FakeSick dev;
  ScanRecorder rec;
  SickDriverConfig cfg;
  cfg.password = "WRONG";
  SickDriver drv(cfg, dev, rec);
  dev.host_baud = cfg.baud;
  drv.start(0, cfg.baud);
  bring_up(drv, dev, 0, 500);
  EXPECT_NE(drv.state(), SickDriver::State::kStreaming);
  EXPECT_EQ(dev.eeprom_writes, 0);
  EXPECT_NE(drv.last_error().find("password"), std::string::npos);
}

namespace {
// Streams n scans of the fake through the driver with arrival delays from `delay_us`.
template <typename Delay>
std::vector<std::int64_t> stream(SickDriver& drv, fakes::FakeSick& dev, std::int64_t t0, int n,
                                 Delay&& delay_us, std::vector<int> corrupt = {}) {
  const auto g = *lasercam::scan_geometry(180, 50);
  const double period = g.scan_period_s() * 1e6, dur = g.duration_s() * 1e6;
  std::vector<std::int64_t> truth;
  for (int i = 0; i < n; ++i) {
    const double first = t0 + i * period;
    auto bytes = dev.scan(static_cast<std::uint16_t>(1000 + i), static_cast<std::uint16_t>(1000 + i));
    const double tx = bytes.size() * 10e6 / 500000;
    if (std::find(corrupt.begin(), corrupt.end(), i) != corrupt.end()) bytes[300] ^= 0x40;
    const auto arrival = static_cast<std::int64_t>(first + dur + tx + delay_us(i));
    drv.on_bytes(bytes, arrival);
    drv.tick(arrival);
    truth.push_back(static_cast<std::int64_t>(std::llround(first)));
  }
  return truth;
}
}  // namespace

TEST(SickDriver, ScanTimesOnTheMirrorGridDespiteLateArrivals) {
  for (bool rti : {true, false}) {
    fakes::FakeSick dev;
    ScanRecorder rec;
    SickDriverConfig cfg;
    cfg.realtime_index = rti;
    SickDriver drv(cfg, dev, rec);
    dev.host_baud = cfg.baud;
    drv.start(0, cfg.baud);
    const std::int64_t t = bring_up(drv, dev, 0);
    ASSERT_EQ(drv.state(), SickDriver::State::kStreaming);
    std::mt19937 rng(5);
    std::exponential_distribution<double> late(1.0 / 3000.0);  // mean 3 ms late
    const auto truth = stream(drv, dev, t + 50'000, 300, [&](int i) {
      return i % 37 == 5 ? 18'000.0 : late(rng);  // and now and then very late
    });
    ASSERT_EQ(rec.timings.size(), truth.size() - cfg.warmup_scans);
    double worst = 0, worst_late = 0;
    for (std::size_t k = 0; k < rec.timings.size(); ++k) {
      const auto& tm = rec.timings[k];
      const std::int64_t want = truth[k + cfg.warmup_scans];
      const double err = std::abs(static_cast<double>(tm.first_beam_mono_us - want));
      worst = std::max(worst, err);
      if (k >= 64) worst_late = std::max(worst_late, err);
      EXPECT_EQ(tm.geometry.nbeams, 361);
      EXPECT_NEAR(rec.first_range[k], (1000 + k + cfg.warmup_scans) / 1000.0, 1e-4);
    }
    // The envelope of the first few is the least late of them (here ~0.3 ms of 3 ms mean
    // delays); once the window holds 64 the grid is pinned within tens of us.
    EXPECT_LT(worst, 1000.0) << "rti " << rti;
    EXPECT_LT(worst_late, 50.0) << "rti " << rti;
    // Without the grid, the raw estimate is off by the delay.
    EXPECT_GT(rec.timings.back().latency_us, 14'000);
  }
}

TEST(SickDriver, RawTimingWithoutTheGrid) {
  fakes::FakeSick dev;
  ScanRecorder rec;
  SickDriverConfig cfg;
  cfg.grid_timing = false;
  cfg.latency_us = 500;
  SickDriver drv(cfg, dev, rec);
  dev.host_baud = cfg.baud;
  drv.start(0, cfg.baud);
  const std::int64_t t = bring_up(drv, dev, 0);
  const auto truth = stream(drv, dev, t + 50'000, 20, [](int) { return 500.0; });
  ASSERT_EQ(rec.timings.size(), 20u);  // no warm-up without the grid
  for (std::size_t k = 0; k < truth.size(); ++k) {
    // arrival - transmission (14.64 ms) - latency offset - sweep duration = the first beam
    EXPECT_NEAR(static_cast<double>(rec.timings[k].first_beam_mono_us), truth[k], 2.0);
    EXPECT_EQ(rec.timings[k].latency_us, 734 * 20 + 500);  // 734 bytes (with the index)
  }
}

TEST(SickDriver, CorruptedTelegramsAreCountedNeverPublished) {
  fakes::FakeSick dev;
  ScanRecorder rec;
  SickDriverConfig cfg;
  SickDriver drv(cfg, dev, rec);
  dev.host_baud = cfg.baud;
  drv.start(0, cfg.baud);
  const std::int64_t t = bring_up(drv, dev, 0);
  stream(drv, dev, t + 50'000, 60, [](int) { return 100.0; }, {20, 21, 40});
  EXPECT_EQ(drv.framer_counters().crc_errors, 3u);
  EXPECT_EQ(rec.timings.size(), 60u - 3u - cfg.warmup_scans);
  for (float r : rec.first_range) {
    const double i = std::round((r - 1.0) * 1000.0);
    EXPECT_NE(i, 20);
    EXPECT_NE(i, 40);
  }
}

TEST(SickDriver, SilentStreamReinitialises) {
  fakes::FakeSick dev;
  ScanRecorder rec;
  SickDriverConfig cfg;
  SickDriver drv(cfg, dev, rec);
  dev.host_baud = cfg.baud;
  drv.start(0, cfg.baud);
  std::int64_t t = bring_up(drv, dev, 0);
  ASSERT_EQ(drv.state(), SickDriver::State::kStreaming);
  t += 10 * 26'667 + 10'000;
  drv.tick(t);
  EXPECT_EQ(drv.counters().reinits, 1u);
  EXPECT_EQ(drv.state(), SickDriver::State::kProbing);
  bring_up(drv, dev, t);
  EXPECT_EQ(drv.state(), SickDriver::State::kStreaming);
}

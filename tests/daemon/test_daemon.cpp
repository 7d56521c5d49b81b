// lasercamd's pure logic without devices: the SICK and PowerCube drivers against in-process
// fakes, the scan clock, the sweep controller, the config, the LCM publisher on memq://.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <string>

#include "daemon_config.hpp"
#include "fakes.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "powercube_driver.hpp"
#include "publisher.hpp"
#include "scan_clock.hpp"
#include "sick_driver.hpp"
#include "sweep_controller.hpp"
#include "trapezoid.hpp"

using namespace lasercamd;
namespace sick = lasercam::sick;
namespace pc = lasercam::powercube;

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

// ---------------------------------------------------------------------------------------

namespace {
struct TiltRecorder final : TiltListener {
  std::vector<TiltReading> readings;
  int faults = 0;
  void on_tilt(const TiltReading& r) override { readings.push_back(r); }
  void on_tilt_fault() override { ++faults; }
};

// 5 ms ticks; the fake answers 1 ms after each request.
std::int64_t run_cube(PowerCubeDriver& drv, fakes::FakeCube& dev, std::int64_t t, int steps) {
  for (int i = 0; i < steps; ++i) {
    t += 5'000;
    drv.tick(t);
    const auto b = dev.take();
    if (!b.empty()) drv.on_bytes(b, t + 1'000);
  }
  return t;
}
}  // namespace

TEST(PowerCubeDriver, BringUpMovePollAndRecover) {
  fakes::FakeCube dev;
  TiltRecorder rec;
  PowerCubeDriverConfig cfg;
  PowerCubeDriver drv(cfg, dev, rec);
  drv.start(0);
  std::int64_t t = run_cube(drv, dev, 0, 40);
  ASSERT_TRUE(drv.ready());
  EXPECT_EQ(dev.homes, 1);
  EXPECT_EQ(dev.resets, 0);

  // Polled at 50 Hz, stamped at the midpoint of request and reply.
  rec.readings.clear();
  t = run_cube(drv, dev, t, 200);  // 1 s
  EXPECT_NEAR(static_cast<double>(rec.readings.size()), 50.0, 2.0);
  EXPECT_EQ(rec.readings.back().round_trip_us, 1'000 + 0);
  for (const auto& r : rec.readings) EXPECT_TRUE(r.state & pc::state::kHomeOk);

  drv.move_to(0.25f);
  t = run_cube(drv, dev, t, 4);
  EXPECT_EQ(dev.moves, 1);
  EXPECT_FLOAT_EQ(dev.target, 0.25f);
  t = run_cube(drv, dev, t, 10);
  EXPECT_TRUE(rec.readings.back().state & pc::state::kMotion);
  dev.arrive();
  t = run_cube(drv, dev, t, 10);
  EXPECT_FLOAT_EQ(rec.readings.back().position_rad, 0.25f);
  EXPECT_FALSE(rec.readings.back().state & pc::state::kMotion);

  // The module enters its error state: halt, reset, re-home, resume; counted.
  dev.state |= pc::state::kError;
  t = run_cube(drv, dev, t, 60);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(drv.counters().errors, 1u);
  EXPECT_EQ(drv.counters().recoveries, 1u);
  EXPECT_EQ(dev.halts, 1);
  EXPECT_EQ(dev.resets, 1);
  EXPECT_EQ(dev.homes, 2);
  EXPECT_EQ(rec.faults, 1);

  // The module stops answering (unplugged): timeouts, then found again.
  dev.silent = true;
  t = run_cube(drv, dev, t, 200);
  EXPECT_FALSE(drv.ready());
  EXPECT_GE(drv.counters().timeouts, 5u);
  dev.silent = false;
  t = run_cube(drv, dev, t, 100);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(rec.faults, 2);
}

// The daemon sleeps until next_due_us() and leaves the port unread while a poll's reply is
// still short of its smallest size: driven only at those times, the driver still polls at
// 50 Hz, moves at once, and times every reading exactly.
TEST(PowerCubeDriver, DrivenOnlyWhenDueAndWhenTheReplyCanBeWhole) {
  fakes::FakeCube dev;
  TiltRecorder rec;
  PowerCubeDriver drv(PowerCubeDriverConfig{}, dev, rec);
  drv.start(0);
  std::int64_t t = run_cube(drv, dev, 0, 40);
  ASSERT_TRUE(drv.ready());
  rec.readings.clear();
  constexpr std::int64_t kByteUs = 260;  // 38400 baud
  int wakes = 0;
  bool moved = false;
  std::size_t checked = 0;
  const std::int64_t end = t + 1'000'000;
  while (t < end) {
    const std::int64_t due = drv.next_due_us();
    ASSERT_LT(due, std::numeric_limits<std::int64_t>::max());
    t = std::max(t, due);
    ++wakes;
    drv.tick(t);
    const auto reply = dev.take();
    if (reply.empty()) continue;
    // The reply comes a byte at a time from 1 ms after the request; the loop is woken by its
    // first byte, then holds the port as lasercamd does (until 0.5 ms before the smallest
    // reply can be whole, when that saves anything) or wakes on the next byte.
    const std::int64_t a0 = t + 1'000;
    std::int64_t now = a0;
    std::size_t k = 0;
    while (k < reply.size()) {
      const auto upto = std::min(reply.size(), static_cast<std::size_t>((now - a0) / kByteUs) + 1);
      ++wakes;
      drv.on_bytes(std::span(reply).subspan(k, upto - k), now);
      k = upto;
      const auto rest_us = static_cast<std::int64_t>(drv.poll_reply_bytes_missing()) * kByteUs;
      now = rest_us > 1'000 ? now + rest_us - 500 : a0 + static_cast<std::int64_t>(k) * kByteUs;
    }
    // Stamped when its last byte came, as if every byte had been read on arrival.
    if (!rec.readings.empty() && rec.readings.size() != checked) {
      EXPECT_EQ(rec.readings.back().round_trip_us, 1'000 + static_cast<std::int64_t>(reply.size() - 1) * kByteUs);
      checked = rec.readings.size();
    }
    if (!moved && rec.readings.size() == 25) {
      drv.move_to(0.2f);
      EXPECT_EQ(drv.next_due_us(), 0) << "a move goes out at once";
      moved = true;
    }
  }
  EXPECT_NEAR(static_cast<double>(rec.readings.size()), 50.0, 1.0);
  EXPECT_EQ(dev.moves, 1);
  // Each poll: its own wake-up, and its reply (13 or 14 bytes with an escape) read in 5
  // pieces at most, not one per byte.
  EXPECT_LE(wakes, 6 * 52);
  EXPECT_GE(checked, 49u);
}

TEST(PowerCubeDriver, StartsWithAnErrorStateResetsFirst) {
  fakes::FakeCube dev;
  dev.state = pc::state::kError;
  TiltRecorder rec;
  PowerCubeDriver drv(PowerCubeDriverConfig{}, dev, rec);
  drv.start(0);
  run_cube(drv, dev, 0, 60);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(dev.resets, 1);
  EXPECT_EQ(dev.homes, 1);
}

// ---------------------------------------------------------------------------------------

namespace {
struct Sink final : SweepSink {
  std::vector<lasercam::laser_scan_t> scans;
  std::vector<lasercam::tilt_state_t> tilts;
  std::vector<lasercam::sweep_t> sweeps;
  void publish_scan(const lasercam::laser_scan_t& m) override { scans.push_back(m); }
  void publish_tilt(const lasercam::tilt_state_t& m) override { tilts.push_back(m); }
  void publish_sweep(const lasercam::sweep_t& m) override { sweeps.push_back(m); }
};
struct Tilt final : TiltCommand {
  bool ready = true;
  std::vector<float> moves;
  [[nodiscard]] bool tilt_ready() const override { return ready; }
  void tilt_move_to(float t) override { moves.push_back(t); }
};

// The controller against a scripted arm: positioning, dwell, sweeps from -0.2 to 0.2 rad at
// 0.2 rad/s (2 s each), readings every 20 ms, a scan every 26.667 ms, frames at 10 fps.
struct Bench {
  SweepConfig cfg;
  Sink sink;
  Tilt tilt;
  SweepController ctl;
  sick::Scan scan;
  lasercam::ScanGeometry g = *lasercam::scan_geometry(180, 50);
  float pos = 0;
  float target = 0;
  std::int64_t move_start = 0;
  float move_from = 0;
  bool moving = false;
  std::int64_t next_scan = 0, next_reading = 0, next_frame = 0;
  int images = 0;
  std::vector<std::pair<std::int64_t, float>> truth;  // scan first beam, tilt mid
  std::vector<float> pos_ms;                           // the arm, every millisecond
  // As the daemon drives it: tick after every event and at next_due_us() only (else every
  // 5 ms, as the old 5 ms loop did).
  bool due_driven = false;
  int due_ticks = 0;    // ticks at next_due_us()
  int stuck_ticks = 0;  // ticks at next_due_us() after which it was still due (a spin)

  static SweepConfig config() {
    SweepConfig c;
    c.tilt_min_rad = -0.2f;
    c.tilt_max_rad = 0.2f;
    return c;
  }
  Bench() : cfg(config()), ctl(cfg, lasercam::DaemonClock(0), sink, tilt) {
    scan.count = 361;
    scan.units_mm = true;
  }
  float arm_at(std::int64_t t) const {
    if (!moving) return pos;
    const double s = std::min(1.0, (t - move_start) / 1e6 * 0.2 / std::max(1e-6, static_cast<double>(std::fabs(target - move_from))));
    return static_cast<float>(move_from + s * (target - move_from));
  }
  void run(std::int64_t until) {
    for (std::int64_t t = 0; t <= until; t += 1'000) {
      bool event = false;
      if (!tilt.moves.empty() && (!moving || tilt.moves.back() != target)) {
        move_from = arm_at(t);
        target = tilt.moves.back();
        move_start = t;
        moving = true;
        tilt.moves.clear();
      }
      if (moving && arm_at(t) == target) {
        pos = target;
        moving = false;
      }
      if (moving) pos = arm_at(t);
      pos_ms.push_back(pos);
      if (t >= next_reading) {
        TiltReading r;
        r.mono_us = t;
        r.position_rad = pos;
        r.state = moving ? pc::state::kMotion : 0;
        ctl.on_tilt(r, t);
        event = true;
        next_reading = t + 20'000;
      }
      if (t >= next_scan + 40'000) {  // arrives 40 ms after its first beam
        ScanTiming tm;
        tm.geometry = g;
        tm.first_beam_mono_us = next_scan;
        tm.arrival_mono_us = t;
        ctl.on_scan(scan, tm, t);
        event = true;
        const auto mid_ms = (next_scan + static_cast<std::int64_t>(g.mid_time_s() * 1e6)) / 1000;
        truth.emplace_back(next_scan, pos_ms[static_cast<std::size_t>(mid_ms)]);
        next_scan += 26'667;
      }
      if (t >= next_frame) {
        event = true;
        if (auto use = ctl.offer_frame(t - 10'000, 8'000)) {
          ++images;
          EXPECT_EQ(use->sweep_id, images - 1);  // the image of the next sweep, in order
          ctl.frame_used(t);
        }
        next_frame = t + 100'000;
      }
      if (!due_driven) {
        if (t % 5'000 == 0) ctl.tick(t);
      } else {
        if (event) ctl.tick(t);
        if (t >= ctl.next_due_us()) {
          ++due_ticks;
          ctl.tick(t);
          if (ctl.next_due_us() <= t) ++stuck_ticks;
        }
      }
    }
  }
};
}  // namespace

TEST(SweepController, SweepsImagesScanIdsAndTilts) {
  Bench b;
  b.run(12'000'000);
  // Positioning to -0.2 (1 s), then sweeps of 2 s with a dwell: at least 4 closed.
  ASSERT_GE(b.sink.sweeps.size(), 4u);
  EXPECT_EQ(b.images, static_cast<int>(b.sink.sweeps.size()) + (b.ctl.current_sweep() >= 0 ? 1 : 0));
  for (std::size_t k = 0; k < b.sink.sweeps.size(); ++k) {
    const auto& s = b.sink.sweeps[k];
    EXPECT_EQ(s.sweep_id, static_cast<int>(k));
    EXPECT_NEAR(s.end_utime - s.start_utime, 2'000'000, 60'000);
    EXPECT_NEAR(std::fabs(s.end_tilt_rad - s.start_tilt_rad), 0.4, 0.01);
    EXPECT_GT(s.image_utime, 0);
    EXPECT_LT(s.image_utime, s.start_utime);
    EXPECT_NEAR(s.nscans, 75, 2);
  }
  // Scans: seq without gaps, tilt at mid-scan interpolated from the readings.
  ASSERT_EQ(b.sink.scans.size(), b.truth.size());
  std::map<int, int> per_sweep;
  double err_sum = 0;
  for (std::size_t i = 0; i < b.sink.scans.size(); ++i) {
    const auto& m = b.sink.scans[i];
    EXPECT_EQ(m.seq, static_cast<std::int64_t>(i));
    EXPECT_EQ(m.utime, b.truth[i].first);
    // Linear between readings (exact while moving); across a stop, at most v * 10 ms.
    EXPECT_NEAR(m.tilt_mid_rad, b.truth[i].second, 2.1e-3);
    err_sum += std::fabs(m.tilt_mid_rad - b.truth[i].second);
    ++per_sweep[m.sweep_id];
  }
  EXPECT_LT(err_sum / b.sink.scans.size(), 1e-4);
  for (const auto& s : b.sink.sweeps) EXPECT_EQ(per_sweep[s.sweep_id], s.nscans);
  EXPECT_GT(per_sweep[-1], 0);  // positioning and dwells
  EXPECT_EQ(b.sink.tilts.size(), 601u);
}

// The daemon ticks the controller only after events and at its next_due_us(): the same
// sweeps, images, scans and tilts as ticking it every 5 ms, and a due time is never one that
// a tick leaves still due (the loop would spin).
TEST(SweepController, DeadlinesDriveItAsATickDid) {
  Bench ticked;
  ticked.run(12'000'000);
  Bench due;
  due.due_driven = true;
  due.run(12'000'000);
  EXPECT_EQ(due.stuck_ticks, 0);
  EXPECT_GT(due.due_ticks, 0);  // the dwells end on their deadlines
  EXPECT_LT(due.due_ticks, 100);  // ... and little else: not a tick in disguise
  ASSERT_EQ(due.sink.sweeps.size(), ticked.sink.sweeps.size());
  for (std::size_t k = 0; k < due.sink.sweeps.size(); ++k) {
    // A sweep starts when its dwell is over: on the deadline, no longer on the next 5 ms tick.
    EXPECT_LE(due.sink.sweeps[k].start_utime, ticked.sink.sweeps[k].start_utime);
    EXPECT_GT(due.sink.sweeps[k].start_utime, ticked.sink.sweeps[k].start_utime - 5'000);
    EXPECT_NEAR(due.sink.sweeps[k].nscans, ticked.sink.sweeps[k].nscans, 1);
  }
  EXPECT_EQ(due.images, ticked.images);
  ASSERT_EQ(due.sink.scans.size(), ticked.sink.scans.size());
  for (std::size_t i = 0; i < due.sink.scans.size(); ++i) {
    EXPECT_EQ(due.sink.scans[i].utime, ticked.sink.scans[i].utime);
    EXPECT_NEAR(due.sink.scans[i].tilt_mid_rad, due.truth[i].second, 2.1e-3);
  }
  EXPECT_EQ(due.sink.tilts.size(), ticked.sink.tilts.size());
}

TEST(SweepController, TiltFaultClosesTheSweep) {
  Bench b;
  b.run(2'500'000);  // inside sweep 0
  ASSERT_EQ(b.ctl.current_sweep(), 0);
  b.tilt.ready = false;
  b.ctl.on_tilt_fault(2'500'000);
  b.ctl.tick(3'000'000);
  ASSERT_EQ(b.sink.sweeps.size(), 1u);
  EXPECT_EQ(b.sink.sweeps[0].sweep_id, 0);
  EXPECT_EQ(b.ctl.phase(), SweepController::Phase::kWaitingTilt);
}

// ---------------------------------------------------------------------------------------

TEST(DaemonConfig, ShippedFilesParse) {
  for (const char* f : {"/daemon/lasercamd.example.toml", "/sim/lasercamd-sim.toml"}) {
    auto c = load_config(std::string(LASERCAM_SOURCE_DIR) + f);
    ASSERT_TRUE(c) << f << ": " << c.error().to_string();
  }
  auto c = load_config(std::string(LASERCAM_SOURCE_DIR) + "/sim/lasercamd-sim.toml");
  EXPECT_EQ(c->sick.baud, 500000);
  EXPECT_EQ(c->sick.fov_deg, 180);
  EXPECT_EQ(c->sick.resolution_cdeg, 50);
  EXPECT_EQ(c->sick.measuring_mode, 0x03);
  EXPECT_TRUE(c->sick.units_mm);
  EXPECT_EQ(c->camera.device, "unix:/run/lasercam-sim/camera.sock");
  EXPECT_EQ(c->sick_device, "/run/lasercam-sim/sick");
  EXPECT_EQ(c->powercube_device, "/run/lasercam-sim/powercube");
  EXPECT_TRUE(c->sweep.camera_enabled);
}

TEST(DaemonConfig, ErrorsNameLineAndKey) {
  auto c = parse_config("[sick]\nbaud = 115200\n[powercube]\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().line, 2);
  EXPECT_EQ(c.error().key, "sick.baud");
  c = parse_config("[sick]\n[powercube]\nmodul_id = 3\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().key, "powercube.modul_id");
  c = parse_config("[sick]\n[powercube]\n[camera]\ndevice = \"video0\"\n", "x.toml");
  ASSERT_FALSE(c);
  EXPECT_EQ(c.error().key, "camera.device");
  c = parse_config("[powercube]\n", "x.toml");
  ASSERT_FALSE(c);  // [sick] is required
}

// Found by fuzz_daemon_config: a timeout of inf or nan was cast to an integer before its
// range error was returned (undefined behaviour); now only the error comes back.
TEST(DaemonConfig, NonFiniteTimesAreErrorsNotCasts) {
  for (const char* text : {"[sick]\n[powercube]\n[sweep]\nimage_timeout_s = inf\n",
                           "[sick]\nreply_timeout_s = nan\n[powercube]\n",
                           "[sick]\n[powercube]\n[sweep]\ndwell_s = -inf\n"}) {
    auto c = parse_config(text, "x.toml");
    ASSERT_FALSE(c) << text;
    EXPECT_NE(c.error().key.find("_s"), std::string::npos) << c.error().key;
  }
}

TEST(DaemonBinary, CheckConfigExitStatus) {
  const std::string bin = std::string(LASERCAM_BINARY_DIR) + "/daemon/lasercamd";
  if (!std::ifstream(bin)) GTEST_SKIP() << "lasercamd not built";
  const std::string good = bin + " --check-config " + LASERCAM_SOURCE_DIR + "/sim/lasercamd-sim.toml >/dev/null 2>&1";
  EXPECT_EQ(WEXITSTATUS(std::system(good.c_str())), 0);
  const std::string bad_path = std::string(LASERCAM_BINARY_DIR) + "/tests/daemon/bad.toml";
  std::ofstream(bad_path) << "[sick]\nbaud = 7\n[powercube]\n";
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --check-config " + bad_path + " 2>/dev/null").c_str())), 78);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --config /nonexistent.toml 2>/dev/null").c_str())), 78);
  EXPECT_EQ(WEXITSTATUS(std::system((bin + " --bogus 2>/dev/null").c_str())), 2);
}

TEST(Publisher, MemqRoundTrip) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  struct Handler {
    std::vector<lasercam::laser_scan_t> got;
    void on(const lcm::ReceiveBuffer*, const std::string&, const lasercam::laser_scan_t* m) {
      got.push_back(*m);
    }
  } h;
  pub->lcm().subscribe("LASER_SCAN", &Handler::on, &h);
  lasercam::laser_scan_t m{};
  m.utime = 123;
  m.seq = 7;
  m.nbeams = 3;
  m.range_m = {1.f, 2.f, 3.f};
  m.reflectivity = {0, 1, 3};
  m.code = {0, 0, int8_t(lasercam::laser_scan_t::CODE_DAZZLE)};
  ASSERT_TRUE(pub->publish(channel::kLaserScan, m));
  pub->lcm().handleTimeout(100);
  ASSERT_EQ(h.got.size(), 1u);
  EXPECT_EQ(h.got[0].seq, 7);
  EXPECT_EQ(h.got[0].range_m[2], 3.f);
  EXPECT_EQ(h.got[0].code[2], int8_t(lasercam::laser_scan_t::CODE_DAZZLE));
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

TEST(Trapezoid, ProfileAndInverse) {
  const Trapezoid t{-0.2618, 0.2618, 0.349, 0.698};  // 30 deg at 20 deg/s, 40 deg/s^2
  EXPECT_NEAR(t.duration(), 0.5236 / 0.349 + 0.349 / 0.698, 1e-9);
  EXPECT_DOUBLE_EQ(t.position(0), -0.2618);
  EXPECT_DOUBLE_EQ(t.position(t.duration() + 1), 0.2618);
  for (double s = 0.01; s < t.duration(); s += 0.05) {
    EXPECT_NEAR(t.time_at(t.position(s)), s, 1e-9);
  }
  const Trapezoid tri{0.1, 0.0, 1.0, 1.0};  // too short to reach the velocity
  EXPECT_NEAR(tri.peak_velocity(), std::sqrt(0.1), 1e-12);
  EXPECT_NEAR(tri.position(tri.duration() / 2), 0.05, 1e-12);
  EXPECT_NEAR(tri.time_at(0.05), tri.duration() / 2, 1e-9);
}

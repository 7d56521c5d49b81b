// The sweep controller on a scripted arm (nodding, images, sweep ids, tilt at mid-scan), driven
// by a tick or by its deadlines; the FRAMP trapezoid it models moves with.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <vector>

#include "lasercam/laser_scan_t.hpp"
#include "sweep_controller.hpp"
#include "trapezoid.hpp"

using namespace lasercamd;
namespace sick = lasercam::sick;
namespace pc = lasercam::powercube;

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
  std::int64_t arrived_us = -1;                       // the reading that began the current dwell
  std::vector<std::int64_t> image_after_arrival_us;   // each image's exposure start after it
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
  explicit Bench(SweepConfig c = config())
      : cfg(c), ctl(cfg, lasercam::DaemonClock(0), sink, tilt) {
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
        const bool was_dwelling = ctl.phase() == SweepController::Phase::kDwelling;
        ctl.on_tilt(r, t);
        if (!was_dwelling && ctl.phase() == SweepController::Phase::kDwelling) arrived_us = t;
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
          image_after_arrival_us.push_back(t - 10'000 - arrived_us);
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

// A frame exposed within image_guard_us of the arm's arrival is not the next sweep's image
// (its stamp may lag the exposure, the arm may still be settling): the first one exposed
// after the guard is. Frames come every 100 ms, so without the guard some image would be
// exposed within 50 ms of the arrival.
TEST(SweepController, TheImageIsExposedAfterTheGuard) {
  for (const std::int64_t guard : {std::int64_t{0}, std::int64_t{50'000}, std::int64_t{120'000}}) {
    SweepConfig c = Bench::config();
    c.image_guard_us = guard;
    Bench b(c);
    b.run(12'000'000);
    ASSERT_GE(b.image_after_arrival_us.size(), 5u) << "guard " << guard;
    std::int64_t earliest = INT64_MAX;
    for (const std::int64_t d : b.image_after_arrival_us) {
      EXPECT_GE(d, guard) << "guard " << guard;
      EXPECT_LT(d, guard + 100'000)
          << "guard " << guard << ": the first frame after it, not a later one";
      earliest = std::min(earliest, d);
    }
    std::printf("guard %lld us: %zu images, the earliest exposed %lld us after the arrival\n",
                static_cast<long long>(guard), b.image_after_arrival_us.size(),
                static_cast<long long>(earliest));
    if (guard == 0) {
      EXPECT_LT(earliest, 50'000) << "the bench puts some frame within 50 ms of an arrival";
    }
    EXPECT_EQ(b.images,
              static_cast<int>(b.sink.sweeps.size()) + (b.ctl.current_sweep() >= 0 ? 1 : 0));
  }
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

// What the daemon must show on the real chain (issue 4): the simulator, lasercamd and a real
// lcm-logger in a private network namespace (tests/e2e/run_chain.sh, ctest fixtures). Built
// three times: E2E_SCENE_DIR names the run, E2E_FAULTS marks the run with injected faults.
// Checks that only apply to one kind of run are compiled only into that run's binary, so a
// run lists (and reports) only what it checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "e2e_log.hpp"

namespace {

constexpr double kScanRateHz = 37.5;  // 180 deg at 0.5 deg: two 75 Hz revolutions a scan
constexpr double kTiltRateHz = 50.0;  // sim/lasercamd-sim.toml poll_hz
constexpr double kDeg = std::numbers::pi / 180.0;

const e2e::Run& run() {
  static const e2e::Run r = e2e::load(E2E_SCENE_DIR, E2E_FIXTURE);
  return r;
}

#define NEED_RUN()                                   \
  do {                                               \
    if (!run().ok) GTEST_SKIP() << run().why;        \
  } while (0)

const e2e::Run::TruthScan* nearest_truth(std::int64_t utime) {
  const auto& t = run().truth_scans;
  auto it = std::lower_bound(t.begin(), t.end(), utime,
                             [](const e2e::Run::TruthScan& a, std::int64_t u) { return a.utime < u; });
  const e2e::Run::TruthScan* best = nullptr;
  if (it != t.end()) best = &*it;
  if (it != t.begin() && (!best || utime - std::prev(it)->utime < best->utime - utime)) best = &*std::prev(it);
  return best;
}

}  // namespace

TEST(E2e, DaemonStopsCleanlyWithinTwoSeconds) {
  NEED_RUN();
  EXPECT_EQ(run().daemon_rc, 0);
  EXPECT_GE(run().daemon_stop_ms, 0);
  EXPECT_LT(run().daemon_stop_ms, 2000);
}

// What the simulator saw after lasercamd got SIGTERM (run_chain.sh keeps the simulator
// running alone for 2 s after the daemon exits). The reference instant is the daemon's last
// LASERCAMD_STATUS, which shutdown() publishes just after writing the stop-stream and halt
// requests: it is on the daemon clock, which agrees with the truth's (the scan times match
// within 1 ms, ScanTimesAndTiltsAgreeWithTruth); the wall-clock times run_chain.sh takes
// are not (the host's realtime clock may be stepped during a run). After it: no scan
// telegram began later than two scan periods (53 ms: the one on the line, the stop request
// behind it), and the tilt was halted: no sweep began, and the sweep in progress, if any,
// was cut short within the same 53 ms (the simulator ends a sweep where a halt stops it; a
// sweep left moving would end later or, being unfinished, be missing from sweeps.csv).
TEST(E2e, CleanStopSeenInTheSimulatorsTruth) {
  NEED_RUN();
  const e2e::Run& r = run();
  ASSERT_GT(r.sigterm_utime, 0) << "no stop_utime from run_chain.sh";
  ASSERT_GE(r.sim_stop_utime - r.daemon_exit_utime, 1'500'000) << "the simulator did not run on";
  ASSERT_FALSE(r.truth_scans.empty());
  ASSERT_FALSE(r.status.empty());
  ASSERT_FALSE(r.scans.empty());
  const std::int64_t stop = r.status.back().utime;  // stop and halt were written just before
  ASSERT_GE(stop, r.scans.back().utime) << "the last status is not the shutdown's";
  constexpr std::int64_t kTwoScansUs = 53'333;
  const auto& last = r.truth_scans.back();
  std::printf("daemon's stop (last status) at 0; last scan the simulator sent at %+.1f ms; the "
              "simulator ran on %.1f s after lasercamd exited (%.1f ms after SIGTERM)\n",
              (last.utime - stop) / 1e3, (r.sim_stop_utime - r.daemon_exit_utime) / 1e6,
              (r.daemon_exit_utime - r.sigterm_utime) / 1e3);
  // It was streaming up to the stop ...
  EXPECT_GT(last.utime, stop - 1'000'000);
  // ... and then stopped: some 75 more scans would have come in the 2 s after.
  EXPECT_LE(last.utime, stop + kTwoScansUs);
  int in_progress = -1;  // the sweep of the last scans before the stop
  for (auto it = r.truth_scans.rbegin(); it != r.truth_scans.rend() && it->utime > stop - 100'000; ++it) {
    if (it->sweep >= 0) {
      in_progress = it->sweep;
      break;
    }
  }
  bool in_progress_ended = false;
  for (const auto& sw : r.truth_sweeps) {
    EXPECT_LE(sw.start, stop + kTwoScansUs) << "sweep " << sw.sweep << " began after the stop";
    EXPECT_LE(sw.end, stop + kTwoScansUs) << "sweep " << sw.sweep << " moved on after the stop";
    if (sw.sweep == in_progress) {
      in_progress_ended = true;
      std::printf("sweep %d in progress at the stop: halted at %+.1f ms, at %.3f rad\n", sw.sweep,
                  (sw.end - stop) / 1e3, sw.end_tilt);
    }
  }
  if (in_progress >= 0) {
    EXPECT_TRUE(in_progress_ended) << "sweep " << in_progress << " was never ended (not halted)";
  } else {
    std::printf("no sweep in progress at the stop (the arm was between sweeps)\n");
  }
}

TEST(E2e, ScansWithoutSequenceGaps) {
  NEED_RUN();
  const auto& s = run().scans;
  ASSERT_GT(s.size(), 200u);
  for (std::size_t i = 1; i < s.size(); ++i) ASSERT_EQ(s[i].seq, s[i - 1].seq + 1) << i;
  for (const auto& m : s) {
    ASSERT_EQ(m.nbeams, 361);
    ASSERT_EQ(m.interlace, 2);
    ASSERT_EQ(m.measuring_mode, 3);
    ASSERT_EQ(m.units_mm, 1);
  }
}

#if !E2E_FAULTS  // faults interrupt the stream on purpose
TEST(E2e, ScanRateIsTheMirrorLimit) {
  NEED_RUN();
  const auto& s = run().scans;
  ASSERT_GT(s.size(), 200u);
  const double span_s = (s.back().utime - s.front().utime) / 1e6;
  const double rate = (s.size() - 1) / span_s;
  RecordProperty("scan_rate_hz", std::to_string(rate));
  // At 500000 baud a 732-byte telegram takes 14.6 ms < the 26.7 ms scan: the mirror limits.
  EXPECT_NEAR(rate, kScanRateHz, 0.02 * kScanRateHz);
  // And the simulator sent every scan it swept (no scan skipped by the line).
  std::size_t late = 0;
  for (std::size_t i = 1; i < s.size(); ++i) late += (s[i].utime - s[i - 1].utime) > 40'000;
  EXPECT_EQ(late, 0u);
}
#endif

TEST(E2e, ScanTimesAndTiltsAgreeWithTruth) {
  NEED_RUN();
  ASSERT_FALSE(run().truth_scans.empty());
  double worst_dt_us = 0, worst_tilt_deg = 0, sum_dt = 0;
  std::size_t matched = 0, tilt_checked = 0;
  for (const auto& m : run().scans) {
    const auto* t = nearest_truth(m.utime);
    ASSERT_NE(t, nullptr);
    const double dt = std::abs(static_cast<double>(m.utime - t->utime));
    // Every published scan is one the simulator sent (faults never yield a made-up scan).
    ASSERT_LT(dt, 1000.0) << "scan seq " << m.seq << " is " << dt << " us from any truth scan";
    worst_dt_us = std::max(worst_dt_us, dt);
    sum_dt += dt;
    ++matched;
    if (std::isfinite(m.tilt_mid_rad)) {
      const double dtilt = std::abs(m.tilt_mid_rad - t->tilt_mid) / kDeg;
      worst_tilt_deg = std::max(worst_tilt_deg, dtilt);
      ++tilt_checked;
      EXPECT_LT(dtilt, 0.1) << "scan seq " << m.seq;
    }
  }
  RecordProperty("worst_scan_time_error_us", std::to_string(worst_dt_us));
  RecordProperty("mean_scan_time_error_us", std::to_string(sum_dt / std::max<std::size_t>(1, matched)));
  RecordProperty("worst_tilt_error_deg", std::to_string(worst_tilt_deg));
  std::printf("scans %zu, worst time error %.0f us (mean %.0f), worst tilt error %.4f deg over %zu\n",
              matched, worst_dt_us, sum_dt / std::max<std::size_t>(1, matched), worst_tilt_deg,
              tilt_checked);
  // A scan whose tilt the daemon cannot know (no readings close around it: a module answering
  // late under load) carries NaN rather than a guess; in a clean run that must stay rare.
  RecordProperty("scans_without_tilt", std::to_string(matched - tilt_checked));
  std::printf("scans without tilt (NaN): %zu of %zu\n", matched - tilt_checked, matched);
  if (!E2E_FAULTS) {
    EXPECT_GE(tilt_checked, matched - matched / 50);
  }
}

// The simulator's tilt over time, from its truth: scans.csv gives the tilt at each scan's
// mid time (first beam + half the scan's span), one every 26.7 ms while the SICK streams.
// Linear between rows, h = 26.7 ms apart: the chord is off by at most a h^2 / 8, 0.004 deg
// at the daemon's 40 deg/s^2 ramps, 0.015 deg at the module's 3 rad/s^2 maximum (stops,
// homing; sim/scenes/robot.toml). NaN where rows are more than 40 ms apart (no scans).
double truth_tilt_at(std::int64_t utime) {
  const auto& t = run().truth_scans;
  const auto& s = run().scans;
  if (t.empty() || s.empty()) return std::nan("");
  // Beam j is swept (j % interlace) * revolution_s + (j / interlace) * beam_dt_s after beam 0.
  double span_s = 0;
  for (int j = 0; j < s.front().nbeams; ++j) {
    span_s = std::max(span_s, (j % s.front().interlace) * static_cast<double>(s.front().revolution_s) +
                                  (j / s.front().interlace) * static_cast<double>(s.front().beam_dt_s));
  }
  const auto mid_us = static_cast<std::int64_t>(std::llround(0.5 * span_s * 1e6));
  auto it = std::lower_bound(t.begin(), t.end(), utime - mid_us,
                             [](const e2e::Run::TruthScan& a, std::int64_t u) { return a.utime < u; });
  if (it == t.begin() || it == t.end()) return std::nan("");
  const auto& a = *std::prev(it);
  const auto& b = *it;
  if (b.utime - a.utime > 40'000) return std::nan("");
  const double f = static_cast<double>(utime - mid_us - a.utime) / static_cast<double>(b.utime - a.utime);
  return a.tilt_mid + f * (b.tilt_mid - a.tilt_mid);
}

TEST(E2e, TiltReadingsAtTheConfiguredRate) {
  NEED_RUN();
  const auto& t = run().tilts;
  ASSERT_GT(t.size(), 100u);
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_EQ(t[i].seq, t[i - 1].seq + 1);
  // Every reading is the simulator's tilt at some instant between its request and its reply
  // (the stamp is their midpoint, round_trip_us their distance): within 0.02 deg (the chord
  // above at the maximum acceleration, and float) of the truth's range over
  // [utime - rt/2, utime + rt/2]. None is repeated, stale or made up.
  std::size_t checked = 0, outside = 0;
  double worst_deg = 0;
  for (const auto& m : t) {
    const std::int64_t half = m.round_trip_us / 2;
    double lo = 1e9, hi = -1e9;
    bool known = true;
    for (std::int64_t u = m.utime - half;; u = std::min(u + 1000, m.utime + half)) {
      const double truth = truth_tilt_at(u);
      if (!std::isfinite(truth)) {
        known = false;
        break;
      }
      lo = std::min(lo, truth);
      hi = std::max(hi, truth);
      if (u == m.utime + half) break;
    }
    if (!known) continue;
    const double off_deg = std::max({0.0, lo - m.position_rad, m.position_rad - hi}) / kDeg;
    worst_deg = std::max(worst_deg, off_deg);
    ++checked;
    if (off_deg > 0.02) ++outside;
    if (!E2E_FAULTS) {
      EXPECT_LE(off_deg, 0.02) << "tilt reading seq " << m.seq << " (round trip " << m.round_trip_us << " us)";
    }
  }
  std::printf("tilt readings: %zu of %zu inside the truth's scans, %zu more than 0.02 deg outside the "
              "truth's range between request and reply, worst %.4f deg\n",
              checked, t.size(), outside, worst_deg);
  RecordProperty("worst_tilt_reading_error_deg", std::to_string(worst_deg));
  if (E2E_FAULTS) return;
  ASSERT_GT(checked, t.size() / 2);
  // The rate on the simulator's clock: the readings inside the span its truth covers (from
  // its first scan to its last) over the span's length, against the configured poll_hz.
  const std::int64_t from = run().truth_scans.front().utime, to = run().truth_scans.back().utime;
  std::size_t inside = 0;
  for (const auto& m : t) inside += m.utime >= from && m.utime <= to;
  const double rate = static_cast<double>(inside) / ((to - from) / 1e6);
  RecordProperty("tilt_rate_hz", std::to_string(rate));
  double rt_sum = 0;
  for (const auto& m : t) rt_sum += m.round_trip_us;
  std::printf("tilt rate %.2f Hz over the truth's %.1f s (configured %.0f; mean round trip %.1f ms)\n",
              rate, (to - from) / 1e6, kTiltRateHz, rt_sum / t.size() / 1000);
  // One request at a time, every 1/poll_hz: the configured rate, within 5% below (a poll
  // that gives its turn to a FRAMP request once a sweep, a reply later than the 20 ms period
  // on a loaded host; measured 49.6 Hz on both clean logs) and 2% above.
  EXPECT_LE(rate, 1.02 * kTiltRateHz);
  EXPECT_GE(rate, 0.95 * kTiltRateHz);
}

TEST(E2e, OneSweepMessageAndOneImagePerSweep) {
  NEED_RUN();
  const auto& sw = run().sweeps;
  ASSERT_GE(sw.size(), 5u);
  std::map<int, int> images;
  for (const auto& im : run().images) {
    ++images[im.sweep_id];
    EXPECT_EQ(im.pixelformat, 0x47504A4D);
    EXPECT_GT(im.size, 1000);
    EXPECT_EQ(im.width, 640);
  }
  for (std::size_t i = 0; i < sw.size(); ++i) {
    EXPECT_EQ(sw[i].sweep_id, static_cast<int>(i));
    EXPECT_GT(sw[i].end_utime, sw[i].start_utime);
    if (E2E_FAULTS) continue;  // sweeps while the SICK was gone have no scans
    EXPECT_GT(sw[i].nscans, 0);
    EXPECT_EQ(images[sw[i].sweep_id], 1) << "sweep " << i;
    EXPECT_NE(sw[i].image_utime, 0);
    // The image was exposed before the sweep started, at its start tilt.
    EXPECT_LT(sw[i].image_utime, sw[i].start_utime);
  }
  for (const auto& [id, n] : images) EXPECT_EQ(n, 1) << "sweep " << id;
  // Scans carry their sweep ids; the counts add up.
  std::map<int, int> per_sweep;
  for (const auto& s : run().scans) ++per_sweep[s.sweep_id];
  for (const auto& s : sw) EXPECT_EQ(per_sweep[s.sweep_id], s.nscans);
}

#if !E2E_FAULTS  // recovery moves make extra sweeps
TEST(E2e, SweepsMatchTruth) {
  NEED_RUN();
  const auto& truth = run().truth_sweeps;
  ASSERT_FALSE(truth.empty());
  for (const auto& s : run().sweeps) {
    const e2e::Run::TruthSweep* best = nullptr;
    for (const auto& t : truth) {
      if (!best || std::llabs(t.start - s.start_utime) < std::llabs(best->start - s.start_utime)) best = &t;
    }
    ASSERT_NE(best, nullptr);
    EXPECT_LT(std::llabs(best->start - s.start_utime), 20'000) << "sweep " << s.sweep_id;
    EXPECT_LT(std::llabs(best->end - s.end_utime), 100'000) << "sweep " << s.sweep_id;
    EXPECT_NEAR(s.start_tilt_rad, best->start_tilt, 0.1 * kDeg);
    EXPECT_NEAR(s.end_tilt_rad, best->end_tilt, 0.1 * kDeg);
  }
}
#endif

TEST(E2e, RigAndStatusOnceASecond) {
  NEED_RUN();
  const auto& st = run().status;
  ASSERT_GE(st.size(), 10u);
  ASSERT_GE(run().rigs.size(), 10u);
  const double span = (st.back().utime - st.front().utime) / 1e6;
  EXPECT_NEAR((st.size() - 1) / span, 1.0, 0.05);
  const auto& rig = run().rigs.back();
  EXPECT_EQ(rig.fov_deg, 180);
  EXPECT_EQ(rig.resolution_cdeg, 50);
  EXPECT_EQ(rig.measuring_mode, 3);
  EXPECT_NEAR(rig.T_arm_laser[11], 0.10, 1e-9);
  const auto& last = st.back();
  EXPECT_EQ(last.sick_state, "streaming");
  EXPECT_EQ(last.tilt_state, "nodding");
  EXPECT_EQ(last.camera_state, "streaming");
  EXPECT_EQ(last.sick_baud, 500000);
  EXPECT_GT(last.scans_published, 0);
  EXPECT_GT(last.telegram_latency_us, 14'000);  // at least the 14.6 ms transmission
  if (!E2E_FAULTS) {
    EXPECT_NEAR(last.scan_rate_hz, kScanRateHz, 2.0);
    EXPECT_LE(last.tilt_rate_hz, 1.05 * kTiltRateHz);
    EXPECT_GT(last.tilt_rate_hz, 0.5 * kTiltRateHz);
    EXPECT_EQ(last.crc_errors, 0);
    EXPECT_EQ(last.sick_reconnects, 0);
  }
}

#if E2E_FAULTS
TEST(E2e, FaultsAreCountedAndRecoveredFrom) {
  NEED_RUN();
  const auto& last = run().status.back();
  std::printf("status: crc %lld resyncs %lld naks %lld reinits %lld reconnects %lld tilt errors %lld "
              "recoveries %lld timeouts %lld drops %lld\n",
              (long long)last.crc_errors, (long long)last.resyncs, (long long)last.naks,
              (long long)last.sick_reinits, (long long)last.sick_reconnects, (long long)last.tilt_errors,
              (long long)last.tilt_recoveries, (long long)last.tilt_timeouts, (long long)last.frame_drops);
  EXPECT_GT(last.crc_errors, 0);      // byte corruption
  EXPECT_GT(last.resyncs, 0);         // garbage bursts
  EXPECT_GE(last.sick_reconnects, 1);  // the SICK vanished
  EXPECT_GE(last.tilt_errors, 1);     // the PowerCube error state
  EXPECT_GE(last.tilt_recoveries, 1);
  EXPECT_EQ(last.sick_state, "streaming");
  EXPECT_EQ(last.tilt_state, "nodding");
  // Recovery: the longest pause in the scan stream is the vanish (FAULT_VANISH_S) plus at
  // most 2 s; the tilt stream pauses for the recovery (halt, reset, re-home) only.
  const auto& s = run().scans;
  std::int64_t gap = 0;
  for (std::size_t i = 1; i < s.size(); ++i) gap = std::max(gap, s[i].utime - s[i - 1].utime);
  RecordProperty("longest_scan_gap_s", std::to_string(gap / 1e6));
  std::printf("longest scan gap %.2f s (vanish %.1f s)\n", gap / 1e6, E2E_VANISH_S);
  EXPECT_LT(gap / 1e6, E2E_VANISH_S + 2.0);
  const auto& t = run().tilts;
  std::int64_t tgap = 0;
  for (std::size_t i = 1; i < t.size(); ++i) tgap = std::max(tgap, t[i].utime - t[i - 1].utime);
  std::printf("longest tilt gap %.2f s (includes re-homing)\n", tgap / 1e6);
  EXPECT_LT(tgap / 1e6, E2E_REHOME_S + 2.0);
  // After the last fault, sweeps resumed.
  ASSERT_FALSE(run().sweeps.empty());
  EXPECT_GT(run().sweeps.back().end_utime, t.back().utime - 6'000'000);
}
#endif

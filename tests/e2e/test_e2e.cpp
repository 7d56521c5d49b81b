// What the daemon must show on the real chain (issue 4): the simulator, lasercamd and a real
// lcm-logger in a private network namespace (tests/e2e/run_chain.sh, ctest fixtures). Built
// three times: E2E_SCENE_DIR names the run, E2E_FAULTS marks the run with injected faults.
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
  static const e2e::Run r = e2e::load(E2E_SCENE_DIR);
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

TEST(E2e, ScanRateIsTheMirrorLimit) {
  NEED_RUN();
  if (E2E_FAULTS) GTEST_SKIP() << "faults interrupt the stream on purpose";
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

TEST(E2e, TiltReadingsAtTheConfiguredRate) {
  NEED_RUN();
  const auto& t = run().tilts;
  ASSERT_GT(t.size(), 100u);
  for (std::size_t i = 1; i < t.size(); ++i) ASSERT_EQ(t[i].seq, t[i - 1].seq + 1);
  if (E2E_FAULTS) return;
  const double rate = (t.size() - 1) / ((t.back().utime - t.front().utime) / 1e6);
  RecordProperty("tilt_rate_hz", std::to_string(rate));
  // One request at a time: the configured rate, or what the module's answers allow when it
  // is slower (a loaded simulator answers in up to tens of ms).
  double rt_sum = 0, interval_sum = 0;
  for (const auto& m : t) {
    rt_sum += m.round_trip_us;
    interval_sum += std::max(1e6 / kTiltRateHz, static_cast<double>(m.round_trip_us));
  }
  const double allowed = 1e6 / (interval_sum / t.size());
  std::printf("tilt rate %.1f Hz (configured %.0f, mean round trip %.1f ms)\n", rate, kTiltRateHz,
              rt_sum / t.size() / 1000);
  EXPECT_LE(rate, 1.02 * kTiltRateHz);
  EXPECT_GE(rate, 0.85 * allowed);  // less FRAMP requests and the 5 ms tick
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

TEST(E2e, SweepsMatchTruth) {
  NEED_RUN();
  if (E2E_FAULTS) GTEST_SKIP() << "recovery moves make extra sweeps";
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

TEST(E2e, FaultsAreCountedAndRecoveredFrom) {
  NEED_RUN();
  if (!E2E_FAULTS) GTEST_SKIP() << "not the fault run";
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

// lasercam watch's core (ws/watch.hpp) on synthetic messages and a fake clock: rates against
// known schedules, the warnings, sweep progress, the top view against the synthetic room's
// geometry, and frames that fit the terminal.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "lasercam/ws/watch.hpp"
#include "synthetic_log.hpp"

namespace {

using namespace lasercam;
using namespace lasercam::ws::watch;
namespace synth = lasercam::testing;

constexpr std::int64_t kT0 = 1'000'000'000;  // fake monotonic clock, microseconds

template <typename Msg>
std::vector<std::uint8_t> encode(const Msg& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  m.encode(b.data(), 0, static_cast<int>(b.size()));
  return b;
}

template <typename Msg>
void feed(Monitor& mon, const char* channel, const Msg& m, std::int64_t now) {
  const auto b = encode(m);
  mon.on_message(channel, b, now);
}

lasercam::rig_t rig_message(int resolution_cdeg = 50) {
  lasercam::rig_t r{};
  const double I[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0.1, 0, 0, 0, 1};
  std::copy(std::begin(I), std::end(I), r.T_arm_laser);
  r.tilt_axis[1] = 1.0;
  r.fov_deg = 180;
  r.resolution_cdeg = static_cast<std::int16_t>(resolution_cdeg);
  r.measuring_mode = 3;
  r.units_mm = 1;
  r.tilt_min_rad = static_cast<float>(-15 * M_PI / 180);
  r.tilt_max_rad = static_cast<float>(15 * M_PI / 180);
  r.laser_model = "LMS200";
  return r;
}

lasercam::laser_scan_t scan(std::int64_t seq, int sweep = 0) {
  lasercam::laser_scan_t s{};
  s.seq = seq;
  s.sweep_id = sweep;
  s.interlace = 2;
  s.nbeams = 0;
  return s;
}

const ChannelRow& row(const Snapshot& s, const std::string& name) {
  for (const auto& r : s.channels)
    if (r.name == name) return r;
  throw std::runtime_error("no row " + name);
}

bool has_warning(const Snapshot& s, const std::string& start, Level level) {
  return std::any_of(s.warnings.begin(), s.warnings.end(), [&](const Warning& w) {
    return w.level == level && w.text.rfind(start, 0) == 0;
  });
}

// Scans at `hz` for `seconds` from t (and a rig and status every second), returns the end.
std::int64_t stream(Monitor& mon, std::int64_t t, double hz, double seconds, std::int64_t& seq) {
  const auto step = static_cast<std::int64_t>(1e6 / hz);
  const std::int64_t end = t + static_cast<std::int64_t>(seconds * 1e6);
  std::int64_t next_rig = t;
  for (; t < end; t += step) {
    if (t >= next_rig) {
      feed(mon, "LASERCAM_RIG", rig_message(), t);
      next_rig += 1'000'000;
    }
    feed(mon, "LASER_SCAN", scan(seq++), t);
  }
  return t;
}

TEST(Watch, RateMatchesTheScheduleAndTheExpectedRateComesFromTheRig) {
  Monitor mon(Config{});
  std::int64_t seq = 0;
  const auto t = stream(mon, kT0, 37.5, 5.0, seq);
  const auto s = mon.snapshot(t);
  const auto& r = row(s, "LASER_SCAN");
  EXPECT_NEAR(r.rate_hz, 37.5, 0.1);
  ASSERT_TRUE(r.expected_hz);
  EXPECT_DOUBLE_EQ(*r.expected_hz, 37.5);  // 0.5 deg: two interlaced revolutions of 75 Hz
  EXPECT_EQ(r.level, Level::kGood);
  EXPECT_EQ(r.gaps, 0u);
  EXPECT_FALSE(has_warning(s, "LOW LASER_SCAN", Level::kWarn));
  EXPECT_FALSE(has_warning(s, "LOST LASER_SCAN", Level::kError));
}

TEST(Watch, LowRateIsAWarningAndSilenceAnError) {
  Monitor mon(Config{});
  std::int64_t seq = 0;
  auto t = stream(mon, kT0, 25.0, 5.0, seq);  // 67 % of 37.5
  auto s = mon.snapshot(t);
  EXPECT_NEAR(row(s, "LASER_SCAN").rate_hz, 25.0, 0.1);
  EXPECT_TRUE(has_warning(s, "LOW LASER_SCAN", Level::kWarn));
  EXPECT_EQ(row(s, "LASER_SCAN").level, Level::kWarn);
  // At 31 Hz (83 %) the rate is fine.
  t = stream(mon, t, 31.0, 5.0, seq);
  EXPECT_FALSE(has_warning(mon.snapshot(t), "LOW LASER_SCAN", Level::kWarn));
  // Silent for 1.5 s: not lost yet, the rate decays; for 2.5 s: lost.
  s = mon.snapshot(t + 1'500'000);
  EXPECT_FALSE(has_warning(s, "LOST LASER_SCAN", Level::kError));
  EXPECT_LT(row(s, "LASER_SCAN").rate_hz, 31.0 * 0.6);
  s = mon.snapshot(t + 2'500'000);
  EXPECT_TRUE(has_warning(s, "LOST LASER_SCAN: no message for 2.5 s", Level::kError));
  EXPECT_EQ(row(s, "LASER_SCAN").level, Level::kError);
  // The daemon's other channels were never seen: lost since the start.
  EXPECT_TRUE(has_warning(s, "LOST TILT_STATE: no message since watch started", Level::kError));
  EXPECT_TRUE(has_warning(s, "LOST SWEEP: no message since watch started", Level::kError) ==
              false);  // per-sweep channels: two sweep periods (20 s while none is known)
  s = mon.snapshot(t + 21'000'000);
  EXPECT_TRUE(has_warning(s, "LOST SWEEP: no message since watch started", Level::kError));
  // Errors come first.
  EXPECT_EQ(s.warnings.front().level, Level::kError);
}

TEST(Watch, SequenceGapsAreCounted) {
  Monitor mon(Config{});
  std::int64_t t = kT0;
  for (std::int64_t seq : {0, 1, 2, 5, 6, 10}) feed(mon, "LASER_SCAN", scan(seq), t += 26'667);
  const auto s = mon.snapshot(t);
  EXPECT_EQ(row(s, "LASER_SCAN").gaps, 5u);  // 3, 4, 7, 8, 9
  EXPECT_TRUE(has_warning(s, "LASER_SCAN: 5 messages missing", Level::kWarn));
}

TEST(Watch, WhichChannelsAreExpected) {
  Config cfg;
  cfg.expected_hz["ODOMETRY"] = 20.0;
  Monitor mon(cfg);
  mon.update(kT0);
  lasercam::status_t st{};
  st.camera_state = "none";  // a daemon without a camera
  st.sick_state = "streaming";
  st.tilt_state = "nodding";
  for (int i = 0; i < 26; ++i) {
    st.uptime_s = i;
    feed(mon, "LASERCAMD_STATUS", st, kT0 + i * 1'000'000);
  }
  mon.on_message("SOMEBODY_ELSES", std::vector<std::uint8_t>{1}, kT0);
  const auto s = mon.snapshot(kT0 + 25'500'000);
  // LASER_SCAN before any rig says its rate: still expected.
  EXPECT_FALSE(row(s, "LASER_SCAN").expected_hz);
  EXPECT_TRUE(has_warning(s, "LOST LASER_SCAN", Level::kError));
  EXPECT_TRUE(has_warning(s, "LOST SWEEP", Level::kError));
  EXPECT_FALSE(has_warning(s, "LOST CAMERA_IMAGE", Level::kError));  // no camera
  EXPECT_EQ(row(s, "CAMERA_IMAGE").expected_note, "no camera");
  EXPECT_FALSE(has_warning(s, "LOST LASERCAMD_STATUS", Level::kError));
  EXPECT_FALSE(has_warning(s, "LOST SOMEBODY_ELSES", Level::kError));  // nothing expected of it
  // --expect makes a channel expected, seen or not.
  EXPECT_TRUE(has_warning(s, "LOST ODOMETRY: no message since watch started", Level::kError));
}

TEST(Watch, UndecodableMessagesAndUnknownChannelsAreCountedNotDecoded) {
  Monitor mon(Config{});
  const std::vector<std::uint8_t> junk{1, 2, 3, 4, 5, 6, 7, 8, 9};
  mon.on_message("LASER_SCAN", junk, kT0);
  mon.on_message("SOMEBODY_ELSES", junk, kT0 + 1000);
  const auto s = mon.snapshot(kT0 + 2000);
  EXPECT_EQ(row(s, "LASER_SCAN").undecodable, 1u);
  EXPECT_EQ(row(s, "SOMEBODY_ELSES").count, 1u);
  EXPECT_EQ(row(s, "SOMEBODY_ELSES").undecodable, 0u);
  EXPECT_FALSE(row(s, "SOMEBODY_ELSES").expected_hz);
  EXPECT_EQ(s.channels.back().name, "SOMEBODY_ELSES");  // after the daemon's channels
}

TEST(Watch, DeviceStatesAndCounterGrowth) {
  Config cfg;
  cfg.counter_window_s = 10.0;
  Monitor mon(cfg);
  lasercam::status_t st{};
  st.sick_state = "streaming";
  st.tilt_state = "nodding";
  st.camera_state = "streaming";
  for (int i = 0; i < 5; ++i) {
    st.uptime_s = i;
    st.crc_errors = i < 3 ? 0 : 4;
    feed(mon, "LASERCAMD_STATUS", st, kT0 + i * 1'000'000);
  }
  auto s = mon.snapshot(kT0 + 4'100'000);
  EXPECT_EQ(s.counter_growth.at("sick crc_errors"), 4);
  EXPECT_TRUE(has_warning(s, "counter sick crc_errors +4", Level::kWarn));
  EXPECT_FALSE(has_warning(s, "DEVICE", Level::kError));
  // 12 s later without growth the warning is gone.
  for (int i = 5; i < 17; ++i) {
    st.uptime_s = i;
    feed(mon, "LASERCAMD_STATUS", st, kT0 + i * 1'000'000);
    mon.update(kT0 + i * 1'000'000);
  }
  s = mon.snapshot(kT0 + 16'100'000);
  EXPECT_EQ(s.counter_growth.at("sick crc_errors"), 0);
  st.uptime_s = 17;
  st.sick_state = "absent";
  st.tilt_state = "homing";
  st.camera_state = "stalled";
  feed(mon, "LASERCAMD_STATUS", st, kT0 + 17'000'000);
  s = mon.snapshot(kT0 + 17'100'000);
  EXPECT_TRUE(has_warning(s, "DEVICE sick absent", Level::kError));
  EXPECT_TRUE(has_warning(s, "device tilt homing", Level::kWarn));
  EXPECT_TRUE(has_warning(s, "DEVICE camera stalled", Level::kError));
  // A restarted daemon (uptime back to 0) does not count its fresh counters as growth.
  st.uptime_s = 0;
  st.crc_errors = 0;
  feed(mon, "LASERCAMD_STATUS", st, kT0 + 18'000'000);
  EXPECT_EQ(mon.snapshot(kT0 + 18'100'000).counter_growth.at("sick crc_errors"), 0);
}

TEST(Watch, DeviceLevels) {
  EXPECT_EQ(device_level("sick", "streaming"), Level::kGood);
  EXPECT_EQ(device_level("sick", "probing"), Level::kWarn);
  EXPECT_EQ(device_level("sick", "absent"), Level::kError);
  EXPECT_EQ(device_level("tilt", "nodding"), Level::kGood);
  EXPECT_EQ(device_level("tilt", "recovering"), Level::kError);
  EXPECT_EQ(device_level("tilt", "configuring"), Level::kWarn);
  EXPECT_EQ(device_level("camera", "none"), Level::kDim);
  EXPECT_EQ(device_level("camera", "absent"), Level::kError);
}

TEST(Watch, SweepProgressFromTheTiltAgainstTheRigLimits) {
  Monitor mon(Config{});
  feed(mon, "LASERCAM_RIG", rig_message(), kT0);
  lasercam::tilt_state_t t{};
  t.sweep_id = 3;
  t.position_rad = static_cast<float>(5 * M_PI / 180);  // -15 .. +15: 2/3 of the way up
  t.velocity_rad_s = 0.35f;
  feed(mon, "TILT_STATE", t, kT0 + 1000);
  for (int i = 0; i < 7; ++i) feed(mon, "LASER_SCAN", scan(i, 3), kT0 + 2000 + i * 26'667);
  auto p = mon.snapshot(kT0 + 500'000).sweep;
  ASSERT_TRUE(p.known);
  EXPECT_TRUE(p.moving);
  EXPECT_EQ(p.sweep_id, 3);
  EXPECT_NEAR(p.fraction, 2.0 / 3.0, 1e-6);
  EXPECT_EQ(p.scans, 7);
  // Going down from +15: at +5 a third of the way.
  t.velocity_rad_s = -0.35f;
  feed(mon, "TILT_STATE", t, kT0 + 600'000);
  EXPECT_NEAR(mon.snapshot(kT0 + 600'000).sweep.fraction, 1.0 / 3.0, 1e-6);
  // Closed and standing: waiting, complete.
  lasercam::sweep_t sw{};
  sw.sweep_id = 3;
  sw.start_utime = 0;
  sw.end_utime = 2'000'000;
  sw.nscans = 7;
  feed(mon, "SWEEP", sw, kT0 + 700'000);
  t.velocity_rad_s = 0.0f;
  feed(mon, "TILT_STATE", t, kT0 + 710'000);
  p = mon.snapshot(kT0 + 720'000).sweep;
  EXPECT_FALSE(p.moving);
  EXPECT_DOUBLE_EQ(p.fraction, 1.0);
  EXPECT_EQ(p.last_closed, 3);
  EXPECT_DOUBLE_EQ(p.last_duration_s, 2.0);
  // Its SWEEP had no image: a warning (the daemon has a camera).
  EXPECT_TRUE(
      has_warning(mon.snapshot(kT0 + 720'000), "sweep 3 closed without an image", Level::kWarn));
}

// The synthetic room's messages in receive order (as tests/ws_core writes its logs).
struct Event {
  std::int64_t t;
  const char* channel;
  std::vector<std::uint8_t> data;
};
std::vector<Event> events(const synth::SynthLog& L) {
  std::vector<Event> ev;
  for (const auto& m : L.scans) ev.push_back({m.utime + 30000, "LASER_SCAN", encode(m)});
  for (const auto& m : L.tilts) ev.push_back({m.utime + 1000, "TILT_STATE", encode(m)});
  for (const auto& m : L.images) ev.push_back({m.utime + 20000, "CAMERA_IMAGE", encode(m)});
  for (const auto& m : L.sweeps) ev.push_back({m.end_utime + 1000, "SWEEP", encode(m)});
  for (const auto& m : L.statuses) ev.push_back({m.utime, "LASERCAMD_STATUS", encode(m)});
  for (const auto& m : L.rigs) ev.push_back({m.utime + 1, "LASERCAM_RIG", encode(m)});
  std::stable_sort(ev.begin(), ev.end(), [](const Event& a, const Event& b) { return a.t < b.t; });
  return ev;
}

TEST(Watch, TopViewOfTheLastSweepLiesOnTheRoomsSurfaces) {
  synth::SynthConfig cfg;
  cfg.sweeps = 2;
  const auto L = synth::make_synthetic(cfg);
  Monitor mon(Config{});
  int closed = 0;
  for (const auto& e : events(L)) {
    mon.on_message(e.channel, e.data, e.t);
    if (std::string(e.channel) == "SWEEP") {
      mon.update(e.t);
      ++closed;
      const auto& top = mon.top_view();
      EXPECT_EQ(top.sweep_id, closed - 1);
      EXPECT_TRUE(top.problem.empty()) << top.problem;
      ASSERT_GT(top.points, 1000u);
      // Every point where the room is (the same geometry the synthetic ranges were cast in).
      std::vector<double> d;
      for (const auto& p : top.xyz_base)
        d.push_back(synth::SynthLog::surface_distance(p.cast<double>()));
      std::sort(d.begin(), d.end());
      EXPECT_LT(d[d.size() / 2], 1e-4);
      EXPECT_LT(d[d.size() * 99 / 100], 1e-3);
    }
  }
  EXPECT_EQ(closed, 2);
  const auto s = mon.snapshot(events(L).back().t);
  EXPECT_NEAR(row(s, "TILT_STATE").rate_hz, cfg.tilt_rate_hz, 1.0);
  EXPECT_TRUE(s.image_age_s.has_value());
}

TEST(Watch, ASweepThatCannotBeDrawnKeepsTheLastOne) {
  Monitor mon(Config{});
  synth::SynthConfig cfg;
  cfg.sweeps = 1;
  const auto L = synth::make_synthetic(cfg);
  for (const auto& e : events(L)) mon.on_message(e.channel, e.data, e.t);
  mon.update(L.sweeps.back().end_utime + 2000);
  const auto before = mon.top_view().points;
  ASSERT_GT(before, 0u);
  lasercam::sweep_t ghost{};
  ghost.sweep_id = 7;  // no scan of it was received
  feed(mon, "SWEEP", ghost, L.sweeps.back().end_utime + 3000);
  mon.update(L.sweeps.back().end_utime + 4000);
  EXPECT_EQ(mon.top_view().sweep_id, 0);
  EXPECT_EQ(mon.top_view().points, before);
  EXPECT_EQ(mon.top_view().problem, "sweep 7 not drawn: no LASER_SCAN of it received");
}

int columns(const std::string& s) {
  int n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

TEST(Watch, TopViewPutsForwardUpAndLeftLeft) {
  // A wall 4 m ahead (y -2..2) and one 2 m to the left (x 0..4), 0..1 m high.
  std::vector<Eigen::Vector3f> pts;
  for (float a = -2; a <= 2; a += 0.01f)
    for (float z = 0; z <= 1; z += 0.25f) pts.emplace_back(4.0f, a, z);
  for (float a = 0; a <= 4; a += 0.01f)
    for (float z = 0; z <= 1; z += 0.25f) pts.emplace_back(a, 2.0f, z);
  for (const bool ascii : {true, false}) {
    const auto lines = draw_top_view(pts, 40, 21, ascii);
    ASSERT_EQ(lines.size(), 21u);
    int robot_row = -1, robot_col = -1, ahead_row = -1, left_col = 99;
    for (int r = 2; r < 21; ++r) {
      const auto& l = lines[static_cast<std::size_t>(r)];
      EXPECT_LE(columns(l), 40);
      // Cell positions in columns (braille cells are 3 bytes).
      int col = 0;
      int marks = 0;
      for (std::size_t i = 0; i < l.size(); ++col) {
        const unsigned char c = static_cast<unsigned char>(l[i]);
        const int len = c < 0x80 ? 1 : 3;
        if (c == '^')
          robot_row = r, robot_col = col;
        else if (c != ' ')
          ++marks, left_col = std::min(left_col, col);
        i += static_cast<std::size_t>(len);
      }
      if (marks > 15 && ahead_row < 0) ahead_row = r;  // the first long horizontal line
    }
    ASSERT_GE(robot_row, 0) << "no robot marker";
    EXPECT_LT(ahead_row, robot_row - 5) << "the wall ahead is up the screen";
    EXPECT_LT(left_col, robot_col - 3) << "the wall on the left is left of the robot";
  }
}

TEST(Watch, FramesFitTheTerminal) {
  Monitor mon(Config{});
  std::int64_t seq = 0;
  auto t = stream(mon, kT0, 37.5, 3.0, seq);
  t += 3'000'000;  // LASER_SCAN lost
  mon.update(t);
  const auto s = mon.snapshot(t);
  for (const auto& [cols, rows] : {std::pair{120, 40}, std::pair{80, 24}, std::pair{40, 12}}) {
    FrameOptions o;
    o.cols = cols;
    o.rows = rows;
    o.colour = false;
    o.cursor_home = false;
    const auto frame = render_frame(s, mon.top_view(), o);
    EXPECT_EQ(frame.find('\x1b'), std::string::npos);
    std::size_t n = 0, from = 0;
    for (std::size_t nl; (nl = frame.find('\n', from)) != std::string::npos; from = nl + 1, ++n)
      EXPECT_LE(columns(frame.substr(from, nl - from)), cols) << frame.substr(from, nl - from);
    EXPECT_LE(n, static_cast<std::size_t>(rows));
    EXPECT_NE(frame.find("LOST LASER_SCAN"), std::string::npos) << frame;
  }
  FrameOptions o;
  const auto coloured = render_frame(s, mon.top_view(), o);
  EXPECT_TRUE(coloured.starts_with("\x1b[H"));
  // The LOST warning in bold red.
  EXPECT_NE(coloured.find("\x1b[31;1m  LOST LASER_SCAN"), std::string::npos);
}

}  // namespace

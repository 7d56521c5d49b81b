// Sweep assembly on synthetic logs whose geometry is exact: every point where it must be,
// per-beam tilt interpolation against the scan's mid tilt, the reference tilt, range codes,
// the mixed-pixel filter, and the failures (no rig, no tilt, a sweep without readings).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <vector>

#include <gtest/gtest.h>

#include "lasercam/ws/sweeps.hpp"
#include "synthetic_log.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;
using testing::make_rig;
using testing::make_synthetic;
using testing::SynthConfig;
using testing::SynthLog;

fs::path temp_dir() { return testing::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_sweeps"); }

// Logs in memory: through the writer and the reader, as the tool sees them.
Log round_trip(const SynthLog& s, const std::string& name, const testing::WriteOptions& w = {}) {
  const std::string path = (temp_dir() / name).string();
  testing::write_log(s, path, w);
  auto log = read_log(path);
  EXPECT_TRUE(log.has_value());
  return std::move(*log);
}

// Distance of each point (arm frame at the sweep's reference tilt) to the scene's surfaces.
std::vector<double> surface_distances(const Sweep& sw) {
  const Isometry T_base_arm = sw.rig.T_base_arm(sw.reference_tilt_rad);
  std::vector<double> d;
  d.reserve(sw.cloud.size());
  for (const auto& p : sw.cloud.xyz) d.push_back(SynthLog::surface_distance(T_base_arm * p.cast<double>()));
  return d;
}

// Distance of each point from where the true motion puts its beam (tilt at the beam's own
// time, the synthetic rig), in the arm frame at the sweep's reference tilt.
std::vector<double> position_errors(const Sweep& sw, const SynthLog& s, const Rig& truth) {
  const std::int64_t first_seq = s.sweeps[static_cast<std::size_t>(sw.id)].first_scan_seq;
  const Isometry T_arm_base = truth.T_base_arm(sw.reference_tilt_rad).inverse();
  std::vector<double> e;
  e.reserve(sw.cloud.size());
  for (std::size_t i = 0; i < sw.cloud.size(); ++i) {
    const auto& scan = s.scans[static_cast<std::size_t>(first_seq + sw.cloud.row[i])];
    const int j = sw.cloud.col[i];
    const double bt = static_cast<double>(scan.utime) +
                      1e6 * ((j % scan.interlace) * static_cast<double>(scan.revolution_s) +
                             (j / scan.interlace) * static_cast<double>(scan.beam_dt_s));
    const double a = static_cast<double>(scan.start_angle_rad) + j * static_cast<double>(scan.angle_step_rad);
    const double r = scan.range_m[static_cast<std::size_t>(j)];
    const Eigen::Vector3d expect = T_arm_base * truth.T_base_arm(s.tilt_at(bt)) * truth.T_arm_laser *
                                   Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
    e.push_back((sw.cloud.xyz[i].cast<double>() - expect).norm());
  }
  return e;
}

double median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

SynthConfig base_config() {
  SynthConfig c;
  c.rig = make_rig();
  return c;
}

TEST(Sweeps, EveryPointLandsWhereItMust) {
  SynthConfig cfg = base_config();
  cfg.tilt_speed_rad_s = 1.0;
  const SynthLog s = make_synthetic(cfg);
  const Log log = round_trip(s, "exact.lcmlog");
  SweepOptions opt;
  opt.mixed.enabled = false;
  auto set = assemble_sweeps(log, opt);
  ASSERT_TRUE(set.has_value()) << set.error().message;
  ASSERT_EQ(set->sweeps.size(), 2u);
  EXPECT_EQ(set->rig_source, "log (LASERCAM_RIG)");
  for (const Sweep& sw : set->sweeps) {
    SCOPED_TRACE("sweep " + std::to_string(sw.id));
    ASSERT_TRUE(sw.image.has_value());
    EXPECT_TRUE(sw.reference_is_image);
    EXPECT_FLOAT_EQ(static_cast<float>(sw.reference_tilt_rad), s.images[static_cast<std::size_t>(sw.id)].tilt_rad);
    EXPECT_EQ(sw.image->data, s.images[static_cast<std::size_t>(sw.id)].data);
    EXPECT_TRUE(sw.closed);
    const auto n_scans = static_cast<std::size_t>(s.sweeps[static_cast<std::size_t>(sw.id)].nscans);
    EXPECT_EQ(sw.stats.scans, n_scans);
    EXPECT_EQ(sw.cloud.size(), n_scans * 361);  // the room is closed: every beam returns
    EXPECT_EQ(sw.cloud.grid_rows, static_cast<int>(n_scans));
    EXPECT_EQ(sw.cloud.grid_cols, 361);
    // Each point against its own independent computation, from the true motion.
    const auto err = position_errors(sw, s, cfg.rig);
    const double worst = *std::max_element(err.begin(), err.end());
    const std::int64_t first_seq = s.sweeps[static_cast<std::size_t>(sw.id)].first_scan_seq;
    for (std::size_t i = 0; i < sw.cloud.size(); i += 101) {
      const auto& scan = s.scans[static_cast<std::size_t>(first_seq + sw.cloud.row[i])];
      const int j = sw.cloud.col[i];
      // (utimes near 1.7e15 us: subtract before adding the beam's offset, for precision)
      const double bt_rel = static_cast<double>(scan.utime - sw.time_origin_utime) +
                            1e6 * ((j % 2) * static_cast<double>(scan.revolution_s) +
                                   (j / 2) * static_cast<double>(scan.beam_dt_s));
      ASSERT_NEAR(sw.cloud.time_s[i], 1e-6 * bt_rel, 1e-9);
    }
    EXPECT_LT(worst, 2e-5) << "metres";
    // And on the surfaces.
    const auto d = surface_distances(sw);
    EXPECT_LT(*std::max_element(d.begin(), d.end()), 5e-5);
    // Tilt range covers the move.
    EXPECT_NEAR(std::min(sw.stats.tilt_min_rad, sw.stats.tilt_max_rad), -0.5, 0.03);
    EXPECT_NEAR(std::max(sw.stats.tilt_min_rad, sw.stats.tilt_max_rad), 0.3, 0.03);
  }
}

TEST(Sweeps, MidScanTiltIsMeasurablyWorseAtFastTilt) {
  SynthConfig cfg = base_config();
  cfg.tilt_speed_rad_s = 1.2;
  cfg.sweeps = 1;
  const SynthLog s = make_synthetic(cfg);
  const Log log = round_trip(s, "fast.lcmlog");
  SweepOptions on, off;
  on.mixed.enabled = off.mixed.enabled = false;
  off.per_beam_tilt = false;
  auto a = assemble_sweeps(log, on);
  auto b = assemble_sweeps(log, off);
  ASSERT_TRUE(a && b);
  const double med_on = median(position_errors(a->sweeps[0], s, cfg.rig));
  const double med_off = median(position_errors(b->sweeps[0], s, cfg.rig));
  std::printf("median point error at 1.2 rad/s: per-beam tilt %.6f m, mid-scan tilt %.6f m\n",
              med_on, med_off);
  EXPECT_LT(med_on, 1e-5);
  EXPECT_GT(med_off, 0.005);  // ~13 ms x 1.2 rad/s at a few metres
  EXPECT_GT(med_off, 100.0 * med_on);
}

TEST(Sweeps, ReferenceTiltIsTheStartTiltWithoutAnImage) {
  SynthConfig cfg = base_config();
  cfg.images = false;
  cfg.sweeps = 2;
  const SynthLog s = make_synthetic(cfg);
  const Log log = round_trip(s, "noimage.lcmlog");
  auto set = assemble_sweeps(log);
  ASSERT_TRUE(set.has_value());
  for (const Sweep& sw : set->sweeps) {
    EXPECT_FALSE(sw.image.has_value());
    EXPECT_FALSE(sw.reference_is_image);
    EXPECT_FLOAT_EQ(static_cast<float>(sw.reference_tilt_rad), s.sweeps[static_cast<std::size_t>(sw.id)].start_tilt_rad);
  }
  EXPECT_LT(median(surface_distances(set->sweeps[1])), 1e-5);
}

TEST(Sweeps, RangeCodesAreDroppedAndCounted) {
  SynthConfig cfg = base_config();
  cfg.invalid_every = 7;
  cfg.sweeps = 1;
  const SynthLog s = make_synthetic(cfg);
  const Log log = round_trip(s, "codes.lcmlog");
  auto set = assemble_sweeps(log);
  ASSERT_TRUE(set.has_value());
  const Sweep& sw = set->sweeps[0];
  std::uint64_t invalid_in_sweep = 0;
  for (const auto& scan : s.scans) {
    if (scan.sweep_id != 0) continue;
    for (auto c : scan.code) invalid_in_sweep += c == lasercam::laser_scan_t::CODE_INVALID ? 1 : 0;
  }
  EXPECT_GT(invalid_in_sweep, 0u);
  EXPECT_EQ(sw.stats.dropped_code[1], invalid_in_sweep);
  EXPECT_EQ(sw.cloud.size() + invalid_in_sweep + sw.stats.mixed_removed, sw.stats.beams);
}

TEST(Sweeps, MixedPixelFilterRemovesTheBlendsAndLittleElse) {
  SynthConfig cfg = base_config();
  cfg.inject_mixed = true;
  cfg.range_noise_m = 0.01;
  cfg.sweeps = 2;
  const SynthLog s = make_synthetic(cfg);
  const Log log = round_trip(s, "mixed.lcmlog");
  SweepOptions off;
  off.mixed.enabled = false;
  auto with = assemble_sweeps(log);
  auto without = assemble_sweeps(log, off);
  ASSERT_TRUE(with && without);
  std::size_t injected = 0, caught = 0, good_removed = 0;
  for (std::size_t k = 0; k < with->sweeps.size(); ++k) {
    const Sweep& a = with->sweeps[k];
    const Sweep& b = without->sweeps[k];
    const std::int64_t first_seq = s.sweeps[k].first_scan_seq;
    std::set<std::pair<int, int>> kept;
    for (std::size_t i = 0; i < a.cloud.size(); ++i) kept.emplace(a.cloud.row[i], a.cloud.col[i]);
    for (std::size_t i = 0; i < b.cloud.size(); ++i) {
      const std::pair<int, int> cell(b.cloud.row[i], b.cloud.col[i]);
      const bool is_mixed = s.mixed.contains({first_seq + cell.first, cell.second});
      injected += is_mixed ? 1 : 0;
      if (!kept.contains(cell)) (is_mixed ? caught : good_removed) += 1;
    }
    EXPECT_EQ(a.stats.mixed_removed, b.cloud.size() - a.cloud.size());
  }
  std::printf("mixed pixels injected %zu, removed %zu; good points removed %zu of %zu\n", injected,
              caught, good_removed, without->sweeps[0].cloud.size() + without->sweeps[1].cloud.size());
  ASSERT_GT(injected, 50u);
  EXPECT_GE(static_cast<double>(caught), 0.9 * static_cast<double>(injected));
  EXPECT_LT(static_cast<double>(good_removed), 0.002 * static_cast<double>(without->sweeps[0].cloud.size()));
}

TEST(Sweeps, MixedPixelFilterSparesSlantedSurfaces) {
  // A plane seen at grazing incidence: ranges grow fast along the scan but lie on a line.
  const int rows = 3, cols = 50;
  std::vector<float> R(static_cast<std::size_t>(rows * cols));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) R[static_cast<std::size_t>(r * cols + c)] = 1.0f + 0.3f * static_cast<float>(c);
  }
  std::vector<std::uint8_t> mixed;
  EXPECT_EQ(mark_mixed_pixels(R, rows, cols, MixedPixelOptions{}, mixed), 0u);
  // A step with one blended point is caught; the same step without the blend is not.
  for (int c = 0; c < cols; ++c) R[static_cast<std::size_t>(cols + c)] = c < 25 ? 2.0f : 5.0f;
  EXPECT_EQ(mark_mixed_pixels(R, rows, cols, MixedPixelOptions{}, mixed), 0u);
  R[static_cast<std::size_t>(cols + 25)] = 3.4f;
  EXPECT_EQ(mark_mixed_pixels(R, rows, cols, MixedPixelOptions{}, mixed), 1u);
  EXPECT_EQ(mixed[static_cast<std::size_t>(cols + 25)], 1);
}

TEST(Sweeps, RigFromCommandLineOverridesAndMissingRigFails) {
  SynthConfig cfg = base_config();
  cfg.sweeps = 1;
  const SynthLog s = make_synthetic(cfg);
  testing::WriteOptions w;
  w.rig = false;
  const Log log = round_trip(s, "norig.lcmlog", w);
  auto none = assemble_sweeps(log);
  ASSERT_FALSE(none.has_value());
  EXPECT_NE(none.error().message.find("LASERCAM_RIG"), std::string::npos) << none.error().message;
  EXPECT_NE(none.error().message.find("norig.lcmlog"), std::string::npos);
  SweepOptions opt;
  opt.rig = make_rig();
  auto with = assemble_sweeps(log, opt);
  ASSERT_TRUE(with.has_value()) << with.error().message;
  EXPECT_EQ(with->rig_source, "command line");
  EXPECT_LT(median(surface_distances(with->sweeps[0])), 1e-5);
  // A wrong rig gives points off the surfaces: the override is really used.
  opt.rig->T_arm_laser.translation().z() += 0.2;
  auto wrong = assemble_sweeps(log, opt);
  ASSERT_TRUE(wrong.has_value());
  EXPECT_NEAR(median(position_errors(wrong->sweeps[0], s, make_rig())), 0.2, 1e-4);
}

TEST(Sweeps, SweepWithoutTiltReadingsIsSkippedAndNamed) {
  SynthConfig cfg = base_config();
  cfg.sweeps = 3;
  const SynthLog s = make_synthetic(cfg);
  testing::WriteOptions w;
  w.drop_tilt_from = s.sweeps[1].start_utime - 200000;
  w.drop_tilt_to = s.sweeps[1].end_utime + 200000;
  const Log log = round_trip(s, "notilt.lcmlog", w);
  auto set = assemble_sweeps(log);
  ASSERT_TRUE(set.has_value()) << set.error().message;
  ASSERT_EQ(set->sweeps.size(), 2u);
  EXPECT_EQ(set->sweeps[0].id, 0);
  EXPECT_EQ(set->sweeps[1].id, 2);
  bool named = false;
  for (const auto& p : set->problems) named = named || (p.find("sweep 1") != std::string::npos &&
                                                        p.find("TILT_STATE") != std::string::npos);
  EXPECT_TRUE(named);
  // No tilt at all: a clear failure.
  testing::WriteOptions none;
  none.tilt = false;
  auto fail_all = assemble_sweeps(round_trip(s, "notiltatall.lcmlog", none));
  ASSERT_FALSE(fail_all.has_value());
  EXPECT_NE(fail_all.error().message.find("TILT_STATE"), std::string::npos);
  testing::WriteOptions no_scans;
  no_scans.scans = false;
  auto fail_scans = assemble_sweeps(round_trip(s, "noscans.lcmlog", no_scans));
  ASSERT_FALSE(fail_scans.has_value());
  EXPECT_NE(fail_scans.error().message.find("LASER_SCAN"), std::string::npos);
}

TEST(Sweeps, LostScansLeaveEmptyRows) {
  SynthConfig cfg = base_config();
  cfg.sweeps = 1;
  SynthLog s = make_synthetic(cfg);
  const std::int64_t first = s.sweeps[0].first_scan_seq;
  // Drop two scans in the middle of the sweep.
  s.scans.erase(s.scans.begin() + first + 10, s.scans.begin() + first + 12);
  const Log log = round_trip(s, "lost.lcmlog");
  auto set = assemble_sweeps(log);
  ASSERT_TRUE(set.has_value());
  const Sweep& sw = set->sweeps[0];
  EXPECT_EQ(sw.stats.missing_scans, 2u);
  EXPECT_EQ(sw.cloud.grid_rows, s.sweeps[0].nscans);
  for (std::size_t i = 0; i < sw.cloud.size(); ++i) {
    ASSERT_TRUE(sw.cloud.row[i] != 10 && sw.cloud.row[i] != 11);
  }
  EXPECT_LT(median(surface_distances(sw)), 1e-5);
}

TEST(Sweeps, DamagedLogStillGivesTheIntactSweeps) {
  SynthConfig cfg = base_config();
  cfg.sweeps = 2;
  const SynthLog s = make_synthetic(cfg);
  const std::string path = (temp_dir() / "cut.lcmlog").string();
  const auto index = testing::write_log(s, path);
  // Cut in the middle of sweep 1: sweep 0 complete, sweep 1 partial and not closed.
  std::size_t k = 0;
  while (k < index.offset.size() && !(index.channel[k] == "LASER_SCAN" &&
                                      s.scans.back().utime > 0 && index.offset[k] > fs::file_size(path) * 3 / 4))
    ++k;
  fs::resize_file(path, index.offset[k] + 50);
  auto log = read_log(path);
  ASSERT_TRUE(log.has_value());
  ASSERT_EQ(log->problems.size(), 1u);
  EXPECT_EQ(log->problems[0].offset, index.offset[k]);
  auto set = assemble_sweeps(*log);
  ASSERT_TRUE(set.has_value());
  ASSERT_EQ(set->sweeps.size(), 2u);
  EXPECT_TRUE(set->sweeps[0].closed);
  EXPECT_FALSE(set->sweeps[1].closed);
  EXPECT_LT(median(surface_distances(set->sweeps[1])), 1e-5);
}

// TiltTrack::still_window against a hand-made track: at rest at 0.1 rad for 1 s (a reading
// every 10 ms), 1 s at 0.5 rad/s, at rest again. tol = 0.01 deg = 1.745e-4 rad is left
// 1.745e-4 / 0.5 s = 0.349 ms into a motion.
TEST(TiltTrack, StillWindowIsTheRestAroundAnInstant) {
  std::vector<lasercam::tilt_state_t> rs;
  for (int i = 0; i <= 300; ++i) {
    lasercam::tilt_state_t r{};
    r.utime = 10'000'000 + i * 10'000;
    const double t = i * 0.01;
    r.position_rad = static_cast<float>(t < 1.0 ? 0.1 : t < 2.0 ? 0.1 + 0.5 * (t - 1.0) : 0.6);
    r.seq = i;
    rs.push_back(r);
  }
  const TiltTrack track(rs);
  const double tol = 0.01 * M_PI / 180.0, move_s = tol / 0.5;
  // Resting, half-way through the first rest: back to the track's start, on to the motion.
  auto w = track.still_window(10'000'000 + 0.5e6, tol, 5.0);
  EXPECT_NEAR(w.before_s, 0.5, 1e-6);
  EXPECT_NEAR(w.after_s, 0.5 + move_s, 2e-5);
  EXPECT_NEAR(w.rate_rad_s, 0.0, 1e-6);
  // Capped at max_s.
  w = track.still_window(10'000'000 + 0.5e6, tol, 0.2);
  EXPECT_DOUBLE_EQ(w.before_s, 0.2);
  EXPECT_DOUBLE_EQ(w.after_s, 0.2);
  // In the motion: the window is the time the arm takes to move tol either way.
  w = track.still_window(10'000'000 + 1.5e6, tol, 5.0);
  EXPECT_NEAR(w.before_s, move_s, 2e-5);
  EXPECT_NEAR(w.after_s, move_s, 2e-5);
  EXPECT_NEAR(w.rate_rad_s, 0.5, 1e-3);
  // In the second rest, 0.3 s after the arrival: back to the arrival, on to the track's end.
  w = track.still_window(10'000'000 + 2.3e6, tol, 5.0);
  EXPECT_NEAR(w.before_s, 0.3 + move_s, 2e-5);
  EXPECT_NEAR(w.after_s, 0.7, 1e-6);
}

}  // namespace
}  // namespace lasercam::ws

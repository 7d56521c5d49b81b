// Sweep assembly against the simulator's true surfaces.
//  - RealChain: the log the real chain recorded (lasercam-sim -> lasercamd -> lcm-logger,
//    fixture log_calibration_room): points within 1.5x the range noise of the true surfaces
//    (median), the mixed-pixel filter's catch (points far off any surface) and its cost
//    (good points removed), per-beam tilt interpolation against the mid-scan tilt.
//  - FastTilt: scans cast in-process with the simulator's laser model (noise, footprint,
//    mixed pixels) in the same scene while the arm nods at 1 rad/s, logged with
//    lcm::LogFile: there the mid-scan tilt must be measurably worse.
//  - Posts: the same, in the same room with a row of posts added 4.5 m in front of the
//    far wall, so that every scan crosses depth edges: the simulator's own count of mixed
//    beams is asserted first (the filter's check cannot pass on a scene without edges),
//    then the filter's catch and cost.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <set>
#include <sstream>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/world.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "synthetic_log.hpp"
#include "../e2e/fixture_state.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/calibration-room.toml";

double median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct TruthSweep {
  std::int64_t start = 0;
  int pose = 0;
};

std::vector<TruthSweep> read_truth_sweeps(const std::string& path) {
  std::vector<TruthSweep> out;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string cell;
    std::vector<std::string> c;
    while (std::getline(ss, cell, ',')) c.push_back(cell);
    if (c.size() >= 6) out.push_back({std::stoll(c[1]), std::stoi(c[5])});
  }
  return out;
}

// Distances of a sweep's points to the true surfaces, given the robot pose it was scanned from.
std::vector<double> distances(const Sweep& sw, const sim::RayCaster& rc, const Isometry& T_world_base) {
  const Isometry T = T_world_base * sw.rig.T_base_arm(sw.reference_tilt_rad);
  std::vector<double> d;
  d.reserve(sw.cloud.size());
  for (const auto& p : sw.cloud.xyz) d.push_back(rc.distance_to_surface(T * p.cast<double>()));
  return d;
}

struct Stats {
  double median = 0;
  std::size_t points = 0;
  std::size_t far = 0;  // further than 5 sigma from any surface
};

TEST(SweepsSim, RealChainPointsLieOnTheTrueSurfaces) {
  // The fixture's output; LASERCAM_E2E_DIR points at another run's (e.g. another build tree).
  const char* env = std::getenv("LASERCAM_E2E_DIR");
  const fs::path dir = env ? fs::path(env) : fs::path(LASERCAM_BINARY_DIR) / "e2e" / "calibration-room";
  if (const auto f = e2e::fixture_state(dir, "log_calibration_room"); !f.have_log) GTEST_SKIP() << f.why_not;
  auto scene = sim::load_scene(kScene);
  ASSERT_TRUE(scene.has_value()) << scene.error().message;
  const sim::RayCaster rc(*scene);
  const double sigma = scene->laser.range_noise_m;
  auto log = read_log((dir / "lasercam.lcmlog").string());
  ASSERT_TRUE(log.has_value()) << log.error().message;
  const auto truth = read_truth_sweeps((dir / "truth" / "sweeps.csv").string());
  ASSERT_FALSE(truth.empty());

  SweepOptions on, off_interp, off_mixed;
  off_interp.per_beam_tilt = false;
  off_mixed.mixed.enabled = false;
  auto A = assemble_sweeps(*log, on);
  auto B = assemble_sweeps(*log, off_interp);
  auto C = assemble_sweeps(*log, off_mixed);
  ASSERT_TRUE(A && B && C) << (A ? "" : A.error().message);
  ASSERT_GE(A->sweeps.size(), 2u);

  std::vector<double> all_on, all_mid;
  std::size_t far_on = 0, far_off = 0, good_removed = 0, removed = 0, points_off = 0;
  for (std::size_t k = 0; k < A->sweeps.size(); ++k) {
    const Sweep& a = A->sweeps[k];
    // Match the truth sweep by start time, never by index alone.
    const auto t = std::min_element(truth.begin(), truth.end(), [&](const auto& x, const auto& y) {
      return std::llabs(x.start - a.start_utime) < std::llabs(y.start - a.start_utime);
    });
    ASSERT_LT(std::llabs(t->start - a.start_utime), 200000) << "sweep " << a.id << " has no truth row";
    const Isometry T_world_base = scene->pose(t->pose).T_world_base;
    const auto da = distances(a, rc, T_world_base);
    const auto db = distances(B->sweeps[k], rc, T_world_base);
    const auto dc = distances(C->sweeps[k], rc, T_world_base);
    all_on.insert(all_on.end(), da.begin(), da.end());
    all_mid.insert(all_mid.end(), db.begin(), db.end());
    far_on += static_cast<std::size_t>(std::count_if(da.begin(), da.end(), [&](double d) { return d > 5 * sigma; }));
    far_off += static_cast<std::size_t>(std::count_if(dc.begin(), dc.end(), [&](double d) { return d > 5 * sigma; }));
    // What the filter removed, by grid cell: mixed (far off) or good.
    std::set<std::pair<int, int>> kept;
    for (std::size_t i = 0; i < a.cloud.size(); ++i) kept.emplace(a.cloud.row[i], a.cloud.col[i]);
    const Sweep& c = C->sweeps[k];
    points_off += c.cloud.size();
    for (std::size_t i = 0; i < c.cloud.size(); ++i) {
      if (kept.contains({c.cloud.row[i], c.cloud.col[i]})) continue;
      ++removed;
      if (dc[i] <= 3 * sigma) ++good_removed;
    }
    EXPECT_EQ(a.stats.mixed_removed, c.cloud.size() - a.cloud.size());
  }
  const double med_on = median(all_on), med_mid = median(all_mid);
  std::printf("real chain, %zu sweeps, %zu points: median distance %.4f m (per-beam tilt), %.4f m "
              "(mid-scan tilt); range noise %.4f m\n",
              A->sweeps.size(), all_on.size(), med_on, med_mid, sigma);
  std::printf("points > 5 sigma off any surface: %zu without the mixed-pixel filter, %zu with it; "
              "filter removed %zu of %zu points, %zu of them within 3 sigma of a surface\n",
              far_off, far_on, removed, points_off, good_removed);
  EXPECT_LT(med_on, 1.5 * sigma);
  EXPECT_LE(med_on, med_mid * 1.001);
  // The room's depth edges (targets, table, cabinet) give docs/sweeps.md's 1,165 points far
  // off with the filter off; fewer than 500 would mean the log lacks the edges the next
  // check needs (the check with guaranteed edges is Posts below).
  ASSERT_GE(far_off, 500u);
  EXPECT_LT(static_cast<double>(far_on), 0.5 * static_cast<double>(far_off));
  EXPECT_LT(static_cast<double>(good_removed), 0.01 * static_cast<double>(points_off));
}

// Scans of the simulator's scene with its laser model, the arm nodding at `speed`;
// *mixed_beams, when given, counts the beams the simulator blended from two surfaces.
testing::SynthLog sim_scans(const sim::Scene& scene, double speed, std::uint64_t seed,
                            std::size_t* mixed_beams = nullptr) {
  // The motion and message scaffolding of the synthetic log, ranges replaced by the sim's.
  testing::SynthConfig cfg;
  cfg.rig = scene.rig;
  cfg.tilt_lo_rad = -0.25;
  cfg.tilt_hi_rad = 0.25;
  cfg.tilt_speed_rad_s = speed;
  cfg.sweeps = 1;
  cfg.dwell_s = 0.2;
  testing::SynthLog L = make_synthetic(cfg);
  const sim::World world(scene);
  std::mt19937_64 rng(seed);
  const Isometry T_world_base = scene.pose(0).T_world_base;
  for (auto& s : L.scans) {
    for (int j = 0; j < s.nbeams; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      const double bt = static_cast<double>(s.utime) +
                        1e6 * ((j % s.interlace) * static_cast<double>(s.revolution_s) +
                               (j / s.interlace) * static_cast<double>(s.beam_dt_s));
      const Isometry T = T_world_base * scene.rig.T_base_arm(L.tilt_at(bt)) * scene.rig.T_arm_laser;
      const double a = static_cast<double>(s.start_angle_rad) + j * static_cast<double>(s.angle_step_rad);
      const sim::BeamSample b = world.cast_beam_from(T, a, 80.0, rng);
      const bool valid = b.kind == sim::BeamSample::Kind::Valid;
      if (mixed_beams && valid && b.mixed) ++*mixed_beams;
      s.range_m[uj] = valid ? static_cast<float>(b.range_m) : 0.0f;
      s.code[uj] = valid ? static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_VALID)
                         : static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_NO_RETURN);
      s.reflectivity[uj] = static_cast<std::int8_t>(b.reflect > 0 ? 3 : 0);
    }
  }
  return L;
}

TEST(SweepsSim, MidScanTiltIsMeasurablyWorseAtFastTilt) {
  auto scene = sim::load_scene(kScene);
  if (!scene) GTEST_SKIP() << "scene not loadable: " << scene.error().message;
  const sim::RayCaster rc(*scene);
  const double sigma = scene->laser.range_noise_m;
  for (double speed : {0.25, 1.0}) {
    const testing::SynthLog L = sim_scans(*scene, speed, 3);
    const std::string path = testing::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_sim") + "/fast.lcmlog";
    testing::write_log(L, path);
    auto log = read_log(path);
    ASSERT_TRUE(log.has_value());
    SweepOptions on, off;
    off.per_beam_tilt = false;
    auto a = assemble_sweeps(*log, on);
    auto b = assemble_sweeps(*log, off);
    ASSERT_TRUE(a && b);
    const Isometry T = scene->pose(0).T_world_base;
    const double med_on = median(distances(a->sweeps[0], rc, T));
    const double med_off = median(distances(b->sweeps[0], rc, T));
    std::printf("simulated scans at %.2f rad/s: median distance %.4f m per-beam tilt, %.4f m mid-scan "
                "tilt (noise %.3f m), %zu points, %llu mixed removed\n",
                speed, med_on, med_off, sigma, a->sweeps[0].cloud.size(),
                static_cast<unsigned long long>(a->sweeps[0].stats.mixed_removed));
    EXPECT_LT(med_on, 1.5 * sigma);
    if (speed >= 1.0) {
      EXPECT_GT(med_off, 1.15 * med_on);
    }
  }
}

// The room with nine posts (0.15 m square, 2.2 m tall) across the view of pose 0, 3 m ahead
// and 4.5 m before the far wall: each scan crosses 18 vertical depth edges.
sim::Scene room_with_posts(sim::Scene scene) {
  for (int i = -4; i <= 4; ++i) {
    sim::Object post;
    post.kind = sim::Object::Kind::Box;
    post.name = "post" + std::to_string(i);
    scene.objects.push_back(post);
    const int object = static_cast<int>(scene.objects.size()) - 1;
    sim::add_box(scene, object, Eigen::Vector3d(3.0, 0.5 * i, 1.1), Eigen::Vector3d(0.15, 0.15, 2.2), 0.0);
  }
  return scene;
}

TEST(SweepsSim, MixedPixelFilterAtThePostsEdges) {
  auto room = sim::load_scene(kScene);
  if (!room) GTEST_SKIP() << "scene not loadable: " << room.error().message;
  const sim::Scene scene = room_with_posts(*room);
  const sim::RayCaster rc(scene);
  const double sigma = scene.laser.range_noise_m;
  ASSERT_TRUE(scene.laser.mixed_pixels);
  // The calibration session's nod, 6 deg/s (tests/e2e, scripts/demo).
  std::size_t mixed_beams = 0;
  const testing::SynthLog L = sim_scans(scene, 6.0 * std::numbers::pi / 180.0, 5, &mixed_beams);
  const std::string path = testing::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_sim") + "/posts.lcmlog";
  testing::write_log(L, path);
  auto log = read_log(path);
  ASSERT_TRUE(log.has_value()) << log.error().message;
  SweepOptions on, off;
  off.mixed.enabled = false;
  auto a = assemble_sweeps(*log, on);
  auto c = assemble_sweeps(*log, off);
  ASSERT_TRUE(a && c);
  ASSERT_EQ(a->sweeps.size(), 1u);
  ASSERT_EQ(c->sweeps.size(), 1u);
  const Isometry T = scene.pose(0).T_world_base;
  const auto da = distances(a->sweeps[0], rc, T);
  const auto dc = distances(c->sweeps[0], rc, T);
  const auto far = [&](const std::vector<double>& d) {
    return static_cast<std::size_t>(std::count_if(d.begin(), d.end(), [&](double x) { return x > 5 * sigma; }));
  };
  const std::size_t far_off = far(dc), far_on = far(da);
  std::set<std::pair<int, int>> kept;
  const Sweep& sa = a->sweeps[0];
  const Sweep& sc = c->sweeps[0];
  for (std::size_t i = 0; i < sa.cloud.size(); ++i) kept.emplace(sa.cloud.row[i], sa.cloud.col[i]);
  std::size_t removed = 0, good_removed = 0;
  for (std::size_t i = 0; i < sc.cloud.size(); ++i) {
    if (kept.contains({sc.cloud.row[i], sc.cloud.col[i]})) continue;
    ++removed;
    if (dc[i] <= 3 * sigma) ++good_removed;
  }
  std::printf("posts: %zu scans, %zu points; the simulator blended %zu beams; > 5 sigma off every "
              "surface: %zu filter off, %zu on; filter removed %zu, %zu of them within 3 sigma\n",
              L.scans.size(), sc.cloud.size(), mixed_beams, far_off, far_on, removed, good_removed);
  // The setup guarantees edges: 18 edges a scan, a footprint (0.25 deg) half the beam step
  // (0.5 deg), about 9 blended beams a scan; at least 4 a scan must be there.
  ASSERT_GE(mixed_beams, 4 * L.scans.size());
  ASSERT_GE(far_off, 2 * L.scans.size());
  // The same bounds as on the real chain: fewer than half the far points left, under 1% of
  // the points removed good.
  EXPECT_LT(static_cast<double>(far_on), 0.5 * static_cast<double>(far_off));
  EXPECT_LT(static_cast<double>(good_removed), 0.01 * static_cast<double>(sc.cloud.size()));
  EXPECT_EQ(sa.stats.mixed_removed, sc.cloud.size() - sa.cloud.size());
}

}  // namespace
}  // namespace lasercam::ws

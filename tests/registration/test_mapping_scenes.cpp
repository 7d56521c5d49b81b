// The map graph on the buildings that broke chained registration (issue 15), recorded by the
// simulator's offline recorder (tests/registration/record_scenes.sh into BINARY_DIR/offline)
// and checked against the truth. An evaluation run by hand (target eval_mapping_scenes), not a
// ctest case: these aims are not met yet (docs/registration.md, "Maps of new buildings").
//   - without odometry, on every scene: ATE (aligned) within 5 cm, and not one consecutive
//     pair off by more than 10 cm or 1 degree without a flag (zero silent failures);
//   - with odometry (2 % drift) where the scene has it: every pair right;
//   - the loop: loop closures found, the end point within 2 cm after optimisation, and a
//     deliberately injected false loop closure rejected or harmless.
// Figures are recorded as test properties (docs/registration.md, "Maps of new buildings").
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/odometry.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;

constexpr double kAteBoundM = 0.05;   // issue 15: ATE at most 5 cm without odometry
constexpr double kPairBoundM = 0.10;  // a pair beyond these must be flagged
constexpr double kPairBoundDeg = 1.0;

struct Scene {
  std::vector<Cloud> clouds;
  std::vector<std::optional<OdometryPose>> odometry;
  std::vector<Eigen::Isometry3d> truth;  // per sweep, matched by time
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  bool ok = false;
  std::string why;
};

Scene load(const std::string& name) {
  Scene s;
  const fs::path dir = fs::path(LASERCAM_BINARY_DIR) / "offline" / name;
  if (!fs::exists(dir / "lasercam.lcmlog")) {
    s.why = "no offline log at " + dir.string() + " (tests/registration/record_scenes.sh)";
    return s;
  }
  auto log = read_log((dir / "lasercam.lcmlog").string());
  if (!log) {
    s.why = log.error().message;
    return s;
  }
  // The sweeps with the true rig (the scenes are recorded with the shipped robot's errors):
  // what calibrate-rig gives at best, so that these figures are registration's alone.
  SweepOptions so;
  if (fs::exists(dir / "truth" / "rig.toml")) {
    auto rig = load_rig((dir / "truth" / "rig.toml").string());
    if (!rig) {
      s.why = rig.error().message;
      return s;
    }
    so.rig = *rig;
  }
  auto set = assemble_sweeps(*log, so);
  if (!set) {
    s.why = set.error().message;
    return s;
  }
  auto truth = read_tum((dir / "truth" / "poses.tum").string());
  if (!truth) {
    s.why = truth.error().message;
    return s;
  }
  for (const auto& sw : set->sweeps) {
    const StampedPose* best = nullptr;
    for (const auto& p : *truth)
      if (!best || std::abs(p.t_s - sw.start_utime * 1e-6) < std::abs(best->t_s - sw.start_utime * 1e-6)) best = &p;
    if (!best || std::abs(best->t_s - sw.start_utime * 1e-6) > 0.5) {
      s.why = "sweep " + std::to_string(sw.id) + " has no truth pose";
      return s;
    }
    s.truth.push_back(best->T);
    s.clouds.push_back(in_base_frame(sw, sw.cloud));
  }
  s.odometry = odometry_at_sweeps(*log, set->sweeps);
  s.viewpoint = laser_viewpoint(set->rig);
  s.ok = true;
  return s;
}

// LASERCAM_EVAL_PLANE_TERMS=1: the pairs with the planes as ICP terms
// (RegistrationOptions::plane_terms; docs/registration.md, "Planes in the ICP").
MappingOptions options() {
  MappingOptions opt;
  opt.registration.plane_terms = std::getenv("LASERCAM_EVAL_PLANE_TERMS") != nullptr;
  return opt;
}

struct Check {
  int wrong = 0, silent = 0;
  double worst_m = 0, worst_deg = 0;
  double ate_aligned_m = 0;
};

Check check(const MapGraph& g, const std::vector<Eigen::Isometry3d>& truth) {
  Check c;
  Trajectory est, ref;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (g.poses[k].placed) {
      est.push_back({static_cast<double>(k), g.T_map_base[k]});
      ref.push_back({static_cast<double>(k), truth[k]});
    }
    if (k == 0) continue;
    if (!g.poses[k].placed || !g.poses[k - 1].placed) {
      EXPECT_TRUE(g.pair_flagged(k));
      ++c.wrong;
      continue;
    }
    const Eigen::Isometry3d e = g.T_map_base[k - 1].inverse() * g.T_map_base[k];
    const Eigen::Isometry3d t = truth[k - 1].inverse() * truth[k];
    const double em = (e.translation() - t.translation()).norm();
    const double ed = Eigen::AngleAxisd(e.linear().transpose() * t.linear()).angle() * 180.0 / M_PI;
    c.worst_m = std::max(c.worst_m, em);
    c.worst_deg = std::max(c.worst_deg, ed);
    if (em > kPairBoundM || ed > kPairBoundDeg) {
      ++c.wrong;
      if (!g.pair_flagged(k)) ++c.silent;
      std::printf("  pair %zu: off by %.3f m %.2f deg, %s\n", k, em, ed, g.pair_flagged(k) ? "flagged" : "NOT FLAGGED");
    }
  }
  auto te = compare_trajectories(est, ref, 0.1);
  c.ate_aligned_m = te ? te->ate_aligned_rmse_m : NAN;
  return c;
}

void report(const char* name, const MapGraph& g, const Check& c, const std::vector<Eigen::Isometry3d>& truth) {
  std::printf("%s: %zu sweeps, %zu placed, %zu flagged; %zu window, %zu loop, %zu odometry edges; ATE (aligned) "
              "%.2f cm; worst pair %.2f cm %.3f deg; %d pairs beyond 10 cm / 1 deg, %d of them silent\n",
              name, g.poses.size(), g.placed_poses(), g.flagged_poses(), g.count(EdgeKind::kWindow, true),
              g.count(EdgeKind::kLoop, true), g.count(EdgeKind::kOdometry, true), 100 * c.ate_aligned_m,
              100 * c.worst_m, c.worst_deg, c.wrong, c.silent);
  for (std::size_t k = 0; k < g.poses.size(); ++k)
    for (const auto& r : g.poses[k].reasons) std::printf("    pose %zu: %s\n", k, r.c_str());
  // Every edge, for tracing a failure (LASERCAM_EVAL_EDGES=1).
  if (std::getenv("LASERCAM_EVAL_EDGES"))
    for (const auto& e : g.edges) {
      std::string flags;
      for (const auto& f : e.flags) flags += " " + f;
      // The edge's measurement against the truth, and the optimised poses' against it.
      const auto off = [&](const Eigen::Isometry3d& T) {
        const Eigen::Isometry3d t = truth[static_cast<std::size_t>(e.from)].inverse() * truth[static_cast<std::size_t>(e.to)];
        return std::pair{(T.translation() - t.translation()).norm(),
                         Eigen::AngleAxisd(T.linear().transpose() * t.linear()).angle() * 180.0 / M_PI};
      };
      const auto [em, ed] = off(e.T_from_to);
      const auto [pm, pd] = off(g.T_map_base[static_cast<std::size_t>(e.from)].inverse() * g.T_map_base[static_cast<std::size_t>(e.to)]);
      std::printf("    edge %s %d->%d %s%s%s%s x%.2f y%.2f score %.2f amb %.2f weak %d/%zu contradicted %zu fs %.4f "
                  "truth: edge %.3f m %.2f deg, poses %.3f m %.2f deg %s (hypotheses %zu; %s)\n",
                  edge_kind_name(e.kind), e.from, e.to, verdict_name(e.verdict), flags.c_str(),
                  e.in_graph ? " [graph]" : "", e.rejected ? " [rejected]" : "", e.T_from_to.translation().x(),
                  e.T_from_to.translation().y(), e.evidence.score, e.evidence.ambiguity, e.evidence.weak ? 1 : 0,
                  e.evidence.weak_points, e.evidence.contradicted, e.evidence.violations, em, ed, pm, pd,
                  e.rejected_reason.c_str(), e.evidence.hypotheses, e.registration.message.c_str());
    }
  for (const auto& lc : g.loop_candidates)
    std::printf("    loop candidate %d->%d descriptor %.2f estimate %.1f m: %s\n", lc.from, lc.to, lc.descriptor_distance,
                lc.estimate_distance_m, lc.outcome.c_str());
  ::testing::Test::RecordProperty("ate_aligned_cm", std::to_string(100 * c.ate_aligned_m));
  ::testing::Test::RecordProperty("worst_pair_cm", std::to_string(100 * c.worst_m));
  ::testing::Test::RecordProperty("flagged_poses", std::to_string(g.flagged_poses()));
  ::testing::Test::RecordProperty("silent_failures", std::to_string(c.silent));
}

class MappingScene : public ::testing::TestWithParam<const char*> {};

TEST_P(MappingScene, WithoutOdometryNoSilentFailureAndAteWithin5cm) {
  const Scene s = load(GetParam());
  if (!s.ok) GTEST_SKIP() << s.why;
  MappingOptions opt = options();
  opt.viewpoint = s.viewpoint;
  const MapGraph g = build_map_graph(s.clouds, {}, opt);
  const Check c = check(g, s.truth);
  report(GetParam(), g, c, s.truth);
  EXPECT_EQ(c.silent, 0) << "pairs wrong beyond 10 cm / 1 deg without a flag";
  EXPECT_LE(c.ate_aligned_m, kAteBoundM);
}

INSTANTIATE_TEST_SUITE_P(Scenes, MappingScene,
                         ::testing::Values("repeated-hall", "long-corridor", "loop", "floor"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

class MappingSceneWithOdometry : public ::testing::TestWithParam<const char*> {};

TEST_P(MappingSceneWithOdometry, EveryPairRight) {
  const Scene s = load(GetParam());
  if (!s.ok) GTEST_SKIP() << s.why;
  ASSERT_FALSE(s.odometry.empty()) << GetParam() << " has no [odometry]";
  MappingOptions opt = options();
  opt.viewpoint = s.viewpoint;
  const MapGraph g = build_map_graph(s.clouds, s.odometry, opt);
  const Check c = check(g, s.truth);
  report(GetParam(), g, c, s.truth);
  EXPECT_TRUE(g.odometry);
  EXPECT_EQ(c.wrong, 0) << "worst pair " << c.worst_m << " m, " << c.worst_deg << " deg";
  EXPECT_EQ(c.silent, 0);
}

INSTANTIATE_TEST_SUITE_P(Scenes, MappingSceneWithOdometry, ::testing::Values("repeated-hall", "loop", "floor"),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (auto& ch : n)
                             if (ch == '-') ch = '_';
                           return n;
                         });

TEST(MappingLoop, ClosesWithin2cmAndAFalseClosureIsHarmless) {
  const Scene s = load("loop");
  if (!s.ok) GTEST_SKIP() << s.why;
  MappingOptions opt = options();
  opt.viewpoint = s.viewpoint;
  const MapGraph g = build_map_graph(s.clouds, {}, opt);
  const Check c = check(g, s.truth);
  report("loop", g, c, s.truth);
  EXPECT_GE(g.count(EdgeKind::kLoop, true), 1u);
  const auto end_error = [&](const MapGraph& m) {
    return ((m.T_map_base.front().inverse() * m.T_map_base.back()).translation() -
            (s.truth.front().inverse() * s.truth.back()).translation())
        .norm();
  };
  const double end = end_error(g);
  std::printf("loop: end point %.2f cm off the truth after optimisation\n", 100 * end);
  RecordProperty("end_point_cm", std::to_string(100 * end));
  EXPECT_LE(end, 0.02);

  // A false closure: the last sweep said to be 3 m and 20 degrees from where it is, relative
  // to a sweep in the middle of the loop.
  const int mid = static_cast<int>(s.clouds.size() / 2), last = static_cast<int>(s.clouds.size()) - 1;
  Eigen::Isometry3d wrong = s.truth[static_cast<std::size_t>(mid)].inverse() * s.truth[static_cast<std::size_t>(last)];
  wrong = wrong * Eigen::Translation3d(3.0, 0.0, 0.0) * Eigen::AngleAxisd(20.0 * M_PI / 180, Eigen::Vector3d::UnitZ());
  opt.inject_loop_closures.push_back({mid, last, wrong});
  const MapGraph h = build_map_graph(s.clouds, {}, opt);
  const Check ch = check(h, s.truth);
  report("loop + false closure", h, ch, s.truth);
  bool rejected = false;
  for (const auto& e : h.edges)
    if (e.kind == EdgeKind::kInjected) rejected = e.rejected || !e.in_graph;
  std::printf("loop + false closure: %s, end point %.2f cm\n", rejected ? "rejected" : "kept", 100 * end_error(h));
  EXPECT_TRUE(rejected || (end_error(h) <= 0.02 && ch.ate_aligned_m <= kAteBoundM));
  EXPECT_EQ(ch.silent, 0);
}

}  // namespace
}  // namespace lasercam::ws

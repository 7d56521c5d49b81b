// The map graph (ws/mapping.hpp) on synthetic sweeps with exact truth: verdicts, window and
// loop-closure edges, the robust pose graph, odometry, flags. Scenes from
// synthetic_scene.hpp (boxes ray cast by a tilting scanner model, 1 cm range noise).
//
// The rule every case checks, pair by pair ("zero silent failures"): a consecutive pair whose
// relative pose in the final trajectory is off the truth by more than 10 cm or 1 degree is
// flagged.
#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "lasercam/ws/mapping.hpp"
#include "synthetic_scene.hpp"

namespace lasercam::ws {
namespace {

using test::pose;
using test::rot_err_deg;
using test::trans_err_m;

constexpr double kPairBoundM = 0.10;
constexpr double kPairBoundDeg = 1.0;

test::Scanner scanner(unsigned seed) {
  test::Scanner sc;
  sc.az_step_deg = 1.0;  // coarser than the LMS (0.5 deg) to keep the test quick
  sc.el_step_deg = 1.0;
  sc.seed = seed;
  return sc;
}

// Sweeps from the truth poses (sensor = base), in the base frame.
std::vector<Cloud> sweeps(const test::Scene& scene, const std::vector<Eigen::Isometry3d>& truth) {
  std::vector<Cloud> out;
  for (std::size_t k = 0; k < truth.size(); ++k)
    out.push_back(test::sweep(scene, truth[k], scanner(static_cast<unsigned>(11 + k))));
  return out;
}

// Counts pairs off by more than the bounds, and those of them not flagged.
struct PairCheck {
  int wrong = 0;
  int silent = 0;
  double worst_m = 0, worst_deg = 0;
};
PairCheck check_pairs(const MapGraph& g, const std::vector<Eigen::Isometry3d>& truth) {
  PairCheck c;
  for (std::size_t k = 1; k < truth.size(); ++k) {
    if (!g.poses[k].placed || !g.poses[k - 1].placed) {
      EXPECT_TRUE(g.pair_flagged(k));
      continue;
    }
    const Eigen::Isometry3d est = g.T_map_base[k - 1].inverse() * g.T_map_base[k];
    const Eigen::Isometry3d tru = truth[k - 1].inverse() * truth[k];
    const double em = trans_err_m(est, tru), ed = rot_err_deg(est, tru);
    c.worst_m = std::max(c.worst_m, em);
    c.worst_deg = std::max(c.worst_deg, ed);
    if (em > kPairBoundM || ed > kPairBoundDeg) {
      ++c.wrong;
      if (!g.pair_flagged(k)) ++c.silent;
      std::printf("pair %zu: off by %.3f m %.2f deg, %s\n", k, em, ed, g.pair_flagged(k) ? "flagged" : "NOT FLAGGED");
    }
  }
  return c;
}

std::vector<Eigen::Isometry3d> relative_to_first(std::vector<Eigen::Isometry3d> T) {
  const Eigen::Isometry3d inv = T.front().inverse();
  for (auto& t : T) t = inv * t;
  return T;
}

double endpoint_error(const MapGraph& g, const std::vector<Eigen::Isometry3d>& truth) {
  return trans_err_m(g.T_map_base.back(), truth.back());
}

void print_edges(const MapGraph& g) {
  for (const auto& e : g.edges) {
    if (e.kind == EdgeKind::kOdometry) continue;
    std::printf("  %s %d->%d %s", edge_kind_name(e.kind), e.from, e.to, verdict_name(e.verdict));
    for (const auto& f : e.flags) std::printf(" %s", f.c_str());
    std::printf(" ov %.2f amb %.2f hyp %zu res %.3f m %.2f deg%s%s\n", e.evidence.overlap, e.evidence.ambiguity,
                e.evidence.hypotheses, e.residual_m, e.residual_deg, e.in_graph ? " [graph]" : "",
                e.rejected ? (" rejected: " + e.rejected_reason).c_str() : "");
  }
}

// ---- The rule for a window edge overruling a sequential one ------------------------------

// Window pair 16->19 of the loop scene (docs/registration.md, "Verdicts"): no point within
// 5 cm of the other sweep at the true motion, a good result 4.78 m along the next leg that
// displaced the right sequential edges. The rule: such a window edge may overrule only when
// it sees the sequential edge's choice.
TEST(WindowRule, OverrulesOnlyWhatItCanSee) {
  const MappingOptions opt;
  VisibilityCheck none;
  none.sampled = 4000;
  none.tested = 3000;
  none.violations = 0;
  // Seen by overlap: at least the usable overlap under the sequential choice.
  EXPECT_TRUE(window_sees_sequential_choice(opt.min_overlap_to_use, none, 0.0, opt));
  EXPECT_TRUE(window_sees_sequential_choice(0.6, none, 0.0, opt));
  // Not seen: little overlap there, and free space does not contradict the choice.
  EXPECT_FALSE(window_sees_sequential_choice(0.0, none, 0.0, opt));
  EXPECT_FALSE(window_sees_sequential_choice(0.099, none, 0.0, opt));
  // Seen by free space: enough points, and a share above the window result's own.
  VisibilityCheck through = none;
  through.violations = 300;  // 10 % of the tested points
  EXPECT_TRUE(window_sees_sequential_choice(0.0, through, 0.02, opt));
  // ... but not when the window's own result is as contradicted (no margin over it),
  EXPECT_FALSE(window_sees_sequential_choice(0.0, through, 0.1, opt));
  // ... nor on fewer points than the contradiction needs, whatever their share.
  VisibilityCheck few;
  few.tested = 20;
  few.violations = opt.contradiction_min_points - 1;
  EXPECT_FALSE(window_sees_sequential_choice(0.0, few, 0.0, opt));
  few.violations = opt.contradiction_min_points;
  few.tested = opt.contradiction_min_points;
  EXPECT_TRUE(window_sees_sequential_choice(0.0, few, 0.0, opt));
}

// ---- The pose graph alone ----------------------------------------------------------------

// An edge in the graph from pose `from` to `to`.
GraphEdge graph_edge(int from, int to, EdgeKind kind, const Eigen::Isometry3d& T_from_to,
                     const Matrix6d& info) {
  GraphEdge e;
  e.from = from;
  e.to = to;
  e.kind = kind;
  e.T_from_to = T_from_to;
  e.information = info;
  e.in_graph = true;
  return e;
}

TEST(PoseGraph, RecoversAChainAndRejectsAFalseLoopClosure) {
  std::mt19937 rng(5);
  std::normal_distribution<double> nt(0.0, 0.01), nr(0.0, 0.002);
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < 12; ++k) {
    const double a = 2.0 * std::numbers::pi * k / 12.0;
    truth.push_back(pose(5 * std::cos(a), 5 * std::sin(a), 0, 0, 0, a * 180 / std::numbers::pi + 90));
  }
  truth = relative_to_first(truth);
  const auto noisy = [&](const Eigen::Isometry3d& T) {
    Eigen::Isometry3d N = pose(nt(rng), nt(rng), nt(rng), nr(rng) * 57.3, nr(rng) * 57.3, nr(rng) * 57.3);
    return T * N;
  };
  Matrix6d info = Matrix6d::Zero();
  info.diagonal() << 1e4, 1e4, 1e4, 2.5e5, 2.5e5, 2.5e5;
  std::vector<GraphEdge> edges;
  for (int k = 1; k < 12; ++k)
    edges.push_back(graph_edge(k - 1, k, EdgeKind::kSequential,
                               noisy(truth[k - 1].inverse() * truth[k]), info));
  const GraphEdge loop = graph_edge(0, 11, EdgeKind::kLoop, truth[0].inverse() * truth[11], info);
  edges.push_back(loop);
  GraphEdge wrong = loop;  // a false closure: 3 m and 20 degrees off
  wrong.from = 2;
  wrong.to = 8;
  wrong.kind = EdgeKind::kInjected;
  wrong.T_from_to = (truth[2].inverse() * truth[8]) * pose(3, 0, 0, 0, 0, 20);
  edges.push_back(wrong);

  std::vector<Eigen::Isometry3d> init(12);
  init[0] = Eigen::Isometry3d::Identity();
  for (int k = 1; k < 12; ++k) init[static_cast<std::size_t>(k)] = init[static_cast<std::size_t>(k - 1)] * edges[static_cast<std::size_t>(k - 1)].T_from_to;
  PoseGraphResult r = optimise_pose_graph(init, edges, 3.0, true);
  ASSERT_TRUE(r.converged) << r.summary;
  // The Cauchy loss keeps the false edge from bending the circle: every pose within 5 cm.
  for (int k = 0; k < 12; ++k) EXPECT_LT(trans_err_m(r.T[static_cast<std::size_t>(k)], truth[static_cast<std::size_t>(k)]), 0.05) << k;
  EXPECT_GT(edges.back().chi2, 22.46);  // and its residual stands out
  EXPECT_LT(edges[11].chi2, 22.46);     // while the true closure's does not
  ASSERT_EQ(r.sigma.size(), 12u);
  EXPECT_GT(r.sigma[6].head<3>().norm(), r.sigma[1].head<3>().norm());  // furthest from the fixed pose
}

// A wrong window edge (2.5 m off, as sure of itself as a registration is) that the estimate
// so far took, against the odometry alone: under a robust loss on both, the Cauchy loss flattens
// the odometry's 62-sigma residual and the wrong edge wins at no cost, its own chi-square near
// zero, so no rejection round can see it (the simulated building, window edge 95->98, before the
// fix). Odometry edges are therefore not robustified: the pose follows the odometry and the wrong
// edge stands out to be rejected.
TEST(PoseGraph, OdometryIsNotOutvotedByAWrongEdge) {
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < 6; ++k) truth.push_back(pose(2.0 * k, 0, 0, 0, 0, 0));
  Matrix6d odo_info = Matrix6d::Zero();  // 4 cm and 0.5 degree a step: 2 % drift
  odo_info.diagonal() << 625, 625, 625, 13131, 13131, 13131;
  Matrix6d reg_info = Matrix6d::Zero();  // 1 cm and 0.1 degree: a registration
  reg_info.diagonal() << 1e4, 1e4, 1e4, 3.3e5, 3.3e5, 3.3e5;
  std::vector<GraphEdge> edges;
  for (int k = 1; k < 6; ++k) {
    const Eigen::Isometry3d step = truth[k - 1].inverse() * truth[k];
    edges.push_back(
        graph_edge(k - 1, k, EdgeKind::kOdometry, step * pose(0.02, 0, 0, 0, 0, 0.2), odo_info));
    // The last step: no registration could be verified.
    if (k < 5) edges.push_back(graph_edge(k - 1, k, EdgeKind::kSequential, step, reg_info));
  }
  const GraphEdge wrong =  // an alias
      graph_edge(2, 5, EdgeKind::kWindow, truth[2].inverse() * truth[5] * pose(2.5, 0, 0, 0, 0, 3),
                 reg_info);
  edges.push_back(wrong);
  std::vector<Eigen::Isometry3d> init(truth.size(), Eigen::Isometry3d::Identity());
  for (int k = 1; k < 5; ++k)
    init[static_cast<std::size_t>(k)] = truth[static_cast<std::size_t>(k)];
  init[5] = truth[2] * wrong.T_from_to;  // the estimate so far took the window edge
  const PoseGraphResult r = optimise_pose_graph(init, edges, 3.0, false);
  ASSERT_TRUE(r.converged) << r.summary;
  EXPECT_LT(trans_err_m(r.T[5], truth[5]), 0.10);  // the odometry's step, drift and all
  EXPECT_GT(edges.back().chi2, 22.46);             // the wrong edge stands out to be rejected
}

TEST(PoseGraph, EdgeErrorIsZeroOnConsistentPosesAndLeftInTheFromFrame) {
  const Eigen::Isometry3d A = pose(1, 2, 0, 0, 0, 30), B = pose(3, 1, 0.2, 1, 2, 50);
  EXPECT_LT(edge_error(A, B, A.inverse() * B).norm(), 1e-12);
  const Vector6d e = edge_error(A, B, pose(-0.1, 0, 0, 0, 0, 0) * (A.inverse() * B));
  EXPECT_NEAR(e[0], 0.1, 1e-9);
  EXPECT_NEAR(e.tail<3>().norm(), 0.0, 1e-9);
}

// ---- Place recognition ---------------------------------------------------------------------

TEST(PlaceDescriptor, SamePlaceTurnedMatchesBetterThanAnotherPlace) {
  const test::Scene s = test::room();
  const Cloud a = test::sweep(s, pose(0, 0, 1, 0, 0, 0), scanner(1));
  const Cloud b = test::sweep(s, pose(0.2, 0.1, 1, 0, 0, 12), scanner(2));
  const Cloud c = test::sweep(s, pose(5.5, -1.0, 1, 0, 0, 150), scanner(3));
  const auto da = place_descriptor(a), db = place_descriptor(b), dc = place_descriptor(c);
  double yaw = 0;
  const double same = place_distance(da, db, &yaw);
  const double other = place_distance(da, dc);
  std::printf("descriptor distance: same place %.3f (yaw %.1f deg), other place %.3f\n", same, yaw * 57.2958, other);
  EXPECT_LT(same, other);
  EXPECT_LT(same, MappingOptions{}.loop_descriptor_max);
  EXPECT_NEAR(yaw * 180 / std::numbers::pi, 12.0, 7.0);  // one 6-degree sector either way
}

// ---- Whole graphs on synthetic buildings -----------------------------------------------------

// The robot turns on the spot in a room (a small circle, 20 degrees a sweep) until it faces
// where it started: window edges, a loop closure from the last sweeps to the first, the end
// point within 2 cm, no silent failure.
TEST(MapGraph, TurnInARoomClosesTheLoopAndNoPairIsSilentlyWrong) {
  const test::Scene s = test::room();
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k <= 18; ++k) {
    const double a = 20.0 * k * std::numbers::pi / 180.0;
    truth.push_back(pose(1.5 + 0.6 * std::cos(a), 0.6 * std::sin(a), 1.0, 0, 0, 20.0 * k));
  }
  truth = relative_to_first(truth);
  const auto clouds = sweeps(s, truth);
  const MapGraph g = build_map_graph(clouds, {}, MappingOptions{});
  print_edges(g);
  const PairCheck c = check_pairs(g, truth);
  EXPECT_EQ(c.silent, 0);
  EXPECT_EQ(g.placed_poses(), truth.size());
  EXPECT_GE(g.count(EdgeKind::kWindow, true), 10u);
  EXPECT_GE(g.count(EdgeKind::kLoop, true), 1u) << "the last sweeps are back at the first";
  EXPECT_LT(endpoint_error(g, truth), 0.02);
  EXPECT_EQ(g.flagged_poses(), 0u);
}

// Pillars every 2 m along a corridor, walked in steps of 2 m: translation along it is
// aliased exactly (nothing else in range tells the steps apart). Without odometry the
// graph cannot know; it must say so on every pair it gets wrong. With odometry (2 % drift)
// every pair is right.
test::Scene periodic_hall(double period_m) {
  test::Scene s;
  s.boxes.push_back({{-200, -4, 0}, {200, 4, 4}, true});
  for (double x = -200; x < 200; x += period_m) {
    s.boxes.push_back({{x, -2.2, 0}, {x + 0.4, -1.8, 4}, false});
    s.boxes.push_back({{x + 0.8, 1.8, 0}, {x + 1.2, 2.2, 4}, false});
  }
  return s;
}

std::vector<Eigen::Isometry3d> hall_path(int n, double step_m) {
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < n; ++k) truth.push_back(pose(k * step_m, 0.3 * std::sin(0.7 * k), 1.0, 0, 0, 4.0 * std::sin(0.9 * k)));
  return relative_to_first(truth);
}

TEST(MapGraph, PeriodicHallWithoutOdometryNeverFailsSilently) {
  const auto truth = hall_path(8, 2.0);
  const auto clouds = sweeps(periodic_hall(2.0), truth);
  const MapGraph g = build_map_graph(clouds, {}, MappingOptions{});
  print_edges(g);
  const PairCheck c = check_pairs(g, truth);
  std::printf("periodic hall, no odometry: %d pairs wrong, %d silent, %zu poses flagged\n", c.wrong, c.silent, g.flagged_poses());
  EXPECT_EQ(c.silent, 0);
  // The first pair has nothing to tell the aliases apart.
  EXPECT_TRUE(g.pair_flagged(1));
}

TEST(MapGraph, PeriodicHallWithOdometryIsRightEverywhere) {
  const auto truth = hall_path(8, 2.0);
  const auto clouds = sweeps(periodic_hall(2.0), truth);
  // Odometry: 2 % scale error and a heading random walk of 0.25 degree per metre (the
  // simulator's model in the mapping scenes, docs/odometry.md), covariance growing with it.
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::vector<std::optional<OdometryPose>> odo;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Matrix6d C = Matrix6d::Identity() * 1e-8;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (k > 0) {
      const Eigen::Isometry3d step = truth[k - 1].inverse() * truth[k];
      const double d = step.translation().norm();
      Eigen::Isometry3d err = pose(0.02 * d * n01(rng), 0.01 * d * n01(rng), 0, 0, 0, 0.25 * d * n01(rng));
      T = T * step * err;
      Vector6d g;
      g << std::pow(0.02 * d, 2), std::pow(0.02 * d, 2), 1e-6, 1e-6, 1e-6, std::pow(0.25 * d * M_PI / 180, 2);
      C.diagonal() += g;
    }
    odo.push_back(OdometryPose{T, C});
  }
  const MapGraph g = build_map_graph(clouds, odo, MappingOptions{});
  print_edges(g);
  const PairCheck c = check_pairs(g, truth);
  EXPECT_EQ(c.wrong, 0) << "worst pair " << c.worst_m << " m, " << c.worst_deg << " deg";
  EXPECT_EQ(c.silent, 0);
  EXPECT_TRUE(g.odometry);
}

// A corridor with nothing along it: the translation along the axis is free; the pairs say
// so (degenerate), so the poses are flagged rather than guessed silently.
TEST(MapGraph, FeaturelessCorridorIsFlaggedDegenerate) {
  std::vector<Eigen::Isometry3d> truth;
  for (int k = 0; k < 4; ++k) truth.push_back(pose(1.5 * k, 0.05 * k, 1.0, 0, 0, 2.0 * k));
  truth = relative_to_first(truth);
  const auto clouds = sweeps(test::corridor(), truth);
  const MapGraph g = build_map_graph(clouds, {}, MappingOptions{});
  print_edges(g);
  const PairCheck c = check_pairs(g, truth);
  EXPECT_EQ(c.silent, 0);
  for (std::size_t k = 1; k < truth.size(); ++k) EXPECT_TRUE(g.poses[k].flagged) << k;
  for (const auto& e : g.edges)
    if (e.kind == EdgeKind::kSequential) {
      EXPECT_NE(std::find(e.flags.begin(), e.flags.end(), "degenerate"), e.flags.end());
      EXPECT_GT(std::abs(e.evidence.weakest_direction[0]), 0.9) << "the free direction is the corridor's axis";
    }
}

// A sweep that shares nothing with the one before it, but registers well with the one after:
// the odometry alone links the first pair. That pair's step is the odometry's, drift
// included, so the pose after the break is flagged, and says why; the next pair, verified
// by registration, is not.
TEST(MapGraph, APairLinkedOnlyByTheOdometryIsFlagged) {
  const test::Scene s = test::room();
  Cloud a;  // scattered returns (foliage, say): nothing of the room
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  for (int i = 0; i < 20000; ++i) a.xyz.emplace_back(u(rng), u(rng), u(rng) + 12.0f);
  const std::vector<Eigen::Isometry3d> truth = {pose(0, 0, 1, 0, 0, 0), pose(0.6, 0.1, 1, 0, 0, 0),
                                                pose(1.1, 0.3, 1, 0, 0, 6)};
  const std::vector<Cloud> clouds = {a, test::sweep(s, truth[1], scanner(2)), test::sweep(s, truth[2], scanner(3))};
  std::vector<std::optional<OdometryPose>> odo;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    Matrix6d C = Matrix6d::Identity() * (1e-6 + 4e-4 * static_cast<double>(k));
    odo.push_back(OdometryPose{truth[0].inverse() * truth[k], C});
  }
  const MapGraph g = build_map_graph(clouds, odo, MappingOptions{});
  print_edges(g);
  ASSERT_EQ(g.poses.size(), 3u);
  ASSERT_TRUE(g.poses[1].placed);
  ASSERT_TRUE(g.poses[2].placed);
  EXPECT_TRUE(g.poses[1].flagged);
  bool says_odometry = false;
  for (const auto& r : g.poses[1].reasons) says_odometry = says_odometry || r.find("odometry alone") != std::string::npos;
  EXPECT_TRUE(says_odometry);
  EXPECT_TRUE(g.pair_flagged(1));
  EXPECT_FALSE(g.poses[2].flagged) << (g.poses[2].reasons.empty() ? "" : g.poses[2].reasons[0]);
}

TEST(MapGraph, OneSweepAndSweepsWithNoOverlapGiveAMessageAndWhatCanBePlaced) {
  const test::Scene s = test::room();
  const Cloud a = test::sweep(s, pose(0, 0, 1, 0, 0, 0), scanner(1));
  const MapGraph one = build_map_graph({a}, {}, MappingOptions{});
  ASSERT_EQ(one.poses.size(), 1u);
  EXPECT_TRUE(one.poses[0].placed);
  ASSERT_FALSE(one.problems.empty());
  EXPECT_NE(one.problems[0].find("one sweep"), std::string::npos);

  // The second sweep shares nothing with the first: scattered returns (foliage, say), no
  // surface of the room.
  Cloud b;
  std::mt19937 rng(9);
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  for (int i = 0; i < 20000; ++i) b.xyz.emplace_back(u(rng), u(rng), u(rng) + 12.0f);
  Cloud b_local = b;
  const MapGraph two = build_map_graph({a, b_local}, {}, MappingOptions{});
  EXPECT_TRUE(two.poses[0].placed);
  EXPECT_FALSE(two.poses[1].placed);
  EXPECT_TRUE(two.pair_flagged(1));
  EXPECT_EQ(two.flagged_poses(), 1u);
  ASSERT_FALSE(two.problems.empty());
  EXPECT_NE(two.problems.back().find("could not be placed"), std::string::npos);
}

}  // namespace
}  // namespace lasercam::ws

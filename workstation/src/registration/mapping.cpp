// The map graph (ws/mapping.hpp): pairwise constraints with verdicts, a window of earlier
// sweeps, loop closures from place recognition, odometry, and the robust pose graph.
//
// Steps, in order (numbered as in docs/registration.md, "Maps: the graph"):
//   1. each sweep k against k-1 (the prior: odometry, else the previous step), then against
//      up to `window` earlier sweeps (the prior: the estimate so far); each result gets its
//      evidence (hypotheses in distinct basins scored by the points, ambiguity, information,
//      overlap) and a verdict;
//   2. the chained estimate, taking the best-supported edge for each sweep;
//   3. loop-closure candidates (descriptor matches and sweeps near in the estimate, outside
//      the window), each verified like a pair and gated against the estimate;
//   4. the pose graph (Ceres, Cauchy loss), edges that disagree rejected and the graph
//      solved again, pose covariances;
//   5. the status of every pose (placed, flagged and why).
#include "lasercam/ws/mapping.hpp"

#include <algorithm>
#include <cstdio>
#include <cmath>
#include <deque>
#include <limits>
#include <memory>
#include <numeric>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace lasercam::ws {

const char* edge_kind_name(EdgeKind k) {
  switch (k) {
    case EdgeKind::kSequential: return "sequential";
    case EdgeKind::kWindow: return "window";
    case EdgeKind::kLoop: return "loop";
    case EdgeKind::kOdometry: return "odometry";
    case EdgeKind::kInjected: return "injected";
  }
  return "?";
}

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::kOk: return "ok";
    case Verdict::kResolved: return "resolved";
    case Verdict::kFlagged: return "flagged";
  }
  return "?";
}

bool MapGraph::pair_flagged(std::size_t k) const {
  if (k == 0 || k >= poses.size()) return false;
  return !poses[k].placed || !poses[k - 1].placed || poses[k].flagged || poses[k - 1].flagged;
}

std::size_t MapGraph::flagged_poses() const {
  return static_cast<std::size_t>(std::count_if(poses.begin(), poses.end(),
                                                [](const PoseStatus& p) { return p.flagged || !p.placed; }));
}

std::size_t MapGraph::placed_poses() const {
  return static_cast<std::size_t>(std::count_if(poses.begin(), poses.end(), [](const PoseStatus& p) { return p.placed; }));
}

std::size_t MapGraph::count(EdgeKind kind, bool in_graph_only) const {
  return static_cast<std::size_t>(std::count_if(edges.begin(), edges.end(), [&](const GraphEdge& e) {
    return e.kind == kind && (!in_graph_only || (e.in_graph && !e.rejected));
  }));
}

namespace {

constexpr double kDeg = M_PI / 180.0;
// The place descriptor's band of heights above the floor: above kerbs, thresholds and
// clutter on the floor, below the ceilings of ordinary rooms.
constexpr float kBandLowM = 0.4f;
constexpr float kBandHighM = 1.9f;

struct Prior {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  Matrix6d covariance = Matrix6d::Identity();
  std::string source;  // "odometry", "motion", "estimate"
  bool trusted = false;  // evidence of its own: odometry, or a verified previous step
};

Matrix6d motion_covariance(const MappingOptions& opt, double steps = 1.0) {
  Vector6d d;
  const double sm = opt.motion_sigma_m * std::sqrt(steps), sr = opt.motion_sigma_deg * kDeg * std::sqrt(steps);
  d << sm * sm, sm * sm, sm * sm, sr * sr, sr * sr, sr * sr;
  return d.asDiagonal();
}

bool same_basin(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B, const MappingOptions& opt) {
  const Eigen::Isometry3d D = A.inverse() * B;
  return D.translation().norm() < opt.alias_distance_m &&
         Eigen::AngleAxisd(D.linear()).angle() < opt.alias_angle_deg * kDeg;
}

double mahalanobis(const Eigen::Isometry3d& T, const Prior& p) {
  const Vector6d e = edge_error(Eigen::Isometry3d::Identity(), T, p.T);
  // The prior's covariance, plus what a registration itself may be off by (2 cm, 0.5 deg):
  // an odometry that is sure of its roll and pitch must not reject a hypothesis for a
  // tenth of a degree.
  Matrix6d C = 0.5 * (p.covariance + p.covariance.transpose());
  C.diagonal().head<3>().array() += 0.02 * 0.02;
  C.diagonal().tail<3>().array() += std::pow(0.5 * kDeg, 2);
  return std::sqrt(std::max(0.0, e.dot(C.ldlt().solve(e))));
}

// Relative odometry between two readings (ws/odometry.hpp) as a prior, with floors under
// what the odometry may claim to know exactly (a planar odometry's z, roll and pitch).
Prior odometry_prior(const OdometryPose& a, const OdometryPose& b) {
  const OdometryPose rel = odometry_between(a, b);
  Prior p;
  p.source = "odometry";
  p.trusted = true;
  p.T = rel.T_odom_base;
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(rel.covariance);
  Vector6d ev = es.eigenvalues();
  const double floor_t = 1e-3 * 1e-3, floor_r = std::pow(0.05 * kDeg, 2);
  for (int i = 0; i < 6; ++i) ev[i] = std::max(ev[i], std::min(floor_t, floor_r));
  p.covariance = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
  for (int i = 0; i < 3; ++i) p.covariance(i, i) += floor_t;
  for (int i = 3; i < 6; ++i) p.covariance(i, i) += floor_r;
  return p;
}

// The points of a cloud whose normal lies along d (its own frame): what pins a shift along
// d. At most `max` of them, evenly strided.
std::vector<std::size_t> points_along(const std::vector<Eigen::Vector3f>& normals, const Eigen::Vector3f& d,
                                      float min_cos, std::size_t max) {
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < normals.size(); ++i)
    if (std::abs(normals[i].dot(d)) >= min_cos) idx.push_back(i);
  if (idx.size() > max && max > 0) {
    std::vector<std::size_t> kept;
    kept.reserve(max);
    const double stride = static_cast<double>(idx.size()) / static_cast<double>(max);
    for (std::size_t k = 0; k < max; ++k) kept.push_back(idx[static_cast<std::size_t>(k * stride)]);
    idx.swap(kept);
  }
  return idx;
}

// Share of the chosen points of `a` with a point of b within gate under T_b_a.
double share_matched(const Cloud& a, const std::vector<std::size_t>& idx, const IcpTarget& b,
                     const Eigen::Isometry3d& T_b_a, double gate_m) {
  if (idx.empty()) return 0.0;
  const Eigen::Matrix3f R = T_b_a.linear().cast<float>();
  const Eigen::Vector3f t = T_b_a.translation().cast<float>();
  std::size_t hit = 0;
  for (std::size_t i : idx)
    if (b.nearest(R * a.xyz[i] + t, static_cast<float>(gate_m)) >= 0) ++hit;
  return static_cast<double>(hit) / static_cast<double>(idx.size());
}

// Along d only: point-to-plane Gauss-Newton steps of the chosen source points onto the
// target (neighbours within gate_m), a few rounds.
Eigen::Isometry3d refine_along(const Cloud& a, const std::vector<std::size_t>& idx, const IcpTarget& b,
                               Eigen::Isometry3d T, const Eigen::Vector3d& d, double gate_m) {
  for (int round = 0; round < 5; ++round) {
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    double hh = 0.0, hg = 0.0;
    std::size_t used = 0;
    for (std::size_t i : idx) {
      const Eigen::Vector3f q = R * a.xyz[i] + t;
      const int j = b.nearest(q, static_cast<float>(gate_m));
      if (j < 0) continue;
      const Eigen::Vector3d n = b.normal(j).cast<double>();
      if (n.squaredNorm() < 0.5) continue;
      const double nd = n.dot(d), res = n.dot((q - b.point(j)).cast<double>());
      hh += nd * nd;
      hg += nd * res;
      ++used;
    }
    if (used < 10 || hh <= 0.0) break;
    const double step = std::clamp(-hg / hh, -gate_m, gate_m);
    T.pretranslate(step * d);
    if (std::abs(step) < 1e-4) break;
  }
  return T;
}

// Step 1 for one pair: register, gather the hypotheses' evidence, give the verdict.
GraphEdge register_edge(PreparedCloud& src, PreparedCloud& tgt, const RangeImage& src_view,
                        const RangeImage& tgt_view, int from, int to, EdgeKind kind,
                        const std::optional<Prior>& prior, const MappingOptions& opt) {
  GraphEdge e;
  e.from = from;
  e.to = to;
  e.kind = kind;
  const RegistrationOptions& ro = opt.registration;
  RegistrationResult r = register_prepared(src, tgt, prior ? std::optional<Eigen::Isometry3d>(prior->T) : std::nullopt, ro);

  // 1a. Starts: the result, the planes' runners-up, the prior and, when the planes took the
  // prior without a search, a search from nothing (an alias is only seen by a search).
  std::vector<Eigen::Isometry3d> starts{r.T_target_source};
  for (const auto& a : r.alternatives) starts.push_back(a);
  if (prior) starts.push_back(prior->T);
  if (ro.method != RegistrationMethod::kIcp && (r.used_prior || r.alternatives.empty())) {
    PlaneMatchOptions mo = ro.match;
    const RegistrationResult free = register_planes(src.planes().patches, tgt.planes().patches, std::nullopt, mo);
    if (free.converged) starts.push_back(free.T_target_source);
    for (const auto& a : free.alternatives) starts.push_back(a);
  }

  // 1a'. Aliases that no plane hypothesis proposes (repeated pillars or shelves: every
  // triplet of planes gives the same solution): the points' score over a grid of horizontal
  // shifts around the result (and around the prior), coarse gate; its local maxima far from
  // the centre become starts.
  // Without a prior, no motion is the other centre (the planes from nothing can be far off).
  const Eigen::Isometry3d other = prior ? prior->T : Eigen::Isometry3d::Identity();
  if (!prior) starts.push_back(other);
  const bool other_elsewhere = !same_basin(other, r.T_target_source, opt);
  for (const Eigen::Isometry3d& centre : {r.T_target_source, other_elsewhere ? other : r.T_target_source}) {
    const int half = static_cast<int>(std::lround(opt.alias_search_m / opt.alias_search_step_m));
    const int side = 2 * half + 1;
    std::vector<double> grid(static_cast<std::size_t>(side * side), 0.0);
    for (int a = 0; a < side; ++a)
      for (int b = 0; b < side; ++b) {
        Eigen::Isometry3d T = centre;
        T.pretranslate(Eigen::Vector3d((a - half) * opt.alias_search_step_m, (b - half) * opt.alias_search_step_m, 0.0));
        grid[static_cast<std::size_t>(a * side + b)] =
            point_score(src.cloud(), tgt.fine(), T, 0.6 * opt.alias_search_step_m, opt.alias_search_samples);
      }
    const double peak = *std::max_element(grid.begin(), grid.end());
    std::vector<std::pair<double, Eigen::Isometry3d>> maxima;
    for (int a = 0; a < side; ++a)
      for (int b = 0; b < side; ++b) {
        const double v = grid[static_cast<std::size_t>(a * side + b)];
        if (v < opt.ambiguity_ratio * 0.8 * peak) continue;
        bool is_max = true;
        for (int da = -1; da <= 1 && is_max; ++da)
          for (int db = -1; db <= 1; ++db) {
            const int aa = a + da, bb = b + db;
            if ((da || db) && aa >= 0 && bb >= 0 && aa < side && bb < side && grid[static_cast<std::size_t>(aa * side + bb)] > v) {
              is_max = false;
              break;
            }
          }
        if (!is_max) continue;
        Eigen::Isometry3d T = centre;
        T.pretranslate(Eigen::Vector3d((a - half) * opt.alias_search_step_m, (b - half) * opt.alias_search_step_m, 0.0));
        maxima.emplace_back(v, T);
      }
    std::sort(maxima.begin(), maxima.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
    for (std::size_t m = 0; m < maxima.size() && m < 4; ++m) starts.push_back(maxima[m].second);
    if (!other_elsewhere) break;
  }

  // 1b. Each start refined (coarse then fine, briefly) into a basin, scored by the points.
  struct Basin {
    Eigen::Isometry3d T;
    double score;
    VisibilityCheck seen{};
    bool contradicted = false;
    bool implausible = false;   // the sweeps see little of each other under it (1b'')
    [[nodiscard]] bool excluded() const { return contradicted || implausible; }
  };
  std::vector<Basin> basins;
  // A weak direction's hypotheses are told apart by the points along it (1b''); all
  // points' share would reward no motion.
  std::vector<std::size_t> weak_src, weak_tgt;
  bool weak_scores = false;
  const auto score = [&](const Eigen::Isometry3d& T) {
    if (weak_scores)
      return 0.5 * (share_matched(src.cloud(), weak_src, tgt.fine(), T, opt.weak_gate_m) +
                    share_matched(tgt.cloud(), weak_tgt, src.fine(), T.inverse(), opt.weak_gate_m));
    return point_score(src.cloud(), tgt.fine(), T, opt.score_gate_m, opt.score_samples);
  };
  const auto seen = [&](const Eigen::Isometry3d& T) {
    return check_visibility_both(src.cloud(), src_view, tgt.cloud(), tgt_view, T, opt.score_samples);
  };
  basins.push_back({r.T_target_source, score(r.T_target_source)});
  IcpOptions coarse = ro.icp, quick = ro.icp;
  coarse.max_iterations = 10;
  coarse.max_source_points = 1500;
  coarse.source_voxel_m = std::max(ro.icp.source_voxel_m, ro.coarse_cell_m / 5.0);
  coarse.min_correspondence_m = std::max(ro.icp.cell_m, ro.icp.min_correspondence_m);
  quick.max_iterations = 12;
  quick.max_source_points = 2500;

  // The fine stage's plane terms at a start (RegistrationOptions::plane_terms): the chosen
  // basin is refined with the planes that match under it, as the registration's own result
  // was with the planes' matches. The basins are found and scored by the points alone: with
  // the terms in their refinement too (and in register_prepared when the planes find no
  // motion), the periodic hall's pair 1->2 went to its alias (2026-12-24, docs/registration.md).
  const bool with_planes = ro.plane_terms && ro.method != RegistrationMethod::kIcp;
  const auto fine_icp = [&](const Eigen::Isometry3d& T0, const IcpOptions& io) {
    if (!with_planes) return refine_icp(src.cloud(), tgt.fine(), T0, io);
    const IcpPlaneTerms terms = plane_terms_at(src.planes().patches, tgt.planes().patches, T0, ro.match);
    return refine_icp(src.cloud(), tgt.fine(), T0, io, &terms);
  };
  const auto add_basins = [&](const std::vector<Eigen::Isometry3d>& from, std::size_t first, bool use_coarse) {
    for (std::size_t i = first; i < from.size(); ++i) {
      bool known = false;
      for (const auto& b : basins) known = known || same_basin(from[i], b.T, opt);
      if (known) continue;
      Eigen::Isometry3d T = from[i];
      if (use_coarse) {
        const RegistrationResult c = refine_icp(src.cloud(), tgt.coarse(), T, coarse);
        if (c.icp_inliers >= 12) T = c.T_target_source;
      }
      const RegistrationResult f = refine_icp(src.cloud(), tgt.fine(), T, quick);
      if (f.icp_inliers >= 12) T = f.T_target_source;
      bool merged = false;
      for (const auto& b : basins) merged = merged || same_basin(T, b.T, opt);
      if (!merged) basins.push_back({T, score(T)});
    }
  };
  add_basins(starts, 1, true);
  // The prior refined without the coarse stage as well: along a corridor the coarse stage
  // slides it away from where the motion says the sweep is.
  if (prior) add_basins({prior->T}, 0, false);

  // 1b'. Free space: a basin that puts either sweep's points where the other saw through
  // them is contradicted (beyond the least contradicted basin's share, which carries the
  // sweeps' own noise and edges).
  double least = 1.0;  // the least contradicted basin's share
  const auto judge_free_space = [&] {
    least = 1.0;
    for (auto& b : basins) {
      if (b.seen.sampled == 0) b.seen = seen(b.T);
      least = std::min(least, b.seen.violation_fraction());
    }
    e.evidence.contradicted = 0;
    for (auto& b : basins) {
      b.contradicted = b.seen.violations >= opt.contradiction_min_points &&
                       b.seen.violation_fraction() > least + opt.contradiction_margin;
      e.evidence.contradicted += b.contradicted;
    }
  };
  judge_free_space();
  const auto ruled_out = [&](const Basin& b) {
    return b.contradicted &&
           b.seen.violations >= static_cast<std::size_t>(opt.alias_ruled_out_factor * opt.contradiction_min_points) &&
           b.seen.violation_fraction() > least + opt.alias_ruled_out_factor * opt.contradiction_margin;
  };

  // 1b''. A weakly constrained direction at the best uncontradicted basin (a corridor: the
  // translation information's weakest eigenvalue below weak_ratio of the strongest): the
  // shifts along it probed by the points whose normals lie along it, both ways; the probe's
  // peaks become basins (fine refinement only: the coarse stage slides along a corridor),
  // and every basin is scored by those points.
  {
    // Where to look from: the best uncontradicted basin when it is a real match (scores at
    // least `ambiguity_ratio` of the best of all); else the prior; else the best of all.
    std::size_t top = 0, top_any = 0;
    for (std::size_t i = 1; i < basins.size(); ++i) {
      if (!basins[i].contradicted && (basins[top].contradicted || basins[i].score > basins[top].score)) top = i;
      if (basins[i].score > basins[top_any].score) top_any = i;
    }
    const bool top_real = !basins[top].contradicted && basins[top].score >= opt.ambiguity_ratio * basins[top_any].score;
    // With a prior, a basin far from it (beyond the odometry gate) is no place to look from.
    const bool top_near_prior = !prior || mahalanobis(basins[top].T, *prior) <= opt.prior_gate_sigmas;
    const Eigen::Isometry3d T0 = top_real && top_near_prior ? basins[top].T : prior ? prior->T : basins[top_any].T;
    const Matrix6d H0 = alignment_information(src.cloud(), tgt.fine(), T0, ro.inlier_distance_m,
                                              opt.point_sigma_floor_m, opt.information_points);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> et(0.5 * (H0.block<3, 3>(0, 0) + H0.block<3, 3>(0, 0).transpose()));
    const Eigen::Vector3d lam = et.eigenvalues();
    if (lam[2] > 0 && lam[0] < opt.weak_ratio * lam[2]) {
      const Eigen::Vector3d d = et.eigenvectors().col(0).normalized();
      e.evidence.weak = true;
      e.evidence.weak_direction = d;
      const Eigen::Vector3f d_src = (T0.linear().transpose() * d).cast<float>();
      weak_src = points_along(src.normals(), d_src, static_cast<float>(opt.weak_min_cos), opt.weak_samples);
      weak_tgt = points_along(tgt.normals(), d.cast<float>(), static_cast<float>(opt.weak_min_cos), opt.weak_samples);
      e.evidence.weak_points = std::min(weak_src.size(), weak_tgt.size());
      if (e.evidence.weak_points >= opt.weak_min_points) {
        weak_scores = true;
        // Centred on that basin and on the prior (the coarse stage may have slid it away).
        std::vector<Eigen::Isometry3d> centres{T0}, peaks;
        if (prior && !same_basin(prior->T, T0, opt)) {
          centres.push_back(prior->T);
          peaks.push_back(prior->T);
        }
        const int half = static_cast<int>(std::lround(opt.alias_search_m / opt.weak_step_m));
        for (const Eigen::Isometry3d& centre : centres) {
          std::vector<double> f(static_cast<std::size_t>(2 * half + 1), 0.0);
          for (int a = -half; a <= half; ++a) {
            Eigen::Isometry3d T = centre;
            T.pretranslate(a * opt.weak_step_m * d);
            f[static_cast<std::size_t>(a + half)] = score(T);
          }
          const double peak = *std::max_element(f.begin(), f.end());
          std::vector<std::pair<double, int>> maxima;
          for (int a = 0; a < static_cast<int>(f.size()); ++a) {
            const double v = f[static_cast<std::size_t>(a)];
            const double left = a > 0 ? f[static_cast<std::size_t>(a - 1)] : -1.0;
            const double right = a + 1 < static_cast<int>(f.size()) ? f[static_cast<std::size_t>(a + 1)] : -1.0;
            if (v >= 0.5 * peak && v > 0.0 && v > left && v >= right) maxima.emplace_back(v, a - half);
          }
          std::sort(maxima.begin(), maxima.end(), [](const auto& x, const auto& y) { return x.first > y.first; });
          for (std::size_t m = 0; m < maxima.size() && m < 4; ++m) {
            Eigen::Isometry3d T = centre;
            T.pretranslate(maxima[m].second * opt.weak_step_m * d);
            peaks.push_back(T);
          }
        }
        for (auto& b : basins) b.score = score(b.T);
        quick.freeze_ratio = opt.weak_ratio;  // the peaks refined across the direction only
        add_basins(peaks, 0, false);
        judge_free_space();
        // The points along the direction choose only among hypotheses under which the two
        // sweeps see much of each other: one that matches a handful of them and leaves the
        // rest out of each other's view (a sweep shifted sideways out of the corridor) is
        // not a candidate.
        std::size_t most_seen = 0;
        for (const auto& b : basins) most_seen = std::max(most_seen, b.seen.tested);
        for (auto& b : basins)
          b.implausible = static_cast<double>(b.seen.tested) < opt.min_covisible_share * static_cast<double>(most_seen);
      }
    }
  }
  e.evidence.hypotheses = basins.size();

  // 1c. The points' choice; the full refinement from it when it is not the registration's.
  const auto refine_from = [&](const Eigen::Isometry3d& T0) {
    IcpOptions io = ro.icp;
    // Along a weak direction the coarse stage slides: the fine one alone, across the
    // direction, then along it by the points that see it.
    if (weak_scores) io.freeze_ratio = opt.weak_ratio;
    const RegistrationResult c = weak_scores ? RegistrationResult{} : refine_icp(src.cloud(), tgt.coarse(), T0, coarse);
    const Eigen::Isometry3d T1 = c.icp_inliers >= 12 ? c.T_target_source : T0;
    RegistrationResult f = fine_icp(T1, io);
    if (weak_scores) f.T_target_source = refine_along(src.cloud(), weak_src, tgt.fine(), f.T_target_source,
                                                      e.evidence.weak_direction, opt.weak_gate_m);
    RegistrationResult out = r;
    out.T_target_source = f.T_target_source;
    out.iterations = c.iterations + f.iterations;
    out.icp_source_points = f.icp_source_points;
    out.icp_inliers = f.icp_inliers;
    out.icp_rmse_m = f.icp_rmse_m;
    out.converged = f.converged;
    out.verified_by_points = true;
    out.message += "; the points chose another hypothesis";
    return out;
  };
  std::size_t best = basins.size();
  for (std::size_t i = 0; i < basins.size(); ++i)
    if (!basins[i].excluded() && (best == basins.size() || basins[i].score > basins[best].score + 1e-9)) best = i;
  if (best == basins.size()) best = 0;  // every basin excluded: the registration's own
  const double best_score = basins[best].score;

  // 1d. The choice. Without a prior: the points' best. With odometry: the best of the
  // basins the odometry allows (within `prior_gate_sigmas`); none allowed is a conflict.
  // With the previous step or the estimate: among the basins that score nearly as well as
  // the best, the one nearest the prior. (Point scores favour the alias that puts both
  // sweeps at the same place in a repeated structure, where the views, shadows included,
  // coincide; only a prior can tell that alias from the truth.)
  std::size_t chosen = best;
  std::vector<double> d(basins.size(), std::numeric_limits<double>::infinity());
  if (prior) {
    for (std::size_t i = 0; i < basins.size(); ++i) d[i] = mahalanobis(basins[i].T, *prior);
    e.evidence.ranked_by = prior->source;
    if (prior->source == "odometry") {
      std::size_t allowed = basins.size();
      for (std::size_t i = 0; i < basins.size(); ++i)
        if (!basins[i].excluded() && d[i] <= opt.prior_gate_sigmas &&
            (allowed == basins.size() || basins[i].score > basins[allowed].score))
          allowed = i;
      if (allowed < basins.size()) chosen = allowed;
      else e.flags.push_back("disagrees_with_odometry");
    } else {
      for (std::size_t i = 0; i < basins.size(); ++i)
        if (!basins[i].excluded() && basins[i].score >= opt.ambiguity_ratio * best_score && d[i] < d[chosen])
          chosen = i;
    }
  }
  if (chosen != 0) {
    const Basin before = basins[chosen];
    r = refine_from(before.T);
    Basin after{r.T_target_source, score(r.T_target_source), seen(r.T_target_source), false};
    // The full refinement must not leave the basin the evidence chose (it can slide along a
    // weak direction into a contradicted one): then the basin's own pose stands.
    if (!same_basin(after.T, before.T, opt) || after.score < before.score - 0.05 ||
        after.seen.violation_fraction() > before.seen.violation_fraction() + opt.contradiction_margin) {
      r.T_target_source = before.T;
      r.message += "; the refinement left the chosen basin, its start is kept";
      after = before;
    }
    basins[chosen] = after;
  }
  // Free space can rule out every hypothesis that the points support: what is left is no
  // evidence for the one chosen.
  double top_score = 0.0;
  for (const auto& b : basins)
    if (!b.implausible) top_score = std::max(top_score, b.score);
  const bool no_consistent = basins[chosen].score < opt.ambiguity_ratio * top_score;
  if (no_consistent) e.flags.push_back("no_consistent_hypothesis");
  e.evidence.score = basins[chosen].score;
  e.evidence.violations = basins[chosen].seen.violation_fraction();
  e.evidence.visibility_tested = basins[chosen].seen.tested;
  std::size_t alias = basins.size();
  for (std::size_t i = 0; i < basins.size(); ++i) {
    // A weakly contradicted basin still counts as an alias: free space chooses between
    // hypotheses, but a pair whose alternatives a handful of points rule out stays
    // ambiguous (a periodic hall's other periods, ruled out at its ends).
    if (i == chosen || same_basin(basins[i].T, basins[chosen].T, opt) || ruled_out(basins[i]) ||
        basins[i].implausible)
      continue;
    if (alias == basins.size() || basins[i].score > basins[alias].score) alias = i;
  }
  bool resolved = false;
  if (alias < basins.size()) {
    e.evidence.alias_score = basins[alias].score;
    e.evidence.T_alias = basins[alias].T;
    e.evidence.ambiguity = e.evidence.score > 0 ? basins[alias].score / e.evidence.score : 1.0;
    if (prior) {
      e.evidence.prior_sigmas = mahalanobis(basins[chosen].T, *prior);
      e.evidence.alias_prior_sigmas = mahalanobis(basins[alias].T, *prior);
      // A prior resolves only when it is evidence of its own: odometry, or the previous
      // step when that step was verified. The estimate is made of the chain it would judge.
      // The chosen basin must lie within the gate that lets odometry choose: the distance is
      // over 6 degrees of freedom, where a right prior lies beyond 3 in 17 % of pairs
      // (chi-square, P(> 9) = 0.17) and beyond 4 in 1.4 %; the alias must lie
      // `resolve_sigmas` further.
      resolved = prior->trusted && e.evidence.prior_sigmas <= opt.prior_gate_sigmas &&
                 e.evidence.alias_prior_sigmas >= e.evidence.prior_sigmas + opt.resolve_sigmas;
    }
  } else if (prior) {
    e.evidence.prior_sigmas = mahalanobis(basins[chosen].T, *prior);
  }
  if (!ro.measure) measure_alignment(src.cloud(), tgt.exact(), r.T_target_source, ro.inlier_distance_m, r);
  else if (chosen != 0) measure_alignment(src.cloud(), tgt.exact(), r.T_target_source, ro.inlier_distance_m, r);
  e.evidence.overlap = r.overlap;
  e.evidence.inlier_rmse_m = r.inlier_rmse_m;

  // 1e. Information: the alignment's, the motion prior's where the geometry is silent, a
  // floor for what the alignment cannot know (correlated residuals, the sweeps themselves).
  const double sigma_pt = std::max(opt.point_sigma_floor_m, r.inlier_rmse_m);
  // Point normals carry noise that looks like information across a featureless corridor
  // (a few hundredths of a radian over thousands of points); a point on a planar patch
  // takes the patch's normal (fitted over all its points) instead.
  std::vector<Eigen::Vector3f> patch_normals;
  if (ro.method != RegistrationMethod::kIcp) {
    const PlaneExtraction& pe = src.planes();
    patch_normals.assign(src.cloud().size(), Eigen::Vector3f::Zero());
    for (std::size_t i = 0; i < pe.label.size() && i < patch_normals.size(); ++i)
      if (pe.label[i] >= 0) patch_normals[i] = pe.patches[static_cast<std::size_t>(pe.label[i])].normal.cast<float>();
  }
  const Matrix6d H = alignment_information(src.cloud(), tgt.fine(), r.T_target_source, ro.inlier_distance_m,
                                           sigma_pt, opt.information_points, &e.evidence.information_points,
                                           patch_normals.empty() ? nullptr : &patch_normals);
  // Directions whose information is below `information_floor_ratio` of the strongest (with
  // rotations scaled by the points' spread) are noise: dropped, so the prior fills them.
  // A weak direction that no point of either sweep sees is unobservable: its information
  // is noise, and the prior (when there is one) says where the sweep is along it.
  const bool unobservable = e.evidence.weak && e.evidence.weak_points < opt.weak_min_points;
  Vector6d weak_dir = Vector6d::Zero();  // the unobservable direction, and the projection off it
  weak_dir.head<3>() = e.evidence.weak_direction;
  const Matrix6d off_weak = Matrix6d::Identity() - weak_dir * weak_dir.transpose();
  Matrix6d H_obs = H;
  if (unobservable) {
    H_obs = off_weak * H * off_weak;
    if (prior) {
      const Eigen::Vector3d gap = prior->T.translation() - r.T_target_source.translation();
      r.T_target_source.pretranslate(e.evidence.weak_direction * e.evidence.weak_direction.dot(gap));
      r.message += "; the unobservable direction from the prior";
    }
  }
  Matrix6d H_kept = H_obs;
  {
    double spread2 = 0.0;
    std::size_t cnt = 0;
    for (std::size_t i = 0; i < src.cloud().size(); i += 97, ++cnt) spread2 += src.cloud().xyz[i].cast<double>().squaredNorm();
    const double L = cnt ? std::max(1.0, std::sqrt(spread2 / static_cast<double>(cnt))) : 1.0;
    Vector6d sc;
    sc << 1, 1, 1, 1 / L, 1 / L, 1 / L;
    const Matrix6d Hs = sc.asDiagonal() * H_obs * sc.asDiagonal();
    Eigen::SelfAdjointEigenSolver<Matrix6d> es(0.5 * (Hs + Hs.transpose()));
    Vector6d ev = es.eigenvalues();
    const double top = ev.maxCoeff();
    for (int i = 0; i < 6; ++i) ev[i] = ev[i] < opt.information_floor_ratio * top ? 0.0 : ev[i];
    const Matrix6d Hk = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
    const Vector6d inv = sc.cwiseInverse();
    H_kept = inv.asDiagonal() * Hk * inv.asDiagonal();
  }
  const Matrix6d prior_cov = (prior && prior->source == "odometry") ? prior->covariance : motion_covariance(opt);
  const Matrix6d C_geom = (H_kept + prior_cov.inverse()).inverse();
  Matrix6d floor = Matrix6d::Zero();
  floor.diagonal().head<3>().setConstant(opt.edge_sigma_floor_m * opt.edge_sigma_floor_m);
  floor.diagonal().tail<3>().setConstant(std::pow(opt.edge_sigma_floor_deg * kDeg, 2));
  const Matrix6d C = C_geom + floor;
  e.information = C.inverse();
  e.information = 0.5 * (e.information + e.information.transpose());
  if (unobservable && opt.smooth_motion && !(prior && prior->source == "odometry")) {
    // Along the unobservable direction the edge says nothing (the prior's guess is the
    // graph's smooth-motion term), bar a 10 m deviation that keeps the graph regular.
    e.information = off_weak * e.information * off_weak + weak_dir * weak_dir.transpose() / (10.0 * 10.0);
  }
  {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> et(C.block<3, 3>(0, 0)), er(C.block<3, 3>(3, 3));
    Eigen::SelfAdjointEigenSolver<Matrix6d> ea(C);
    e.evidence.sigma = ea.eigenvalues().reverse().cwiseMax(0.0).cwiseSqrt();
    e.evidence.weakest_direction = ea.eigenvectors().col(5);
    const double worst_t = std::sqrt(std::max(0.0, et.eigenvalues()[2]));
    const double worst_r = std::sqrt(std::max(0.0, er.eigenvalues()[2]));
    if (worst_t > opt.degenerate_sigma_m || worst_r > opt.degenerate_sigma_deg * kDeg) e.flags.push_back("degenerate");
  }

  if (unobservable && std::find(e.flags.begin(), e.flags.end(), "degenerate") == e.flags.end())
    e.flags.push_back("degenerate");

  // 1f. The verdict.
  const bool ambiguous = e.evidence.ambiguity >= opt.ambiguity_ratio;
  if (ambiguous) e.flags.push_back("ambiguous");
  if (r.overlap < opt.min_overlap) e.flags.push_back("low_overlap");
  if (basins[chosen].seen.violations >= opt.contradiction_min_points &&
      e.evidence.violations > opt.max_violation_fraction)
    e.flags.push_back("sees_through");
  if (!r.converged) e.flags.push_back("not_converged");
  e.T_from_to = r.T_target_source;
  // No hypothesis that free space allows is supported by the points: the prior (when there
  // is one) is a better guess than a registration that free space contradicts, with the
  // prior's own uncertainty.
  if (no_consistent && prior) {
    e.T_from_to = prior->T;
    const Matrix6d Cp = prior->covariance + floor;
    e.information = Cp.inverse();
    e.information = 0.5 * (e.information + e.information.transpose());
    r.message += "; no consistent hypothesis: the prior (" + prior->source + ") stands";
  }
  e.registration = std::move(r);
  const bool only_ambiguous = e.flags.size() == 1 && ambiguous;
  if (e.flags.empty()) e.verdict = Verdict::kOk;
  else if (only_ambiguous && resolved) e.verdict = Verdict::kResolved;
  else e.verdict = Verdict::kFlagged;
  return e;
}

bool usable(const GraphEdge& e, const MappingOptions& opt) {
  return e.registration.converged && e.evidence.overlap >= opt.min_overlap_to_use;
}

bool good(const GraphEdge& e) { return e.verdict != Verdict::kFlagged; }

double path_length(const std::vector<Eigen::Isometry3d>& T, int a, int b) {
  double s = 0.0;
  for (int k = std::min(a, b) + 1; k <= std::max(a, b); ++k)
    s += (T[static_cast<std::size_t>(k)].translation() - T[static_cast<std::size_t>(k - 1)].translation()).norm();
  return s;
}

}  // namespace

PlaceDescriptor place_descriptor(const Cloud& cloud, int rings, int sectors, double max_range_m) {
  PlaceDescriptor d;
  d.rings = rings;
  d.sectors = sectors;
  d.max_range_m = max_range_m;
  d.cells.assign(static_cast<std::size_t>(rings * sectors), 0.0f);
  d.ring_key.assign(static_cast<std::size_t>(rings), 0.0f);
  if (cloud.empty()) return d;
  // Heights above the lowest points (the floor under the robot): a low percentile, so a
  // stray point below the floor does not lift everything. Indoors the highest point of a
  // cell is mostly the ceiling, the same everywhere; what tells places apart is the vertical
  // structure between floor and ceiling (walls, pillars, furniture): the cells count the
  // points in a band of heights above the floor, saturating at 8.
  std::vector<float> z;
  z.reserve(cloud.size() / 16 + 1);
  for (std::size_t i = 0; i < cloud.size(); i += 16) z.push_back(cloud.xyz[i].z());
  std::nth_element(z.begin(), z.begin() + static_cast<std::ptrdiff_t>(z.size() / 50), z.end());
  const float z0 = z[z.size() / 50];
  for (const auto& p : cloud.xyz) {
    const double r = std::hypot(p.x(), p.y());
    if (r >= max_range_m || r < 0.3) continue;
    const float h = p.z() - z0;
    if (h < kBandLowM || h > kBandHighM) continue;
    const int ring = std::min(rings - 1, static_cast<int>(r / max_range_m * rings));
    double a = std::atan2(p.y(), p.x()) + M_PI;
    int sector = static_cast<int>(a / (2.0 * M_PI) * sectors);
    sector = std::clamp(sector, 0, sectors - 1);
    float& c = d.cells[static_cast<std::size_t>(ring * sectors + sector)];
    c = std::min(1.0f, c + 0.125f);
  }
  for (int i = 0; i < rings; ++i) {
    int filled = 0;
    for (int j = 0; j < sectors; ++j) filled += d.cells[static_cast<std::size_t>(i * sectors + j)] > 0.0f;
    d.ring_key[static_cast<std::size_t>(i)] = static_cast<float>(filled) / static_cast<float>(sectors);
  }
  return d;
}

double place_distance(const PlaceDescriptor& a, const PlaceDescriptor& b, double* yaw_rad) {
  if (a.rings != b.rings || a.sectors != b.sectors) return 1.0;
  const int R = a.rings, S = a.sectors;
  double best = 1.0;
  int best_shift = 0;
  for (int s = 0; s < S; ++s) {
    double sum = 0.0;
    int n = 0;
    for (int j = 0; j < S; ++j) {
      const int jb = (j + s) % S;
      double dot = 0, na = 0, nb = 0;
      for (int i = 0; i < R; ++i) {
        const double x = a.cells[static_cast<std::size_t>(i * S + j)], y = b.cells[static_cast<std::size_t>(i * S + jb)];
        dot += x * y;
        na += x * x;
        nb += y * y;
      }
      if (na == 0.0 && nb == 0.0) continue;
      ++n;
      sum += (na == 0.0 || nb == 0.0) ? 1.0 : 1.0 - dot / std::sqrt(na * nb);
    }
    const double dist = n > 0 ? sum / n : 1.0;
    if (dist < best) {
      best = dist;
      best_shift = s;
    }
  }
  // b's sector j + s holds what a's sector j holds: b's frame is turned by -s sectors.
  if (yaw_rad) {
    const int shift = best_shift > S / 2 ? best_shift - S : best_shift;  // the short way round
    *yaw_rad = -2.0 * M_PI * shift / S;
  }
  return best;
}

bool window_sees_sequential_choice(double score_under_choice, const VisibilityCheck& under_choice,
                                   double window_violations, const MappingOptions& opt) {
  if (score_under_choice >= opt.min_overlap_to_use) return true;
  return under_choice.violations >= opt.contradiction_min_points &&
         under_choice.violation_fraction() > window_violations + opt.contradiction_margin;
}

MapGraph build_map_graph(const std::vector<Cloud>& clouds,
                         const std::vector<std::optional<OdometryPose>>& odometry,
                         const MappingOptions& opt, MappingProgress progress, void* user) {
  MapGraph g;
  const std::size_t n = clouds.size();
  g.T_map_base.assign(n, Eigen::Isometry3d::Identity());
  g.poses.assign(n, PoseStatus{});
  if (n == 0) {
    g.problems.push_back("no sweeps");
    return g;
  }
  const auto odo = [&](std::size_t k) -> const std::optional<OdometryPose>& {
    static const std::optional<OdometryPose> none;
    return k < odometry.size() ? odometry[k] : none;
  };
  g.odometry = std::any_of(odometry.begin(), odometry.end(), [](const auto& o) { return o.has_value(); });
  std::vector<PreparedCloud> prepared;
  prepared.reserve(n);
  // The planes know where the laser is (their scan-plane test, PlaneOptions::viewpoint).
  RegistrationOptions prepared_options = opt.registration;
  prepared_options.planes.viewpoint = opt.viewpoint;
  for (const auto& c : clouds) prepared.emplace_back(c, prepared_options);
  if (progress) progress(user, "register", 0, n);  // the range images are this stage's too
  std::vector<RangeImage> views;
  views.reserve(n);
  for (const auto& c : clouds) views.emplace_back(c, opt.viewpoint, opt.visibility);

  // 1-2. Sequential and window edges; the chained estimate.
  std::vector<Eigen::Isometry3d>& T = g.T_map_base;
  std::vector<bool> placed(n, false);
  std::vector<bool> verified(n, false);  // placed by a good edge (its step can be a trusted prior)
  placed[0] = true;
  const std::size_t total_steps = n;
  for (std::size_t k = 1; k < n; ++k) {
    if (progress) progress(user, "register", k, total_steps);
    const int ki = static_cast<int>(k);
    std::optional<Prior> prior;
    if (odo(k - 1) && odo(k)) {
      prior = odometry_prior(*odo(k - 1), *odo(k));
    } else if (k >= 2 && placed[k - 1] && placed[k - 2]) {
      prior = Prior{T[k - 2].inverse() * T[k - 1], motion_covariance(opt), "motion", verified[k - 1]};
    }
    GraphEdge seq = placed[k - 1] ? register_edge(prepared[k], prepared[k - 1], views[k], views[k - 1], ki - 1, ki, EdgeKind::kSequential, prior, opt)
                                  : GraphEdge{};
    const bool have_seq = placed[k - 1];
    std::optional<Eigen::Isometry3d> T_k;
    if (have_seq && usable(seq, opt)) T_k = T[k - 1] * seq.T_from_to;
    else if (prior && placed[k - 1]) T_k = T[k - 1] * prior->T;

    // Window edges, from the estimate so far.
    std::vector<GraphEdge> window;
    for (int j = ki - 2; j >= std::max(0, ki - opt.window); --j) {
      const auto ju = static_cast<std::size_t>(j);
      if (!placed[ju]) continue;
      std::optional<Prior> wp;
      if (T_k) wp = Prior{T[ju].inverse() * *T_k, motion_covariance(opt, static_cast<double>(k - ju)), "estimate"};
      window.push_back(register_edge(prepared[k], prepared[ju], views[k], views[ju], j, ki, EdgeKind::kWindow, wp, opt));
    }
    // Which edge places sweep k: a good sequential edge; else a good window edge (and the
    // sequential one is registered again from what it says); else a usable flagged one;
    // else the odometry; else the sweep is not placed.
    // A window edge that would overrule a flagged sequential edge must be able to see the
    // sequential edge's own choice: under it the window pair scores at least the usable
    // overlap, or free space contradicts it. Otherwise the window pair does not overlap at
    // the sequential choice (a corner between them), its result is an alias that nothing
    // competes with, and it is flagged "unconfirmed" instead.
    const auto blind_to_sequential = [&](const GraphEdge& w) {
      if (!have_seq || good(seq) || !usable(seq, opt)) return false;
      const auto ju = static_cast<std::size_t>(w.from);
      const Eigen::Isometry3d implied = T[k - 1].inverse() * (T[ju] * w.T_from_to);
      if (same_basin(seq.T_from_to, implied, opt)) return false;
      const Eigen::Isometry3d T_seq = T[ju].inverse() * T[k - 1] * seq.T_from_to;
      const double score = point_score(prepared[k].cloud(), prepared[ju].fine(), T_seq, opt.score_gate_m, opt.score_samples);
      if (score >= opt.min_overlap_to_use) return false;  // seen: the free-space test is not needed
      const VisibilityCheck c = check_visibility_both(prepared[k].cloud(), views[k], prepared[ju].cloud(), views[ju],
                                                      T_seq, opt.score_samples);
      return !window_sees_sequential_choice(score, c, w.evidence.violations, opt);
    };
    const GraphEdge* good_window = nullptr;
    for (auto& w : window)
      if (good(w) && usable(w, opt)) {
        if (blind_to_sequential(w)) {
          w.verdict = Verdict::kFlagged;
          w.flags.push_back("unconfirmed");
          continue;
        }
        good_window = &w;
        break;
      }
    if (have_seq && !good(seq) && good_window) {
      const Eigen::Isometry3d T_w = T[static_cast<std::size_t>(good_window->from)] * good_window->T_from_to;
      const Eigen::Isometry3d implied = T[k - 1].inverse() * T_w;
      if (usable(seq, opt) && same_basin(seq.T_from_to, implied, opt)) {
        if (seq.flags.size() == 1 && seq.flags[0] == "ambiguous") {
          seq.verdict = Verdict::kResolved;
          seq.evidence.ranked_by = "window";
        }
      } else {
        GraphEdge again = register_edge(prepared[k], prepared[k - 1], views[k], views[k - 1], ki - 1, ki, EdgeKind::kSequential,
                                        Prior{implied, motion_covariance(opt), "estimate"}, opt);
        if (usable(again, opt) && same_basin(again.T_from_to, implied, opt)) {
          if (again.flags.size() == 1 && again.flags[0] == "ambiguous") {
            again.verdict = Verdict::kResolved;
            again.evidence.ranked_by = "window";
          }
          seq = std::move(again);
        }
      }
      T_k = T_w;
      if (good(seq) && usable(seq, opt)) T_k = T[k - 1] * seq.T_from_to;
    }
    if (have_seq && usable(seq, opt) && good(seq)) T_k = T[k - 1] * seq.T_from_to;
    else if (good_window) T_k = T[static_cast<std::size_t>(good_window->from)] * good_window->T_from_to;
    else if (have_seq && usable(seq, opt)) T_k = T[k - 1] * seq.T_from_to;
    else {
      const GraphEdge* any = nullptr;
      for (const auto& w : window)
        if (usable(w, opt)) {
          any = &w;
          break;
        }
      if (any) T_k = T[static_cast<std::size_t>(any->from)] * any->T_from_to;
      else if (odo(k) && odo(k - 1) && placed[k - 1]) T_k = T[k - 1] * odometry_prior(*odo(k - 1), *odo(k)).T;
      else T_k.reset();
    }
    verified[k] = (have_seq && usable(seq, opt) && good(seq)) || good_window != nullptr;
    if (T_k) {
      T[k] = *T_k;
      placed[k] = true;
    } else {
      T[k] = T[k - 1];
    }
    if (have_seq) g.edges.push_back(std::move(seq));
    for (auto& w : window) g.edges.push_back(std::move(w));
    if (odo(k - 1) && odo(k)) {
      GraphEdge oe;
      oe.from = ki - 1;
      oe.to = ki;
      oe.kind = EdgeKind::kOdometry;
      const Prior p = odometry_prior(*odo(k - 1), *odo(k));
      oe.T_from_to = p.T;
      oe.information = p.covariance.inverse();
      oe.information = 0.5 * (oe.information + oe.information.transpose());
      g.edges.push_back(std::move(oe));
    }
  }
  g.T_map_chain = T;

  // 3. Loop closures: descriptor matches and sweeps near in the estimate, outside the window.
  if (opt.loop_closure && n > static_cast<std::size_t>(opt.window) + 1) {
    if (progress) progress(user, "loops", 0, n);
    std::vector<PlaceDescriptor> desc;
    desc.reserve(n);
    for (const auto& c : clouds) desc.push_back(place_descriptor(c));
    for (std::size_t k = static_cast<std::size_t>(opt.window) + 1; k < n; ++k) {
      if (progress) progress(user, "loops", k, n);
      if (!placed[k]) continue;
      struct Cand {
        std::size_t i;
        double desc;
        double dist;
      };
      std::vector<Cand> cands;
      for (std::size_t i = 0; i + static_cast<std::size_t>(opt.window) < k; ++i) {
        if (!placed[i]) continue;
        const double dd = place_distance(desc[i], desc[k]);
        const double dist = (T[i].translation() - T[k].translation()).norm();
        cands.push_back({i, dd, dist});
      }
      std::vector<std::size_t> pick;
      std::vector<std::size_t> order(cands.size());
      std::iota(order.begin(), order.end(), 0);
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cands[a].desc < cands[b].desc; });
      for (std::size_t o = 0; o < order.size() && static_cast<int>(pick.size()) < (opt.loop_candidates + 1) / 2; ++o)
        if (cands[order[o]].desc <= opt.loop_descriptor_max) pick.push_back(order[o]);
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cands[a].dist < cands[b].dist; });
      for (std::size_t o = 0; o < order.size() && static_cast<int>(pick.size()) < opt.loop_candidates; ++o) {
        if (cands[order[o]].dist > opt.loop_search_radius_m) break;
        if (std::find(pick.begin(), pick.end(), order[o]) == pick.end()) pick.push_back(order[o]);
      }
      if (pick.size() > static_cast<std::size_t>(opt.loop_candidates)) pick.resize(static_cast<std::size_t>(opt.loop_candidates));
      for (std::size_t p : pick) {
        const std::size_t i = cands[p].i;
        // A closure next to one already accepted (the previous sweep to a neighbour of i)
        // adds little: the window carries it.
        bool redundant = false;
        for (const auto& lc0 : g.loop_candidates)
          redundant = redundant || (lc0.verified && lc0.to == static_cast<int>(k) - 1 &&
                                    std::abs(lc0.from - static_cast<int>(i)) <= 1);
        if (redundant) continue;
        LoopCandidate lc;
        lc.from = static_cast<int>(i);
        lc.to = static_cast<int>(k);
        lc.descriptor_distance = cands[p].desc;
        lc.estimate_distance_m = cands[p].dist;
        const double path = path_length(T, static_cast<int>(i), static_cast<int>(k));
        Prior lp{T[i].inverse() * T[k], motion_covariance(opt, static_cast<double>(k - i)), "estimate"};
        GraphEdge e = register_edge(prepared[k], prepared[i], views[k], views[i], static_cast<int>(i), static_cast<int>(k), EdgeKind::kLoop, lp, opt);
        const Vector6d err = edge_error(T[i], T[k], e.T_from_to);
        const double gate_m = opt.loop_gate_m + opt.loop_gate_fraction * path;
        const auto within_gate = [&](const Eigen::Isometry3d& Z) {
          const Vector6d ez = edge_error(T[i], T[k], Z);
          return ez.head<3>().norm() <= gate_m && ez.tail<3>().norm() <= opt.loop_gate_deg * kDeg;
        };
        // Ambiguous is acceptable here only when the gate excludes the alias: then the
        // estimate (however it drifted) tells the two apart.
        const bool only_ambiguous = e.flags.size() == 1 && e.flags[0] == "ambiguous";
        if (!usable(e, opt)) lc.outcome = "no overlap";
        else if (e.verdict == Verdict::kFlagged && !only_ambiguous) lc.outcome = "verdict flagged";
        else if (e.evidence.overlap < opt.loop_min_overlap) lc.outcome = "overlap below the loop minimum";
        else if (err.head<3>().norm() > gate_m || err.tail<3>().norm() > opt.loop_gate_deg * kDeg)
          lc.outcome = "disagrees with the estimate beyond the gate";
        else if (only_ambiguous && within_gate(e.evidence.T_alias)) lc.outcome = "ambiguous within the gate";
        else {
          lc.verified = true;
          lc.outcome = "accepted";
        }
        if (!lc.verified) {
          e.rejected = true;
          e.rejected_reason = lc.outcome;
        } else if (only_ambiguous) {
          e.verdict = Verdict::kResolved;
          e.evidence.ranked_by = "loop gate";
        }
        g.loop_candidates.push_back(lc);
        g.edges.push_back(std::move(e));
      }
    }
  }
  for (const auto& inj : opt.inject_loop_closures) {
    if (inj.from < 0 || inj.to < 0 || static_cast<std::size_t>(std::max(inj.from, inj.to)) >= n) continue;
    GraphEdge e;
    e.from = inj.from;
    e.to = inj.to;
    e.kind = EdgeKind::kInjected;
    e.T_from_to = inj.T_from_to;
    Matrix6d C = Matrix6d::Zero();
    C.diagonal().head<3>().setConstant(opt.edge_sigma_floor_m * opt.edge_sigma_floor_m);
    C.diagonal().tail<3>().setConstant(std::pow(opt.edge_sigma_floor_deg * kDeg, 2));
    e.information = C.inverse();
    g.edges.push_back(std::move(e));
  }

  // 4. Which edges enter the graph: good and usable ones, odometry, injected ones, and a
  // flagged sequential edge only where nothing good holds its sweep.
  std::vector<int> good_edges(n, 0);
  for (const auto& e : g.edges) {
    if (e.rejected) continue;
    if (e.kind == EdgeKind::kOdometry || e.kind == EdgeKind::kInjected || (good(e) && usable(e, opt))) {
      ++good_edges[static_cast<std::size_t>(e.to)];
    }
  }
  for (auto& e : g.edges) {
    if (e.rejected) continue;
    if (e.kind == EdgeKind::kOdometry || e.kind == EdgeKind::kInjected) e.in_graph = true;
    else if (good(e) && usable(e, opt)) e.in_graph = true;
    else if (e.kind == EdgeKind::kSequential && usable(e, opt) && good_edges[static_cast<std::size_t>(e.to)] == 0)
      e.in_graph = true;
    else {
      e.rejected = true;
      e.rejected_reason = usable(e, opt) ? "flagged, and better edges hold the sweep" : "no overlap";
    }
  }
  // Placed: connected to sweep 0 through edges in the graph.
  {
    std::vector<std::vector<int>> adj(n);
    for (const auto& e : g.edges)
      if (e.in_graph) {
        adj[static_cast<std::size_t>(e.from)].push_back(e.to);
        adj[static_cast<std::size_t>(e.to)].push_back(e.from);
      }
    std::vector<bool> seen(n, false);
    std::deque<int> q{0};
    seen[0] = true;
    while (!q.empty()) {
      const int a = q.front();
      q.pop_front();
      for (int b : adj[static_cast<std::size_t>(a)])
        if (!seen[static_cast<std::size_t>(b)]) {
          seen[static_cast<std::size_t>(b)] = true;
          q.push_back(b);
        }
    }
    for (std::size_t k = 0; k < n; ++k) g.poses[k].placed = seen[k];
    for (auto& e : g.edges)
      if (e.in_graph && !seen[static_cast<std::size_t>(e.from)]) e.in_graph = false;
  }

  if (progress) progress(user, "graph", 0, 1);
  PoseGraphResult pg;
  const Matrix6d smooth_info = motion_covariance(opt).inverse();
  // With odometry, the odometry is the motion model.
  const Matrix6d* smooth = opt.smooth_motion && !g.odometry ? &smooth_info : nullptr;
  for (int round = 0; round <= opt.max_rejection_rounds; ++round) {
    pg = optimise_pose_graph(T, g.edges, opt.robust_scale, false, smooth);
    if (!pg.converged) break;
    // The worst disagreeing edge goes (one at a time: a single wrong edge strains its
    // neighbours too), unless it is the only one that holds a sweep.
    GraphEdge* worst = nullptr;
    for (auto& e : g.edges) {
      if (!e.in_graph || e.kind == EdgeKind::kOdometry) continue;
      if (e.chi2 <= opt.reject_chi2) continue;
      if (e.residual_m <= opt.reject_min_m && e.residual_deg <= opt.reject_min_deg) continue;
      if (!worst || e.chi2 > worst->chi2) worst = &e;
    }
    if (!worst) break;
    int holders = 0;
    for (const auto& e : g.edges)
      if (e.in_graph && (e.to == worst->to || e.from == worst->to) && &e != worst) ++holders;
    if (holders == 0) break;
    worst->in_graph = false;
    worst->rejected = true;
    char buf[160];
    std::snprintf(buf, sizeof buf, "disagrees with the graph (chi2 %.1f, %.3f m, %.2f deg)", worst->chi2,
                  worst->residual_m, worst->residual_deg);
    worst->rejected_reason = buf;
  }
  pg = optimise_pose_graph(T, g.edges, opt.robust_scale, true, smooth);
  g.optimised = pg.converged;
  g.solver_summary = pg.summary;
  g.solver_iterations = pg.iterations;
  g.cost_initial = pg.cost_initial;
  g.cost_final = pg.cost_final;
  if (pg.converged) {
    for (std::size_t k = 0; k < n; ++k)
      if (g.poses[k].placed) T[k] = pg.T[k];
  } else if (n > 1) {
    g.problems.push_back("pose graph: " + pg.summary + "; the chained estimate is kept");
  }
  for (std::size_t k = 0; k < n && k < pg.sigma.size(); ++k) g.poses[k].sigma = pg.sigma[k];
  for (auto& e : g.edges) {
    if (e.from < 0 || e.to < 0) continue;
    const Vector6d err = edge_error(T[static_cast<std::size_t>(e.from)], T[static_cast<std::size_t>(e.to)], e.T_from_to);
    e.residual_m = err.head<3>().norm();
    e.residual_deg = err.tail<3>().norm() / kDeg;
    e.chi2 = err.dot(e.information * err);
  }

  // 5. Pose status.
  for (std::size_t k = 1; k < n; ++k) {
    PoseStatus& p = g.poses[k];
    int in = 0, good_in = 0, nondegenerate = 0, good_registrations = 0;
    const GraphEdge* seq = nullptr;
    for (const auto& e : g.edges) {
      if (e.to != static_cast<int>(k) && e.from != static_cast<int>(k)) continue;
      if (e.kind == EdgeKind::kSequential && e.to == static_cast<int>(k)) seq = &e;
      if (!e.in_graph) continue;
      ++in;
      // A loop closure resolved by the gate alone leans on the estimate it would check:
      // it holds the graph together but is no evidence for the pose.
      const bool is_good = e.kind == EdgeKind::kOdometry || (good(e) && e.evidence.ranked_by != "loop gate");
      if (is_good) ++good_in;
      if (is_good && e.kind != EdgeKind::kOdometry) ++good_registrations;
      const bool degenerate = std::find(e.flags.begin(), e.flags.end(), "degenerate") != e.flags.end();
      if (is_good && (!degenerate || e.kind == EdgeKind::kOdometry)) ++nondegenerate;
    }
    p.edges = in;
    if (!p.placed) {
      p.flagged = true;
      p.reasons.push_back(in == 0 && (!seq || !usable(*seq, opt)) ? "not placed: no overlap with the sweeps before it"
                                                                     : "not placed: not connected to the first sweep");
      continue;
    }
    if (good_in == 0) {
      p.flagged = true;
      std::string why = "held only by flagged edges";
      if (seq && !seq->flags.empty()) {
        why += " (";
        for (std::size_t i = 0; i < seq->flags.size(); ++i) why += (i ? ", " : "") + seq->flags[i];
        why += ")";
      }
      p.reasons.push_back(why);
    } else if (good_registrations == 0) {
      p.flagged = true;
      p.reasons.push_back("placed by the odometry alone (no registration of this sweep could be verified): "
                          "its error is the odometry's drift");
    } else if (nondegenerate == 0) {
      p.flagged = true;
      p.reasons.push_back("degenerate: the geometry leaves a direction free (along the weakest direction the pose is the motion prior's)");
    }
  }
  // A consecutive pair that no chain of good edges links (the sweeps after k are held
  // together, but their link to those before rests on flagged edges only): the first pose
  // after the break is flagged, so that the pair is. Likewise when the only chain is
  // through the odometry: no registration between them could be verified, and the pair's
  // step is the odometry's, drift included (on the periodic hall with odometry, a pair 7.8 cm
  // and 1.5 degrees off was held by its odometry edge alone and not flagged).
  {
    struct Roots {
      std::vector<std::size_t> root;
      explicit Roots(std::size_t n) : root(n) { std::iota(root.begin(), root.end(), 0); }
      std::size_t find(std::size_t a) {
        while (root[a] != a) a = root[a] = root[root[a]];
        return a;
      }
      void join(std::size_t a, std::size_t b) { root[find(a)] = find(b); }
    };
    Roots any(n), registered(n);
    for (const auto& e : g.edges) {
      if (!e.in_graph || e.rejected || e.from < 0 || e.to < 0) continue;
      const auto a = static_cast<std::size_t>(e.from), b = static_cast<std::size_t>(e.to);
      if (e.kind == EdgeKind::kOdometry) {
        any.join(a, b);
      } else if (good(e) && e.evidence.ranked_by != "loop gate") {
        any.join(a, b);
        registered.join(a, b);
      }
    }
    for (std::size_t k = 1; k < n; ++k) {
      PoseStatus& p = g.poses[k];
      if (!p.placed || !g.poses[k - 1].placed || p.flagged) continue;
      if (any.find(k) != any.find(k - 1)) {
        p.flagged = true;
        p.reasons.push_back("no verified chain of edges links it to the sweep before it (the edges between them are flagged)");
      } else if (registered.find(k) != registered.find(k - 1)) {
        p.flagged = true;
        p.reasons.push_back("linked to the sweep before it through the odometry alone (no registration between "
                            "them could be verified): that step is the odometry's, drift included");
      }
    }
  }

  // A short-range edge (sequential or window) that the graph rejected means the constraints
  // between its two sweeps disagree, and the graph cannot know which of them is wrong: every
  // pose between them is in doubt. A rejected loop closure is more likely false itself
  // (places alike far apart); it is reported, the poses are not flagged.
  for (const auto& e : g.edges) {
    if (!e.rejected || e.rejected_reason.rfind("disagrees", 0) != 0) continue;
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s edge %d->%d rejected: %s", edge_kind_name(e.kind), e.from, e.to,
                  e.rejected_reason.c_str());
    if (e.kind == EdgeKind::kLoop || e.kind == EdgeKind::kInjected) {
      g.problems.push_back(buf);
      continue;
    }
    for (int k = std::min(e.from, e.to) + 1; k <= std::max(e.from, e.to); ++k) {
      PoseStatus& p = g.poses[static_cast<std::size_t>(k)];
      p.flagged = true;
      p.reasons.push_back(std::string("the constraints around it disagree (") + buf + ")");
    }
  }
  if (n == 1) g.problems.push_back("one sweep: nothing to register; the map is that sweep");
  std::size_t unplaced = 0;
  for (const auto& p : g.poses) unplaced += !p.placed;
  if (unplaced > 0)
    g.problems.push_back(std::to_string(unplaced) + " sweeps could not be placed (no overlap with the rest); they are left out of the map");
  return g;
}

}  // namespace lasercam::ws

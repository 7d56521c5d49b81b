// Plane-based egomotion (Viejo and Cazorla, IROS 2007): match planar patches between two
// sweeps under a motion hypothesis, solve the motion in closed form from the matches.
//
// Hypotheses, without a prior: every pair of non-parallel source planes and every target pair
// at the same angle give a rotation (two directions fix it); rotations are ranked by how much
// source plane area finds a target normal, and for the best few, every triplet of
// non-parallel planes (normals compatible under the rotation) gives a translation from the
// three offsets. Each full hypothesis is scored by the area of the planes it matches
// (normals, offsets and overlapping extents). Where no triplet exists (a corridor: normals in
// one plane), the pairs give hypotheses with the free direction left at the prior's.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "lasercam/ws/registration.hpp"

namespace lasercam::ws {
namespace {

double deg(double d) { return d * std::numbers::pi / 180.0; }

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Half-length of a patch's in-plane box along unit direction u.
double support(const PlanePatch& p, const Eigen::Vector3d& u) {
  return p.half_major * std::abs(u.dot(p.axis_major)) + p.half_minor * std::abs(u.dot(p.axis_minor));
}

struct Gates {
  double cos_angle;
  double offset_m;
  double margin_m;
};

// Compatible: normals, offsets, overlapping extents. Returns a cost in [0, 2], or < 0.
double match_cost(const PlanePatch& s, const PlanePatch& t, const Gates& g, double angle_gate_rad,
                  double offset_gate_m) {
  const double c = s.normal.dot(t.normal);
  if (c < g.cos_angle) return -1.0;
  const double dd = std::abs(s.offset - t.offset);
  if (dd > g.offset_m) return -1.0;
  Eigen::Vector3d delta = t.centroid - s.centroid;
  delta -= t.normal * t.normal.dot(delta);
  const double len = delta.norm();
  if (len > 1e-9) {
    const Eigen::Vector3d u = delta / len;
    if (len > support(s, u) + support(t, u) + g.margin_m) return -1.0;
  }
  return std::acos(std::min(1.0, c)) / angle_gate_rad + dd / offset_gate_m;
}

double pair_weight(const PlanePatch& s, const PlanePatch& t) {
  return static_cast<double>(std::min(s.point_count, t.point_count));
}

double score_area(const PlanePatch& s, const PlanePatch& t) {
  return std::min(s.area_m2(), t.area_m2());
}

std::vector<PlanePatch> moved(const std::vector<PlanePatch>& src, const Eigen::Isometry3d& T) {
  std::vector<PlanePatch> out;
  out.reserve(src.size());
  for (const auto& p : src) out.push_back(transform_patch(p, T.linear(), T.translation()));
  return out;
}

// Best target for each source plane under T; score = matched area. fit (optional): the area
// that agrees, each compatible target's area discounted by how far it is from agreeing
// exactly, area * (1 - (cost / 2)^2) with match_cost's cost, summed over all the compatible
// targets of a source plane (a wall seen in fragments, a door between them) up to the source
// plane's own area. It tells a precise alignment from a rough one that matches the same
// planes, and does not depend on which of two coplanar fragments a plane's best match is.
std::vector<PlaneMatch> match_all(const std::vector<PlanePatch>& src,
                                  const std::vector<PlanePatch>& tgt, const Eigen::Isometry3d& T,
                                  const PlaneMatchOptions& opt, double* score, double* fit = nullptr) {
  const Gates g{std::cos(deg(opt.max_normal_angle_deg)), opt.max_offset_m, opt.overlap_margin_m};
  const std::vector<PlanePatch> s = moved(src, T);
  std::vector<PlaneMatch> out;
  double total = 0.0, fitted = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    int best = -1;
    double best_cost = 1e9, agreeing = 0.0;
    for (std::size_t j = 0; j < tgt.size(); ++j) {
      const double c = match_cost(s[i], tgt[j], g, deg(opt.max_normal_angle_deg), opt.max_offset_m);
      if (c < 0.0) continue;
      agreeing += tgt[j].area_m2() * (1.0 - 0.25 * c * c);
      if (c < best_cost) {
        best_cost = c;
        best = static_cast<int>(j);
      }
    }
    if (best < 0) continue;
    out.push_back({static_cast<int>(i), best, pair_weight(src[i], tgt[best])});
    total += score_area(src[i], tgt[best]);
    fitted += std::min(src[i].area_m2(), agreeing);
  }
  if (score != nullptr) *score = total;
  if (fit != nullptr) *fit = fitted;
  return out;
}

// Kabsch on unit normals: R maximising sum w n_t . R n_s.
Eigen::Matrix3d rotation_from_normals(const std::vector<Eigen::Vector3d>& ns,
                                      const std::vector<Eigen::Vector3d>& nt,
                                      const std::vector<double>& w, Eigen::Vector3d* sv) {
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < ns.size(); ++k) H.noalias() += w[k] * ns[k] * nt[k].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  if (sv != nullptr) *sv = svd.singularValues();
  return V * D * U.transpose();
}

// Rotation taking two non-parallel source directions onto two target ones.
Eigen::Matrix3d rotation_from_pair(const Eigen::Vector3d& s1, const Eigen::Vector3d& s2,
                                   const Eigen::Vector3d& t1, const Eigen::Vector3d& t2) {
  return rotation_from_normals({s1, s2, s1.cross(s2).normalized()},
                               {t1, t2, t1.cross(t2).normalized()}, {1.0, 1.0, 1.0}, nullptr);
}

struct Hypothesis {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double score = -1.0;
};

bool within_bounds(const Eigen::Isometry3d& T, const PlaneMatchOptions& opt) {
  return Eigen::AngleAxisd(T.linear()).angle() <= deg(opt.max_rotation_deg) + 1e-9 &&
         T.translation().norm() <= opt.max_translation_m;
}

}  // namespace

PlaneMotion solve_plane_motion(const std::vector<PlanePatch>& source,
                               const std::vector<PlanePatch>& target,
                               const std::vector<PlaneMatch>& matches,
                               const Eigen::Vector3d& t_fallback, double degenerate_ratio) {
  PlaneMotion m;
  if (matches.empty()) {
    m.T_target_source.translation() = t_fallback;
    return m;
  }
  std::vector<Eigen::Vector3d> ns, nt;
  std::vector<double> w;
  for (const auto& mt : matches) {
    ns.push_back(source[mt.source].normal);
    nt.push_back(target[mt.target].normal);
    w.push_back(std::max(mt.weight, 1e-9));
  }
  Eigen::Vector3d sv;
  const Eigen::Matrix3d R = rotation_from_normals(ns, nt, w, &sv);
  if (sv(1) < degenerate_ratio * sv(0)) {
    // All normals parallel: the rotation about them is free.
    Eigen::Vector3d axis = Eigen::Vector3d::Zero();
    for (std::size_t k = 0; k < nt.size(); ++k) axis += w[k] * nt[k];
    m.unconstrained_rotation.push_back(axis.normalized());
  }
  // Translation: (R n_s) . t = d_t - d_s for every match, least squares.
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const Eigen::Vector3d n = (R * ns[k] + nt[k]).normalized();
    const double r = target[matches[k].target].offset - source[matches[k].source].offset;
    A.noalias() += w[k] * n * n.transpose();
    b += w[k] * r * n;
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
  const Eigen::Vector3d lam = es.eigenvalues();  // ascending
  const double lmax = std::max(lam(2), 1e-300);
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d q = es.eigenvectors().col(i);
    if (lam(i) >= degenerate_ratio * lmax && lam(i) > 0.0) {
      t += q * (q.dot(b) / lam(i));
    } else {
      t += q * q.dot(t_fallback);
      m.unconstrained_translation.push_back(q);
    }
  }
  m.translation_eigenvalues = lam / lmax;
  m.T_target_source.linear() = R;
  m.T_target_source.translation() = t;
  return m;
}

std::vector<PlaneMatch> agreeing_matches(const std::vector<PlanePatch>& source,
                                         const std::vector<PlanePatch>& target,
                                         const std::vector<PlaneMatch>& matches,
                                         const Eigen::Isometry3d& T) {
  if (matches.empty()) return {};
  constexpr double kFloorOffsetM = 0.03, kFloorAngleDeg = 0.5;
  std::vector<double> off(matches.size()), ang(matches.size());
  for (std::size_t k = 0; k < matches.size(); ++k) {
    const PlanePatch sp = transform_patch(source[static_cast<std::size_t>(matches[k].source)], T.linear(), T.translation());
    const PlanePatch& tp = target[static_cast<std::size_t>(matches[k].target)];
    off[k] = std::abs(sp.offset - tp.offset);
    ang[k] = angle_between(sp.normal, tp.normal);
  }
  const auto gate = [](std::vector<double> v, double floor) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return std::max(floor, 3.0 * v[v.size() / 2]);
  };
  const double gate_off = gate(off, kFloorOffsetM), gate_ang = gate(ang, deg(kFloorAngleDeg));
  std::vector<PlaneMatch> kept;
  for (std::size_t k = 0; k < matches.size(); ++k)
    if (off[k] <= gate_off && ang[k] <= gate_ang) kept.push_back(matches[k]);
  return kept;
}

IcpPlaneTerms plane_terms_at(const std::vector<PlanePatch>& source, const std::vector<PlanePatch>& target,
                             const Eigen::Isometry3d& T, const PlaneMatchOptions& opt) {
  IcpPlaneTerms terms;
  terms.source = &source;
  terms.target = &target;
  double score = 0.0;
  terms.matches = agreeing_matches(source, target, match_all(source, target, T, opt, &score), T);
  return terms;
}

namespace {

// The largest planes by area (indices; equal areas keep their order), at most `count`.
std::vector<int> largest(const std::vector<PlanePatch>& v, std::size_t count) {
  std::vector<int> idx(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) idx[i] = static_cast<int>(i);
  std::stable_sort(idx.begin(), idx.end(), [&](int x, int y) { return v[x].area_m2() > v[y].area_m2(); });
  if (idx.size() > count) idx.resize(count);
  return idx;
}

// Symmetric scenes (a box room, a corridor) match equally under their symmetries; a small
// bias prefers the smaller rotation among equals (robots turn little between sweeps).
double small_motion_bias(const Eigen::Matrix3d& R, const PlaneMatchOptions& opt) {
  return 1.0 - opt.small_motion_bias * Eigen::AngleAxisd(R).angle() / std::numbers::pi;
}

// Distinct runners-up, at most opt.alternatives: farther than alternative_distinct_m or
// alternative_distinct_deg from each other (a nearer one replaces its neighbour if better).
class Alternatives {
 public:
  explicit Alternatives(const PlaneMatchOptions& opt) : opt_(opt) {}
  void keep(const Eigen::Isometry3d& T, double score) {
    if (opt_.alternatives == 0 || score <= 0.0) return;
    for (auto& a : alts_) {
      if ((a.T.translation() - T.translation()).norm() < opt_.alternative_distinct_m &&
          Eigen::AngleAxisd(a.T.linear().transpose() * T.linear()).angle() < deg(opt_.alternative_distinct_deg)) {
        if (score > a.score) a = {T, score};
        return;
      }
    }
    if (alts_.size() < opt_.alternatives) {
      alts_.push_back({T, score});
    } else {
      auto worst = std::min_element(alts_.begin(), alts_.end(),
                                    [](const auto& x, const auto& y) { return x.score < y.score; });
      if (score > worst->score) *worst = {T, score};
    }
  }
  // Best first.
  [[nodiscard]] std::vector<Eigen::Isometry3d> best_first() {
    std::sort(alts_.begin(), alts_.end(), [](const auto& x, const auto& y) { return x.score > y.score; });
    std::vector<Eigen::Isometry3d> out;
    for (const auto& a : alts_) out.push_back(a.T);
    return out;
  }

 private:
  const PlaneMatchOptions& opt_;
  std::vector<Hypothesis> alts_;
};

// What the search's steps share: the planes, the largest of them with the angles between
// their normals, and the gates in radians.
struct Search {
  Search(const std::vector<PlanePatch>& s, const std::vector<PlanePatch>& t, const PlaneMatchOptions& o)
      : source(s), target(t), opt(o), ts(largest(s, o.max_planes)), tt(largest(t, o.max_planes)),
        scorers(largest(s, o.score_planes)), tol(deg(o.triplet_angle_tol_deg)), min_pair(deg(o.min_pair_angle_deg)),
        max_rot(deg(o.max_rotation_deg)), cmax(std::cos(deg(o.max_normal_angle_deg))),
        gates{cmax, o.max_offset_m, o.overlap_margin_m} {
    as.resize(static_cast<Eigen::Index>(ts.size()), static_cast<Eigen::Index>(ts.size()));
    at.resize(static_cast<Eigen::Index>(tt.size()), static_cast<Eigen::Index>(tt.size()));
    for (std::size_t i = 0; i < ts.size(); ++i)
      for (std::size_t j = 0; j < ts.size(); ++j)
        as(i, j) = angle_between(source[ts[i]].normal, source[ts[j]].normal);
    for (std::size_t i = 0; i < tt.size(); ++i)
      for (std::size_t j = 0; j < tt.size(); ++j)
        at(i, j) = angle_between(target[tt[i]].normal, target[tt[j]].normal);
  }
  [[nodiscard]] bool non_parallel(double a) const { return a >= min_pair && a <= std::numbers::pi - min_pair; }

  const std::vector<PlanePatch>& source;
  const std::vector<PlanePatch>& target;
  const PlaneMatchOptions& opt;
  std::vector<int> ts, tt;  // the largest planes: they make the hypotheses
  std::vector<int> scorers;  // the largest source planes: they score them
  double tol, min_pair, max_rot, cmax;
  Gates gates;
  Eigen::MatrixXd as, at;  // angles between the normals of ts, of tt
};

struct Rotation {
  Eigen::Matrix3d R;
  double score;  // source area whose normal finds a target normal: bounds its hypotheses' scores
};

double rotation_score(const Search& s, const Eigen::Matrix3d& R) {
  double score = 0.0;
  for (const auto& p : s.source) {
    const Eigen::Vector3d n = R * p.normal;
    double bestc = 0.0;
    for (const auto& q : s.target)
      if (n.dot(q.normal) >= s.cmax) bestc = std::max(bestc, score_area(p, q));
    score += bestc;
  }
  return score;
}

// Step 2 of register_planes: rotations from consistent pairs (two non-parallel source normals
// onto two target normals at the same angle), and the prior's, ranked by the area whose
// normals they match; the best max_rotations.
std::vector<Rotation> candidate_rotations(const Search& s, const std::optional<Eigen::Isometry3d>& prior) {
  std::vector<Rotation> rots;
  const std::size_t ms = s.ts.size(), mt = s.tt.size();
  if (prior) rots.push_back({prior->linear(), rotation_score(s, prior->linear())});
  for (std::size_t i = 0; i < ms; ++i)
    for (std::size_t j = i + 1; j < ms; ++j) {
      if (!s.non_parallel(s.as(i, j))) continue;
      const Eigen::Vector3d& si = s.source[s.ts[i]].normal;
      const Eigen::Vector3d& sj = s.source[s.ts[j]].normal;
      for (std::size_t a = 0; a < mt; ++a) {
        if (angle_between(si, s.target[s.tt[a]].normal) > s.max_rot + s.tol) continue;
        for (std::size_t b = 0; b < mt; ++b) {
          if (a == b || std::abs(s.at(a, b) - s.as(i, j)) > s.tol) continue;
          if (angle_between(sj, s.target[s.tt[b]].normal) > s.max_rot + s.tol) continue;
          const Eigen::Matrix3d R = rotation_from_pair(si, sj, s.target[s.tt[a]].normal, s.target[s.tt[b]].normal);
          if (Eigen::AngleAxisd(R).angle() > s.max_rot + s.tol) continue;
          bool dup = false;
          for (const auto& rc : rots)
            if ((rc.R - R).squaredNorm() < 2.0 * s.tol * s.tol) {  // ||R1 - R2||_F ~ sqrt2 angle
              dup = true;
              break;
            }
          if (!dup) rots.push_back({R, rotation_score(s, R) * small_motion_bias(R, s.opt)});
        }
      }
    }
  std::sort(rots.begin(), rots.end(), [](const auto& x, const auto& y) { return x.score > y.score; });
  if (rots.size() > s.opt.max_rotations) rots.resize(s.opt.max_rotations);
  return rots;
}

// Step 3, for one rotation: triplets (pairs, in a corridor) of the largest planes give
// translations; each hypothesis is scored by the area it matches among the scoring planes.
// Stops when a hypothesis matches good_enough_fraction of what the rotation allows, or at
// max_hypotheses in all (`hypotheses` counts them). Updates `best` and the runners-up.
void search_translations(const Search& s, const Rotation& rc, const Eigen::Vector3d& t_prior, Hypothesis& best,
                         Alternatives& alts, std::size_t& hypotheses) {
  const auto& source = s.source;
  const auto& target = s.target;
  const PlaneMatchOptions& opt = s.opt;
  const std::size_t ms = s.ts.size();
  const double good_enough = opt.good_enough_fraction * rc.score;
  std::vector<std::vector<int>> cand(source.size());
  for (std::size_t i = 0; i < source.size(); ++i) {
    const Eigen::Vector3d n = rc.R * source[i].normal;
    for (std::size_t a = 0; a < target.size(); ++a)
      if (n.dot(target[a].normal) >= s.cmax) cand[i].push_back(static_cast<int>(a));
  }
  auto done = [&] { return hypotheses >= opt.max_hypotheses || best.score >= good_enough; };
  auto consider = [&](const std::vector<PlaneMatch>& m) {
    if (done()) return;
    ++hypotheses;
    const PlaneMotion pm = solve_plane_motion(source, target, m, t_prior, opt.degenerate_ratio);
    const Eigen::Isometry3d& T = pm.T_target_source;
    if (!within_bounds(T, opt)) return;
    double score = 0.0;
    for (int i : s.scorers) {
      if (cand[i].empty()) continue;
      const PlanePatch moved_i = transform_patch(source[i], T.linear(), T.translation());
      double bs = 0.0;
      for (int a : cand[i])
        if (match_cost(moved_i, target[a], s.gates, deg(opt.max_normal_angle_deg), opt.max_offset_m) >= 0.0)
          bs = std::max(bs, score_area(source[i], target[a]));
      score += bs;
    }
    score *= small_motion_bias(T.linear(), opt);
    alts.keep(T, score);
    if (score > best.score) best = {T, score};
  };
  // Valid triplets of the largest planes: pairwise non-parallel, the third off the first
  // two's span. All their candidate combinations when few; RANSAC-style random draws (a fixed
  // seed, draw_seed: deterministic) when many.
  struct Triplet {
    int i, j, k;
  };
  std::vector<Triplet> triplets;
  double combos = 0.0;
  for (std::size_t i = 0; i < ms; ++i) {
    const int si = s.ts[i];
    if (cand[si].empty()) continue;
    for (std::size_t j = i + 1; j < ms; ++j) {
      const int sj = s.ts[j];
      if (cand[sj].empty() || !s.non_parallel(s.as(i, j))) continue;
      const Eigen::Vector3d axis = source[si].normal.cross(source[sj].normal).normalized();
      for (std::size_t k = j + 1; k < ms; ++k) {
        const int sk = s.ts[k];
        if (cand[sk].empty() || std::abs(source[sk].normal.dot(axis)) < std::sin(s.min_pair)) continue;
        triplets.push_back({si, sj, sk});
        combos += static_cast<double>(cand[si].size() * cand[sj].size() * cand[sk].size());
      }
    }
  }
  if (combos <= static_cast<double>(opt.hypotheses_per_rotation)) {
    for (const Triplet& tr : triplets)
      for (int a : cand[tr.i])
        for (int b : cand[tr.j])
          for (int c : cand[tr.k]) consider({{tr.i, a, 1.0}, {tr.j, b, 1.0}, {tr.k, c, 1.0}});
  } else {
    std::mt19937 rng(opt.draw_seed);
    for (std::size_t h = 0; h < opt.hypotheses_per_rotation && !done(); ++h) {
      const Triplet& tr = triplets[rng() % triplets.size()];
      const int a = cand[tr.i][rng() % cand[tr.i].size()];
      const int b = cand[tr.j][rng() % cand[tr.j].size()];
      const int c = cand[tr.k][rng() % cand[tr.k].size()];
      consider({{tr.i, a, 1.0}, {tr.j, b, 1.0}, {tr.k, c, 1.0}});
    }
  }
  if (triplets.empty()) {
    for (std::size_t i = 0; i < ms; ++i)
      for (std::size_t j = i + 1; j < ms; ++j) {
        if (!s.non_parallel(s.as(i, j))) continue;
        for (int a : cand[s.ts[i]])
          for (int b : cand[s.ts[j]]) consider({{s.ts[i], a, 1.0}, {s.ts[j], b, 1.0}});
      }
  }
}

// Step 4's result: the refined estimate, its closed-form solution and its matches.
struct Refined {
  Eigen::Isometry3d T;
  PlaneMotion pm;
  std::vector<PlaneMatch> matches;
};

// Step 4: re-match every plane under the estimate and solve with all matches, trimming
// matches whose offsets or normals disagree with the solution (agreeing_matches: a plane
// nearly parallel to a weakly constrained direction would otherwise drag the solution along
// it, a patch matched a degree or two off would tilt it). A refinement is kept only when it
// fits at least as well as the estimate it started from (match_all's fit).
Refined refine(const std::vector<PlanePatch>& source, const std::vector<PlanePatch>& target,
               const Eigen::Isometry3d& start, const PlaneMatchOptions& opt) {
  auto trimmed_solve = [&](const std::vector<PlaneMatch>& m, const Eigen::Isometry3d& from) {
    PlaneMotion sol = solve_plane_motion(source, target, m, from.translation(), opt.degenerate_ratio);
    const std::vector<PlaneMatch> kept = agreeing_matches(source, target, m, sol.T_target_source);
    if (kept.size() >= 3 && kept.size() < m.size())
      sol = solve_plane_motion(source, target, kept, from.translation(), opt.degenerate_ratio);
    return sol;
  };
  Refined r;
  r.T = start;
  double score_T = 0.0;
  r.matches = match_all(source, target, r.T, opt, &score_T);
  r.pm = solve_plane_motion(source, target, r.matches, r.T.translation(), opt.degenerate_ratio);
  r.pm.T_target_source = r.T;
  // The search's gates are wide (a hypothesis from three planes is rough); kept that wide,
  // they let a plane match a parallel neighbour centimetres away, which the closed form then
  // averages in. Each round halves them, down to a floor (refine_angle_floor_deg,
  // refine_offset_floor_m), and compares the estimate and its refinement under the same gates.
  PlaneMatchOptions gates = opt;
  for (int round = 0; round < std::max(1, opt.refine_rounds) && !r.matches.empty(); ++round) {
    const PlaneMotion cand = trimmed_solve(r.matches, r.T);
    gates.max_normal_angle_deg =
        std::max(std::min(opt.refine_angle_floor_deg, opt.max_normal_angle_deg), 0.5 * gates.max_normal_angle_deg);
    gates.max_offset_m = std::max(std::min(opt.refine_offset_floor_m, opt.max_offset_m), 0.5 * gates.max_offset_m);
    double sc = 0.0, fit_cand = 0.0, fit_T = 0.0;
    std::vector<PlaneMatch> m2 = match_all(source, target, cand.T_target_source, gates, &sc, &fit_cand);
    std::vector<PlaneMatch> m_here = match_all(source, target, r.T, gates, &score_T, &fit_T);
    if (m2.size() < 3 || fit_cand + 1e-9 < fit_T) {
      // The estimate stands. Its refinement was solved from matches under the wider gates,
      // some of which can be wrong; the next round solves from its own matches under these.
      if (m_here.size() < 3) break;
      r.matches = std::move(m_here);
      continue;
    }
    r.T = cand.T_target_source;
    r.pm = cand;
    score_T = sc;
    r.matches = std::move(m2);
  }
  return r;
}

// Step 5: the result's figures from the refined estimate.
void fill_result(const std::vector<PlanePatch>& source, const std::vector<PlanePatch>& target, const Refined& r,
              RegistrationResult& res) {
  const Eigen::Isometry3d& T = r.T;
  const PlaneMotion& pm = r.pm;
  res.T_target_source = T;
  res.matches = r.matches;
  res.planes_matched = r.matches.size();
  res.unconstrained_translation = pm.unconstrained_translation;
  res.unconstrained_rotation = pm.unconstrained_rotation;
  res.translation_eigenvalues = pm.translation_eigenvalues;
  res.degenerate = !pm.unconstrained_translation.empty() || !pm.unconstrained_rotation.empty();
  double sa = 0.0, so = 0.0;
  for (const auto& m : r.matches) {
    const PlanePatch s = transform_patch(source[m.source], T.linear(), T.translation());
    const double a = angle_between(s.normal, target[m.target].normal);
    sa += a * a;
    so += (s.offset - target[m.target].offset) * (s.offset - target[m.target].offset);
  }
  if (!r.matches.empty()) {
    res.plane_rms_angle_deg = std::sqrt(sa / r.matches.size()) * 180.0 / std::numbers::pi;
    res.plane_rms_offset_m = std::sqrt(so / r.matches.size());
  }
  res.converged = r.matches.size() >= 3 && pm.unconstrained_rotation.empty();
  res.message = res.converged ? (res.degenerate ? "planes leave a direction unconstrained" : "ok")
                              : "too few matched planes";
}

}  // namespace

// 1. the prior, taken when it explains the planes well; else 2. candidate rotations and 3. per
// rotation, best first, translations from triplets of planes (branch and bound: the rotation's
// score bounds its hypotheses'); 4. refinement of the best; 5. the result's figures.
RegistrationResult register_planes(const std::vector<PlanePatch>& source,
                                   const std::vector<PlanePatch>& target,
                                   const std::optional<Eigen::Isometry3d>& prior,
                                   const PlaneMatchOptions& opt) {
  const auto t0 = std::chrono::steady_clock::now();
  RegistrationResult res;
  res.method = "planes";
  res.planes_source = source.size();
  res.planes_target = target.size();
  if (source.empty() || target.empty()) {
    res.message = "no planes in one of the clouds";
    if (prior) res.T_target_source = *prior;
    return res;
  }
  double source_area = 0.0, target_area = 0.0;
  for (const auto& p : source) source_area += p.area_m2();
  for (const auto& p : target) target_area += p.area_m2();
  const Eigen::Vector3d t_prior = prior ? Eigen::Vector3d(prior->translation()) : Eigen::Vector3d::Zero();

  Hypothesis best;
  // 1. The prior, when it explains the planes well, is the answer's start.
  if (prior) {
    double score = 0.0;
    (void)match_all(source, target, *prior, opt, &score);
    best = {*prior, score};
    res.used_prior = score >= opt.prior_accept_fraction * std::min(source_area, target_area);
  }
  Alternatives alts(opt);
  if (!res.used_prior) {
    const Search search(source, target, opt);
    // 2. and 3. Rotations are tried best first, and the search stops when no later one can
    // win.
    for (const Rotation& rc : candidate_rotations(search, prior)) {
      if (best.score >= rc.score) break;
      search_translations(search, rc, t_prior, best, alts, res.hypotheses);
    }
  }
  if (best.score <= 0.0) {
    res.message = "no motion hypothesis matched the planes";
    if (prior) res.T_target_source = *prior;
    res.seconds_planes = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return res;
  }
  // 4. and 5.
  const Refined refined = refine(source, target, best.T, opt);
  res.alternatives = alts.best_first();
  fill_result(source, target, refined, res);
  res.seconds_planes = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace lasercam::ws

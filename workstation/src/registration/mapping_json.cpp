// map.json's "graph" section: every pose with its status and uncertainty, every edge with
// its kind, verdict, evidence and residual after optimisation, the loop candidates.
#include <cmath>
#include <cstdio>

#include "lasercam/ws/mapping.hpp"

namespace lasercam::ws {
namespace {

void pose_array(JsonWriter& j, const Eigen::Isometry3d& T) {
  const Eigen::Quaterniond q(T.linear());
  j.begin_array();
  for (int i = 0; i < 3; ++i) j.value(T.translation()[i]);
  j.value(q.x()).value(q.y()).value(q.z()).value(q.w());
  j.end_array();
}

void vec_array(JsonWriter& j, const Vector6d& v) {
  j.begin_array();
  for (int i = 0; i < 6; ++i) j.value(v[i]);
  j.end_array();
}

int id_of(const std::vector<int>& ids, int k) {
  return k >= 0 && static_cast<std::size_t>(k) < ids.size() ? ids[static_cast<std::size_t>(k)] : k;
}

}  // namespace

void write_graph_json(JsonWriter& j, const MapGraph& g, const std::vector<int>& ids) {
  j.key("graph").begin_object();
  j.field("optimised", g.optimised);
  j.field("odometry", g.odometry);
  j.field("solver", g.solver_summary);
  j.field("iterations", g.solver_iterations);
  j.field("cost_initial", g.cost_initial);
  j.field("cost_final", g.cost_final);
  j.field("poses_placed", g.placed_poses());
  j.field("poses_flagged", g.flagged_poses());
  j.key("edges_in_graph").begin_object();
  for (EdgeKind k : {EdgeKind::kSequential, EdgeKind::kWindow, EdgeKind::kLoop, EdgeKind::kOdometry, EdgeKind::kInjected})
    j.field(edge_kind_name(k), g.count(k, true));
  j.end_object();
  j.key("poses").begin_array();
  for (std::size_t k = 0; k < g.poses.size(); ++k) {
    const PoseStatus& p = g.poses[k];
    j.begin_object();
    j.field("index", k);
    j.field("sweep", id_of(ids, static_cast<int>(k)));
    j.field("placed", p.placed);
    j.field("flagged", p.flagged);
    j.key("reasons").begin_array();
    for (const auto& r : p.reasons) j.value(r);
    j.end_array();
    j.key("T_map_base");  // tx ty tz qx qy qz qw
    pose_array(j, g.T_map_base[k]);
    j.key("sigma");  // x y z (m), rx ry rz (rad)
    vec_array(j, p.sigma);
    j.field("edges", p.edges);
    j.end_object();
  }
  j.end_array();
  j.key("edges").begin_array();
  for (const auto& e : g.edges) {
    j.begin_object();
    j.field("from", e.from).field("to", e.to);
    j.field("from_sweep", id_of(ids, e.from)).field("to_sweep", id_of(ids, e.to));
    j.field("kind", edge_kind_name(e.kind));
    j.field("verdict", verdict_name(e.verdict));
    j.key("flags").begin_array();
    for (const auto& f : e.flags) j.value(f);
    j.end_array();
    j.field("in_graph", e.in_graph);
    j.field("rejected", e.rejected);
    if (e.rejected) j.field("rejected_reason", e.rejected_reason);
    j.key("T_from_to");
    pose_array(j, e.T_from_to);
    j.field("residual_m", e.residual_m).field("residual_deg", e.residual_deg).field("chi2", e.chi2);
    if (e.kind != EdgeKind::kOdometry && e.kind != EdgeKind::kInjected) {
      const PairEvidence& v = e.evidence;
      j.key("evidence").begin_object();
      j.field("overlap", v.overlap).field("inlier_rmse_m", v.inlier_rmse_m);
      j.field("score", v.score).field("alias_score", v.alias_score).field("ambiguity", v.ambiguity);
      j.field("hypotheses", v.hypotheses).field("contradicted_by_free_space", v.contradicted);
      j.field("free_space_violations", v.violations).field("free_space_tested", v.visibility_tested);
      j.key("T_alias");
      pose_array(j, v.T_alias);
      j.key("sigma_along_eigen");
      vec_array(j, v.sigma);
      j.key("weakest_direction");
      vec_array(j, v.weakest_direction);
      j.field("information_points", v.information_points);
      j.field("ranked_by", v.ranked_by);
      if (v.prior_sigmas >= 0) j.field("prior_sigmas", v.prior_sigmas);
      if (v.alias_prior_sigmas >= 0) j.field("alias_prior_sigmas", v.alias_prior_sigmas);
      j.end_object();
    }
    j.end_object();
  }
  j.end_array();
  j.key("loop_candidates").begin_array();
  for (const auto& c : g.loop_candidates) {
    j.begin_object();
    j.field("from", c.from).field("to", c.to);
    j.field("descriptor_distance", c.descriptor_distance);
    j.field("estimate_distance_m", c.estimate_distance_m);
    j.field("verified", c.verified);
    j.field("outcome", c.outcome);
    j.end_object();
  }
  j.end_array();
  j.key("problems").begin_array();
  for (const auto& p : g.problems) j.value(p);
  j.end_array();
  j.end_object();
}

std::string graph_tsv(const MapGraph& g, const std::vector<int>& ids) {
  std::string out = "# lasercam map graph: pose INDEX SWEEP X Y Z PLACED FLAGGED [REASONS]; "
                    "edge KIND VERDICT IN_GRAPH REJECTED FROM TO\n";
  char buf[256];
  for (std::size_t k = 0; k < g.poses.size(); ++k) {
    const Eigen::Vector3d p = g.T_map_base[k].translation();
    std::snprintf(buf, sizeof buf, "pose\t%zu\t%d\t%.4f\t%.4f\t%.4f\t%d\t%d", k, id_of(ids, static_cast<int>(k)), p.x(),
                  p.y(), p.z(), g.poses[k].placed ? 1 : 0, g.poses[k].flagged ? 1 : 0);
    out += buf;
    std::string reasons;
    for (const auto& r : g.poses[k].reasons) {
      if (!reasons.empty()) reasons += "; ";
      for (char c : r) reasons += (c == '\t' || c == '\n') ? ' ' : c;
    }
    if (!reasons.empty()) out += "\t" + reasons;
    out += "\n";
  }
  for (const auto& e : g.edges) {
    std::snprintf(buf, sizeof buf, "edge\t%s\t%s\t%d\t%d\t%d\t%d\n", edge_kind_name(e.kind), verdict_name(e.verdict),
                  e.in_graph ? 1 : 0, e.rejected ? 1 : 0, e.from, e.to);
    out += buf;
  }
  return out;
}

}  // namespace lasercam::ws

// A map from many sweeps: pairwise constraints with a verdict from evidence, more
// constraints than consecutive pairs (a window of earlier sweeps, loop closures found by
// place recognition and verified geometrically), optional odometry, and a pose graph
// optimised with a robust kernel (Ceres). Pure: clouds and poses in, poses, edges and
// verdicts out.
//
//   MapGraph g = build_map_graph(clouds_in_base_frame, odometry, MappingOptions{});
//   g.T_map_base[k]   pose of sweep k (map = sweep 0's base frame), when g.placed[k]
//
// Every pairwise result gets a verdict (docs/registration.md, "Verdicts"):
//   ok        converged, overlapping, one clear hypothesis, constrained in every direction
//   resolved  ambiguous (an alias scores at least half as well), but a prior with evidence
//             of its own (odometry, or a verified previous step) tells the hypotheses
//             apart, or a good window edge places the sweep where it says; the choice is
//             recorded
//   flagged   ambiguous and unresolved, degenerate (a direction the geometry leaves free),
//             poorly overlapping, or not converged
// Flagged edges still enter the graph (robustly) when nothing better links their sweeps;
// a pose that only flagged edges hold is flagged itself, and so is every pair it is in.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/odometry.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/visibility.hpp"

namespace lasercam::ws {

using Vector6d = Eigen::Matrix<double, 6, 1>;

struct MappingOptions {
  RegistrationOptions registration;
  int window = 3;  // each sweep is registered against up to this many earlier sweeps

  // Verdicts.
  double min_overlap = 0.35;        // below it: "low_overlap" (flagged)
  double min_overlap_to_use = 0.1;  // below it the edge never enters the graph
  double ambiguity_ratio = 0.5;     // a far hypothesis scoring this share of the best: ambiguous
  double alias_distance_m = 0.4;    // hypotheses further apart than this (or the angle) are
  double alias_angle_deg = 5.0;     //   different basins, not one
  std::size_t score_samples = 3000;  // source points that vote for a hypothesis
  double alias_search_m = 4.0;       // horizontal shifts probed for aliases, +- this
  double alias_search_step_m = 0.3;  //   at this step
  std::size_t alias_search_samples = 400;
  double information_floor_ratio = 2e-3;  // information below this share of the strongest: none
  double score_gate_m = 0.08;        // their distance gate
  // Free space (ws/visibility.hpp): each sweep's range image from the laser, at
  // `viewpoint` in the sweep's base frame (the callers set it from the rig: the laser at the
  // middle of the nod). A hypothesis under which one sweep's points lie in the other's free
  // space is contradicted when it has at least `contradiction_min_points` such points and
  // their share exceeds the least contradicted hypothesis' by `contradiction_margin`: it is
  // neither chosen nor counted as an alias. The chosen one beyond `max_violation_fraction`
  // is flagged "sees_through".
  // A weakly constrained direction (a corridor: walls, floor and ceiling say nothing about
  // the step along it): when the weakest translation's information at the registration is
  // below `weak_ratio` of the strongest, the shifts along it within +- alias_search_m are
  // probed every `weak_step_m` by the points whose normals lie along it (door recesses, end
  // walls, pillars: |n . d| >= weak_min_cos), matched within `weak_gate_m` both ways; the
  // probe's peaks become hypotheses, and every hypothesis is scored by those points instead
  // of all points (whose score rewards the two sweeps' coinciding range limits, i.e. no
  // motion). Fewer than `weak_min_points` such points in either sweep: the direction is
  // unobservable and the pair is flagged degenerate.
  double weak_ratio = 0.05;
  double weak_step_m = 0.1;
  double weak_min_cos = 0.7;
  double weak_gate_m = 0.15;
  std::size_t weak_min_points = 30;
  std::size_t weak_samples = 1500;
  double min_covisible_share = 0.25;  // a basin whose points tested in free space are fewer
                                      // than this share of the most tested one's: implausible
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  VisibilityOptions visibility;
  std::size_t contradiction_min_points = 20;
  double contradiction_margin = 0.005;
  // A contradicted basin is still an alias (the pair stays ambiguous) unless free space
  // rules it out strongly: at least this many times the points and the margin.
  double alias_ruled_out_factor = 5.0;
  double max_violation_fraction = 0.03;
  // A direction is degenerate when the pair's standard deviation along it (from the
  // alignment's information plus the motion prior) exceeds these.
  double degenerate_sigma_m = 0.08;
  double degenerate_sigma_deg = 0.8;
  // Without odometry, the previous step predicts the next with these standard deviations
  // (per step). The prediction ranks hypotheses, resolves an alias `resolve_sigmas`
  // further from it than the chosen basin (itself within `prior_gate_sigmas`), and fills
  // what the geometry leaves free.
  double motion_sigma_m = 0.5;
  double motion_sigma_deg = 10.0;
  double resolve_sigmas = 3.0;
  // The same prediction in the pose graph: a smooth-motion term on every three consecutive
  // sweeps with those deviations, so that a direction no edge observes (a corridor's axis
  // between door recesses) takes the steps observed around it. An edge whose weak direction
  // is unobservable carries no information along it. Not with odometry (the odometry
  // edges are the motion model).
  bool smooth_motion = true;
  // Odometry allows the hypotheses within this distance (6 degrees of freedom: a right
  // prior lies beyond it in 1.4 % of pairs); a prior resolves an ambiguity only for a basin
  // within it.
  double prior_gate_sigmas = 4.0;

  // Edges in the graph: the alignment's information (sigma = max(inlier RMSE, floor)) is
  // optimistic (neighbouring residuals are correlated), so each edge gets at least these
  // standard deviations.
  double edge_sigma_floor_m = 0.005;
  double edge_sigma_floor_deg = 0.05;
  double point_sigma_floor_m = 0.01;
  std::size_t information_points = 4000;

  // Loop closure.
  bool loop_closure = true;
  int loop_candidates = 3;             // candidates verified per sweep: the best descriptor
                                       // matches, then the nearest in the estimate
  double loop_descriptor_max = 0.40;   // Scan-Context-like distance (0 same, 1 unrelated)
  double loop_search_radius_m = 5.0;   // also verify sweeps this close in the current estimate
  double loop_min_overlap = 0.45;      // a loop closure needs more overlap than a step
  double loop_gate_m = 1.5;            // and must agree with the estimate within this
  double loop_gate_fraction = 0.1;     //   plus this share of the path between the two sweeps
  double loop_gate_deg = 15.0;

  // Graph.
  double robust_scale = 3.0;          // Cauchy scale on the whitened residual norm
  double reject_chi2 = 22.46;         // 6 dof, 99.9 %: an edge beyond it (and beyond the
  double reject_min_m = 0.05;         //   absolute errors) is rejected and the graph
  double reject_min_deg = 0.5;        //   optimised again
  int max_rejection_rounds = 4;
  // Test hook: extra loop-closure edges (from, to, T_from_to) put into the graph as if they
  // had been verified, to show that a false one is rejected or harmless.
  struct InjectedEdge {
    int from = 0;
    int to = 0;
    Eigen::Isometry3d T_from_to = Eigen::Isometry3d::Identity();
  };
  std::vector<InjectedEdge> inject_loop_closures;
};

enum class EdgeKind { kSequential, kWindow, kLoop, kOdometry, kInjected };
enum class Verdict { kOk, kResolved, kFlagged };
[[nodiscard]] const char* edge_kind_name(EdgeKind k);
[[nodiscard]] const char* verdict_name(Verdict v);

// The evidence behind one pairwise constraint.
struct PairEvidence {
  double overlap = 0.0;        // share of source points with a target point within 0.1 m
  double inlier_rmse_m = 0.0;
  double score = 0.0;          // the chosen hypothesis' point score
  double alias_score = 0.0;    // the best hypothesis far from it (0: none found)
  double ambiguity = 0.0;      // alias_score / score
  Eigen::Isometry3d T_alias = Eigen::Isometry3d::Identity();
  std::size_t hypotheses = 0;  // distinct basins scored
  Vector6d sigma = Vector6d::Zero();  // standard deviations along the eigen-directions of the
                                      // pair's information, ascending information (m, rad)
  Vector6d weakest_direction = Vector6d::Zero();  // the eigenvector of the smallest
  std::size_t information_points = 0;
  double prior_sigmas = -1.0;       // Mahalanobis distance of the choice from the prior
  double alias_prior_sigmas = -1.0;  // ... of the alias (when ambiguous)
  std::string ranked_by;            // "odometry", "motion" or "" (no prior)
  // Free space, both ways (ws/visibility.hpp): the chosen hypothesis' points in the other
  // sweep's free space (share of the points tested), and how many hypotheses that test ruled out.
  bool weak = false;                // the weak-direction probe ran (scores are its points')
  Eigen::Vector3d weak_direction = Eigen::Vector3d::Zero();  // target frame
  std::size_t weak_points = 0;      // the fewer of the two sweeps' points along it
  double violations = 0.0;
  std::size_t visibility_tested = 0;
  std::size_t contradicted = 0;
};

struct GraphEdge {
  int from = 0;  // the target sweep: T_from_to maps points of `to` into `from`
  int to = 0;
  EdgeKind kind = EdgeKind::kSequential;
  Verdict verdict = Verdict::kOk;
  std::vector<std::string> flags;  // "ambiguous", "degenerate", "low_overlap", "not_converged",
                                   // "sees_through", "disagrees_with_odometry",
                                   // "unconfirmed" (a window edge, blind to the sequential
                                   // edge's choice it would overrule)
  Eigen::Isometry3d T_from_to = Eigen::Isometry3d::Identity();
  Matrix6d information = Matrix6d::Zero();  // of the graph's residual (left perturbation in `from`)
  PairEvidence evidence;
  RegistrationResult registration;  // empty for odometry edges
  bool in_graph = false;            // used by the optimisation
  bool rejected = false;            // taken out by the graph (or never let in: reason)
  std::string rejected_reason;
  double residual_m = 0.0;          // after optimisation: the edge against the poses
  double residual_deg = 0.0;
  double chi2 = 0.0;
};

struct LoopCandidate {
  int from = 0;
  int to = 0;
  double descriptor_distance = 1.0;
  double estimate_distance_m = 0.0;
  bool verified = false;
  std::string outcome;  // accepted, or why not
};

struct PoseStatus {
  bool placed = false;
  bool flagged = false;
  std::vector<std::string> reasons;
  Vector6d sigma = Vector6d::Zero();  // standard deviations of the pose (x y z m, rx ry rz rad)
  int edges = 0;                       // edges in the graph touching the pose
};

struct MapGraph {
  std::vector<Eigen::Isometry3d> T_map_base;   // per sweep (identity where not placed)
  std::vector<Eigen::Isometry3d> T_map_chain;  // the chained estimate before the graph
  std::vector<PoseStatus> poses;
  std::vector<GraphEdge> edges;                // every edge, in graph or rejected
  std::vector<LoopCandidate> loop_candidates;
  bool optimised = false;
  std::string solver_summary;
  int solver_iterations = 0;
  double cost_initial = 0.0;
  double cost_final = 0.0;
  bool odometry = false;
  std::vector<std::string> problems;  // what the caller should tell the user

  // A consecutive pair (k-1, k) is flagged when its sequential edge is flagged or
  // rejected, or when either pose is flagged or not placed.
  [[nodiscard]] bool pair_flagged(std::size_t k) const;
  [[nodiscard]] std::size_t flagged_poses() const;
  [[nodiscard]] std::size_t placed_poses() const;
  [[nodiscard]] std::size_t count(EdgeKind kind, bool in_graph_only) const;
};

// Progress callback: (stage, done, total). The stages come in order, "register" (called
// with done = 0 before any work), "loops" (when loop closure runs) and "graph"; a caller
// times each stage from its first call to the next stage's.
using MappingProgress = void (*)(void* user, const char* stage, std::size_t done, std::size_t total);

// clouds: each sweep in its own base frame (the robot at the sweep's reference tilt).
// odometry: empty, or one reading per sweep (nullopt where none covers the sweep).
[[nodiscard]] MapGraph build_map_graph(const std::vector<Cloud>& clouds,
                                       const std::vector<std::optional<OdometryPose>>& odometry,
                                       const MappingOptions& opt = {},
                                       MappingProgress progress = nullptr, void* user = nullptr);

// The rule for a good window edge k-j -> k that disagrees with the flagged sequential edge
// k-1 -> k it would overrule (exposed for tests): the window pair must see the sequential
// edge's choice, that is under that choice it scores at least `min_overlap_to_use`
// (`score_under_choice`), or free space contradicts that choice (at least
// `contradiction_min_points` of `under_choice` in the other sweep's free space, and a share
// above the window result's own `window_violations` by more than `contradiction_margin`).
// A window pair that does neither does not overlap at the sequential choice (a corner
// between the sweeps); its good result is an alias that nothing competed with, so it does
// not place the sweep and is flagged "unconfirmed".
[[nodiscard]] bool window_sees_sequential_choice(double score_under_choice,
                                                 const VisibilityCheck& under_choice,
                                                 double window_violations,
                                                 const MappingOptions& opt);

// The place-recognition descriptor of a sweep in its base frame: a polar grid (rings of
// range x sectors of bearing) of the highest point above the lowest, in the spirit of Scan
// Context (Kim and Kim, IROS 2018), and its rotation-invariant ring key.
struct PlaceDescriptor {
  int rings = 20;
  int sectors = 60;
  double max_range_m = 20.0;
  std::vector<float> cells;  // rings x sectors, row-major by ring; 0 = empty
  std::vector<float> ring_key;
};
[[nodiscard]] PlaceDescriptor place_descriptor(const Cloud& cloud_base, int rings = 20,
                                               int sectors = 60, double max_range_m = 20.0);
// Distance (0 identical .. 1 unrelated) at the best sector shift; `yaw_rad` gets the shift's
// rotation (of b's frame relative to a's).
[[nodiscard]] double place_distance(const PlaceDescriptor& a, const PlaceDescriptor& b,
                                    double* yaw_rad = nullptr);

// The pose graph alone (exposed for tests): poses initialised from T_init, edges with
// information, the first pose fixed, Cauchy loss on every edge. Returns the optimised poses
// and fills each edge's residual and chi2; covariance per pose into sigma when asked.
struct PoseGraphResult {
  std::vector<Eigen::Isometry3d> T;
  std::vector<Vector6d> sigma;  // empty when not computed or not computable
  bool converged = false;
  int iterations = 0;
  double cost_initial = 0.0;
  double cost_final = 0.0;
  std::string summary;
};
// smooth_information (optional): a smooth-motion term on every three consecutive poses
// (the step k-1 -> k against the step k-2 -> k-1) with that information, under the same loss:
// what holds a direction that no edge observes.
[[nodiscard]] PoseGraphResult optimise_pose_graph(const std::vector<Eigen::Isometry3d>& T_init,
                                                  std::vector<GraphEdge>& edges,
                                                  double robust_scale, bool covariance,
                                                  const Matrix6d* smooth_information = nullptr);

// The edge's error against poses: E = (T_from^-1 T_to) T_from_to^-1 as [dt, dw] (metres,
// radians; left perturbation in `from`).
[[nodiscard]] Vector6d edge_error(const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to,
                                  const Eigen::Isometry3d& T_from_to);

// map.json's graph section: `"graph": {...}` written as the next key of an open object.
// sweep_ids: the log's sweep id of each pose (index order).
void write_graph_json(JsonWriter& j, const MapGraph& g, const std::vector<int>& sweep_ids);

// The graph as lines of text for drawing it (the report reads DIR/graph.tsv):
//   pose INDEX SWEEP X Y Z PLACED FLAGGED [REASON; REASON...]     (map frame, metres)
//   edge KIND VERDICT IN_GRAPH REJECTED FROM TO                  (pose indices)
[[nodiscard]] std::string graph_tsv(const MapGraph& g, const std::vector<int>& sweep_ids);

}  // namespace lasercam::ws

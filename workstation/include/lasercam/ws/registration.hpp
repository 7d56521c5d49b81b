// Registration of two sweeps: plane-based egomotion (Viejo and Cazorla, IROS 2007) and a
// point-to-plane ICP refinement, both pure functions over Clouds and Eigen types.
//
//   T_target_source = register_pair(source, target).T_target_source
//   p_target = T_target_source * p_source
//
// Planes: patches of both clouds are matched (compatible normals, offsets and overlapping
// extents under a motion hypothesis); hypotheses come from the prior (previous motion) and,
// when the prior does not explain the planes, from every consistent triplet of non-parallel
// planes (pairs in a corridor), scored by the matched planes' support. The motion is closed
// form: rotation from the matched normals (SVD), translation from the plane offsets (least
// squares). Directions the planes leave unconstrained are reported and left to the ICP.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/planes.hpp"

namespace lasercam::ws {

enum class RegistrationMethod { kPlanes, kIcp, kPlanesIcp };

[[nodiscard]] const char* method_name(RegistrationMethod m);
[[nodiscard]] std::optional<RegistrationMethod> parse_method(const std::string& s);

struct PlaneMatchOptions {
  double max_normal_angle_deg = 8.0;   // matched normals after the hypothesis
  double max_offset_m = 0.25;          // matched offsets after the hypothesis
  double overlap_margin_m = 0.5;       // extents must overlap within this margin
  double triplet_angle_tol_deg = 4.0;  // angle between two normals kept by a rotation
  double min_pair_angle_deg = 25.0;    // "non-parallel": normals at least this far apart
  double max_rotation_deg = 180.0;     // hypotheses rotating more are discarded
  double max_translation_m = 1e9;      // hypotheses translating more are discarded
  std::size_t max_planes = 12;         // largest planes used to make hypotheses
  std::size_t max_hypotheses = 50000;  // in all
  std::size_t hypotheses_per_rotation = 1500;  // exhaustive below, random draws above
  std::size_t score_planes = 32;       // largest source planes that score a hypothesis
  double degenerate_ratio = 0.02;      // eigenvalue / largest below it: unconstrained
  int refine_rounds = 4;               // re-match and re-solve with the best hypothesis
  double prior_accept_fraction = 0.5;  // the prior is taken, without a search, when it matches
                                       // this fraction of the smaller cloud's plane area
  std::size_t alternatives = 6;        // runner-up hypotheses returned for verification
  // The search's constants (register_planes, its numbered steps).
  double alternative_distinct_m = 0.2;    // runners-up nearer than this in translation ...
  double alternative_distinct_deg = 2.0;  // ... and this in rotation are one (the better kept)
  std::size_t max_rotations = 12;      // step 2: the best rotations searched for translations
  double small_motion_bias = 0.05;     // scores x (1 - this x angle / pi): of equal scores
                                       // (symmetric rooms), the smaller rotation wins
  double good_enough_fraction = 0.97;  // step 3: a rotation's search stops at this share of
                                       // its score (the bound of its hypotheses' scores)
  std::uint32_t draw_seed = 12345;     // step 3: the random triplet draws (deterministic)
  double refine_angle_floor_deg = 2.0;  // step 4: the rounds halve the normal and offset
  double refine_offset_floor_m = 0.05;  // gates down to these
};

struct IcpOptions {
  double cell_m = 0.3;                 // target hash cell = largest correspondence distance
  double target_spacing_m = -1.0;      // target downsampling; < 0: cell / 4; 0: every point
  double source_voxel_m = 0.1;         // source downsampling (each voxel's centroid)
  double min_correspondence_m = 0.05;  // floor of the shrinking correspondence gate
  int max_iterations = 30;
  double converge_rotation_rad = 2e-5;
  double converge_translation_m = 2e-5;
  std::size_t max_source_points = 8000;
  int threads = 0;                     // 0 = all cores
  // Degeneracy: translation directions whose information is below this share of the
  // strongest are not updated (solution remapping, Zhang, Kaess and Singh, ICRA 2016): in a
  // corridor, noise and the sweeps' edges otherwise slide the result along it. 0: off.
  double freeze_ratio = 0.0;
};

struct RegistrationOptions {
  RegistrationMethod method = RegistrationMethod::kPlanesIcp;
  PlaneOptions planes;
  PlaneMatchOptions match;
  IcpOptions icp;              // the fine stage (after planes, or after the coarse stage)
  double coarse_cell_m = 1.0;  // icp alone, or planes left a direction free: a coarse stage
  // planes+icp: the planes' matches as terms of the fine ICP (IcpPlaneTerms), so that the
  // points refine what the planes leave free without pulling what the planes hold (the
  // points alone tilt some pairs by 0.2-0.8 degree). Off until the map graph's silent
  // failure with it is traced (docs/registration.md, "Planes in the ICP").
  bool plane_terms = false;
  double inlier_distance_m = 0.1;  // for the reported inlier RMSE and overlap
  bool measure = true;             // compute them (a full nearest-neighbour pass)
  // The planes took the prior without a search and then lost it, and under the prior (and
  // the planes' starts) fewer than this share of source points land within 10 cm of the
  // target: the prior is contradicted, and the planes search from nothing beside it.
  double prior_contradicted_overlap = 0.1;
};

struct PlaneMatch {
  int source = -1;
  int target = -1;
  double weight = 0.0;
};

struct RegistrationResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  std::string method;
  std::string message;  // why it did not converge, or what was done

  // Planes.
  std::size_t planes_source = 0;
  std::size_t planes_target = 0;
  std::size_t planes_matched = 0;
  std::size_t hypotheses = 0;
  bool used_prior = false;             // the prior explained the planes
  double plane_rms_angle_deg = 0.0;    // matched normals after the solution
  double plane_rms_offset_m = 0.0;     // matched offsets after the solution
  bool degenerate = false;             // some direction unconstrained by the planes
  std::vector<Eigen::Vector3d> unconstrained_translation;  // unit directions (target frame)
  std::vector<Eigen::Vector3d> unconstrained_rotation;     // unit rotation axes
  Eigen::Vector3d translation_eigenvalues = Eigen::Vector3d::Zero();  // normalised, ascending
  std::vector<PlaneMatch> matches;
  // Distinct runner-up hypotheses (before refinement), best first. register_pair checks them
  // and the prior against the points: in a corridor, planes can score a wrong shift along it
  // as high as the true one.
  std::vector<Eigen::Isometry3d> alternatives;
  bool verified_by_points = false;     // the points chose another start than the planes' best

  // ICP.
  int iterations = 0;
  std::size_t icp_source_points = 0;
  std::size_t icp_inliers = 0;
  double icp_rmse_m = 0.0;  // point-to-plane, inliers, last iteration

  // Final, on the full clouds: nearest-neighbour distance of the source points under
  // the result, within inlier_distance_m.
  double inlier_distance_m = 0.0;
  double inlier_rmse_m = 0.0;
  double overlap = 0.0;  // fraction of source points with a target neighbour within it

  double seconds_planes = 0.0;
  double seconds_icp = 0.0;
};

// Plane-based motion from already extracted patches (no points needed).
[[nodiscard]] RegistrationResult register_planes(
    const std::vector<PlanePatch>& source, const std::vector<PlanePatch>& target,
    const std::optional<Eigen::Isometry3d>& prior, const PlaneMatchOptions& opt = {});

// The closed form: rotation from matched normals (SVD), translation from offsets (least
// squares; directions with no constraint keep t_fallback's component). Exposed for tests.
struct PlaneMotion {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> unconstrained_translation;
  std::vector<Eigen::Vector3d> unconstrained_rotation;
  Eigen::Vector3d translation_eigenvalues = Eigen::Vector3d::Zero();
};
[[nodiscard]] PlaneMotion solve_plane_motion(const std::vector<PlanePatch>& source,
                                             const std::vector<PlanePatch>& target,
                                             const std::vector<PlaneMatch>& matches,
                                             const Eigen::Vector3d& t_fallback,
                                             double degenerate_ratio = 0.02);
// The matches that agree with the motion T (source -> target): normal angle and offset
// within 3 x their median over the matches, and at least 0.5 degree and 3 cm (what a correct
// match of real plane fits shows). The closed form's trimming; the ICP's plane terms too.
[[nodiscard]] std::vector<PlaneMatch> agreeing_matches(const std::vector<PlanePatch>& source,
                                                       const std::vector<PlanePatch>& target,
                                                       const std::vector<PlaneMatch>& matches,
                                                       const Eigen::Isometry3d& T);

// A prepared target: points, normals and a voxel hash map for nearest neighbours. Built once
// per sweep, reused when the sweep becomes the next pair's target.
class IcpTarget {
 public:
  // Finite points with a normal (every finite point when normals is empty: for distances
  // only), thinned to the centroid of each spacing_m voxel (< 0: cell_m / 4; 0: all points)
  // with the mean of its points' normals, hashed in cells of cell_m: a nearest-neighbour
  // query is exact up to cell_m.
  IcpTarget(const Cloud& cloud, const std::vector<Eigen::Vector3f>& normals, double cell_m,
            double spacing_m = -1.0);
  ~IcpTarget();
  IcpTarget(IcpTarget&&) noexcept;
  IcpTarget& operator=(IcpTarget&&) noexcept;
  IcpTarget(const IcpTarget&) = delete;
  IcpTarget& operator=(const IcpTarget&) = delete;

  // Nearest target point within max_m of q: index, or -1.
  [[nodiscard]] int nearest(const Eigen::Vector3f& q, float max_m, float* dist2 = nullptr) const;
  [[nodiscard]] const Eigen::Vector3f& point(int i) const;
  [[nodiscard]] const Eigen::Vector3f& normal(int i) const;
  [[nodiscard]] double cell_m() const;
  [[nodiscard]] std::size_t size() const;

 private:
  struct Impl;
  Impl* impl_;
};

// Point-to-plane ICP of source onto target from T_init.
[[nodiscard]] RegistrationResult refine_icp(const Cloud& source, const IcpTarget& target,
                                            const Eigen::Isometry3d& T_init,
                                            const IcpOptions& opt = {});
// The source points the ICP uses: the first point of each opt.source_voxel_m voxel (every
// finite point when 0), then an even stride down to opt.max_source_points (0: no cap).
[[nodiscard]] std::vector<Eigen::Vector3f> icp_source_points(const Cloud& source, const IcpOptions& opt);
// Planes matched between the source and the target (the planes stage's result) as terms of
// the fine ICP: every point of each matched source patch as a point-to-plane residual on its
// target plane, in closed form from the patch's count, centroid and covariance, weighted by
// the two fits' RMS (at least sigma_floor_m) against the points' own residuals.
struct IcpPlaneTerms {
  const std::vector<PlanePatch>* source = nullptr;
  const std::vector<PlanePatch>* target = nullptr;
  std::vector<PlaneMatch> matches;
  double sigma_floor_m = 0.005;
};

// The plane terms at a motion T: every source plane's match under T (the planes' own
// matching gates), kept where it agrees with T (agreeing_matches). For a start that the
// planes' search did not give (a prior, a runner-up, an alias): the floor and the ceiling,
// which seldom overlap between two sweeps of a turn but are one plane in both, hold z, roll
// and pitch that the points alone leave weak.
[[nodiscard]] IcpPlaneTerms plane_terms_at(const std::vector<PlanePatch>& source,
                                           const std::vector<PlanePatch>& target,
                                           const Eigen::Isometry3d& T, const PlaneMatchOptions& opt);
// The ICP of a cloud (downsampled as refine_icp above) with the planes' terms (or nullptr).
[[nodiscard]] RegistrationResult refine_icp(const Cloud& source, const IcpTarget& target,
                                            const Eigen::Isometry3d& T_init, const IcpOptions& opt,
                                            const IcpPlaneTerms* planes);
// The same ICP on source points already chosen (icp_source_points; opt's downsampling
// unused), with the planes' terms when given.
[[nodiscard]] RegistrationResult refine_icp(const std::vector<Eigen::Vector3f>& source_points,
                                            const IcpTarget& target, const Eigen::Isometry3d& T_init,
                                            const IcpOptions& opt = {},
                                            const IcpPlaneTerms* planes = nullptr);

// Inlier RMSE and overlap of source under T against target (nearest neighbours, point to
// point; build the target with spacing 0 and cell >= inlier_distance_m).
void measure_alignment(const Cloud& source, const IcpTarget& target, const Eigen::Isometry3d& T,
                       double inlier_distance_m, RegistrationResult& out);

// A cloud with what registration derives from it (patches, normals, the ICP targets),
// computed once and on demand: a sweep is the source of some pairs and the target of others.
// Holds a reference to the cloud, which must outlive it.
class PreparedCloud {
 public:
  PreparedCloud(const Cloud& cloud, const RegistrationOptions& opt);
  ~PreparedCloud();
  PreparedCloud(PreparedCloud&&) noexcept;
  PreparedCloud& operator=(PreparedCloud&&) = delete;
  PreparedCloud(const PreparedCloud&) = delete;
  PreparedCloud& operator=(const PreparedCloud&) = delete;

  [[nodiscard]] const Cloud& cloud() const { return cloud_; }
  [[nodiscard]] const RegistrationOptions& options() const { return opt_; }
  // threads > 0: the normals on that many threads instead of the options' (when computed now).
  const PlaneExtraction& planes(int threads = 0);
  const std::vector<Eigen::Vector3f>& normals();
  const IcpTarget& fine();    // cell opt.icp.cell_m, thinned
  const IcpTarget& coarse();  // cell opt.coarse_cell_m
  const IcpTarget& exact();   // every point, cell opt.inlier_distance_m (distances only)
  const std::vector<Eigen::Vector3f>& icp_points();  // icp_source_points(cloud, opt.icp)

 private:
  struct Derived;
  const Cloud& cloud_;
  RegistrationOptions opt_;
  std::unique_ptr<Derived> d_;
};

// The whole pair on prepared clouds (register_pair without the preparation).
[[nodiscard]] RegistrationResult register_prepared(PreparedCloud& source, PreparedCloud& target,
                                                   const std::optional<Eigen::Isometry3d>& prior,
                                                   const RegistrationOptions& opt);

// Share of an even sample of (at most `samples`) source points with a target point within
// gate_m under T: the points' vote for a hypothesis.
[[nodiscard]] double point_score(const Cloud& source, const IcpTarget& target,
                                 const Eigen::Isometry3d& T, double gate_m, std::size_t samples);

// Information matrix of the point-to-plane alignment of source onto target at T, over an
// even sample of at most max_points source points with a target point (and normal) within
// gate_m, each residual weighted 1 / sigma_m^2. Tangent order [dt, dw] of the left
// perturbation in the target frame (T' = exp([dt, dw]) T). `used` gets the points used.
// source_normals (optional, per source point, source frame; zero = none): the normal to use
// for that point instead of its target neighbour's (e.g. its planar patch's, less noisy).
using Matrix6d = Eigen::Matrix<double, 6, 6>;
[[nodiscard]] Matrix6d alignment_information(const Cloud& source, const IcpTarget& target,
                                             const Eigen::Isometry3d& T, double gate_m,
                                             double sigma_m, std::size_t max_points,
                                             std::size_t* used = nullptr,
                                             const std::vector<Eigen::Vector3f>* source_normals = nullptr);

// The whole pair: planes, ICP, or planes then ICP, with the options' method.
[[nodiscard]] RegistrationResult register_pair(const Cloud& source, const Cloud& target,
                                               const std::optional<Eigen::Isometry3d>& prior,
                                               const RegistrationOptions& opt = {});

// A sequence: pose k = T_first_k, chained pairwise with the previous motion as the prior.
struct SequenceResult {
  std::vector<Eigen::Isometry3d> T_first_k;
  std::vector<RegistrationResult> pairs;  // pairs[k-1]: cloud k onto cloud k-1
};
[[nodiscard]] SequenceResult register_sequence(const std::vector<Cloud>& clouds,
                                               const RegistrationOptions& opt = {});

// Diagnostics of one pair as a JSON object: into a writer (as a value: after a key, in an
// array or at the top), or as one compact line (no trailing newline). Non-finite numbers are
// null (JsonWriter).
class JsonWriter;
void write_json(JsonWriter& j, const RegistrationResult& r);
[[nodiscard]] std::string to_json(const RegistrationResult& r);

}  // namespace lasercam::ws

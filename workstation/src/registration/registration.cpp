// Pairs and sequences: planes, ICP (coarse then fine), or planes then fine ICP; diagnostics.
#include "lasercam/ws/registration.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <future>
#include <memory>
#include <sstream>

#include "core/parallel.hpp"  // thread_count
#include "lasercam/ws/json.hpp"

namespace lasercam::ws {

const char* method_name(RegistrationMethod m) {
  switch (m) {
    case RegistrationMethod::kPlanes: return "planes";
    case RegistrationMethod::kIcp: return "icp";
    case RegistrationMethod::kPlanesIcp: return "planes+icp";
  }
  return "?";
}

std::optional<RegistrationMethod> parse_method(const std::string& s) {
  if (s == "planes") return RegistrationMethod::kPlanes;
  if (s == "icp") return RegistrationMethod::kIcp;
  if (s == "planes+icp") return RegistrationMethod::kPlanesIcp;
  return std::nullopt;
}

namespace {

double since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

struct PreparedCloud::Derived {
  std::unique_ptr<PlaneExtraction> planes;
  std::vector<Eigen::Vector3f> normals;
  std::unique_ptr<IcpTarget> fine, coarse, exact;
  std::unique_ptr<std::vector<Eigen::Vector3f>> icp_points;
};

PreparedCloud::PreparedCloud(const Cloud& cloud, const RegistrationOptions& opt)
    : cloud_(cloud), opt_(opt), d_(std::make_unique<Derived>()) {}
PreparedCloud::~PreparedCloud() = default;
PreparedCloud::PreparedCloud(PreparedCloud&&) noexcept = default;

const PlaneExtraction& PreparedCloud::planes(int threads) {
  if (!d_->planes) {
    PlaneOptions po = opt_.planes;
    if (threads > 0) po.threads = threads;
    d_->planes = std::make_unique<PlaneExtraction>(extract_planes(cloud_, po));
  }
  return *d_->planes;
}
const std::vector<Eigen::Vector3f>& PreparedCloud::normals() {
  if (d_->planes) return d_->planes->normals;
  if (d_->normals.empty()) d_->normals = estimate_normals(cloud_, opt_.planes);
  return d_->normals;
}
const IcpTarget& PreparedCloud::fine() {
  if (!d_->fine)
    d_->fine = std::make_unique<IcpTarget>(cloud_, normals(), opt_.icp.cell_m, opt_.icp.target_spacing_m);
  return *d_->fine;
}
const IcpTarget& PreparedCloud::coarse() {
  if (!d_->coarse) d_->coarse = std::make_unique<IcpTarget>(cloud_, normals(), opt_.coarse_cell_m);
  return *d_->coarse;
}
const IcpTarget& PreparedCloud::exact() {
  if (!d_->exact)
    d_->exact = std::make_unique<IcpTarget>(cloud_, std::vector<Eigen::Vector3f>{}, opt_.inlier_distance_m, 0.0);
  return *d_->exact;
}

const std::vector<Eigen::Vector3f>& PreparedCloud::icp_points() {
  if (!d_->icp_points)
    d_->icp_points = std::make_unique<std::vector<Eigen::Vector3f>>(icp_source_points(cloud_, opt_.icp));
  return *d_->icp_points;
}

double point_score(const Cloud& source, const IcpTarget& target, const Eigen::Isometry3d& T,
                   double gate_m, std::size_t samples) {
  if (source.empty()) return 0.0;
  const std::size_t step = std::max<std::size_t>(1, source.size() / std::max<std::size_t>(1, samples));
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  std::size_t hit = 0, n = 0;
  for (std::size_t i = 0; i < source.size(); i += step, ++n)
    if (target.nearest(R * source.xyz[i] + t, static_cast<float>(gate_m)) >= 0) ++hit;
  return static_cast<double>(hit) / static_cast<double>(n);
}

Matrix6d alignment_information(const Cloud& source, const IcpTarget& target, const Eigen::Isometry3d& T,
                               double gate_m, double sigma_m, std::size_t max_points, std::size_t* used,
                               const std::vector<Eigen::Vector3f>* source_normals) {
  Matrix6d H = Matrix6d::Zero();
  std::size_t n = 0;
  if (!source.empty()) {
    const std::size_t step = std::max<std::size_t>(1, source.size() / std::max<std::size_t>(1, max_points));
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    for (std::size_t i = 0; i < source.size(); i += step) {
      const Eigen::Vector3f q = R * source.xyz[i] + t;
      const int j = target.nearest(q, static_cast<float>(gate_m));
      if (j < 0) continue;
      Eigen::Vector3d nrm = target.normal(j).cast<double>();
      if (source_normals && i < source_normals->size() && (*source_normals)[i].squaredNorm() > 0.5)
        nrm = (R * (*source_normals)[i]).cast<double>();
      if (nrm.squaredNorm() < 0.5) continue;
      // r = n . (q - p_j); under q' = q + dw x q + dt: dr/dt = n, dr/dw = q x n.
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = nrm;
      J.tail<3>() = q.cast<double>().cross(nrm);
      H.noalias() += J * J.transpose();
      ++n;
    }
  }
  if (used) *used = n;
  return H / (sigma_m * sigma_m);
}

RegistrationResult register_prepared(PreparedCloud& src, PreparedCloud& tgt,
                                     const std::optional<Eigen::Isometry3d>& prior,
                                     const RegistrationOptions& opt) {
  RegistrationResult r;
  Eigen::Isometry3d init = prior.value_or(Eigen::Isometry3d::Identity());
  const bool use_planes = opt.method != RegistrationMethod::kIcp;
  const bool use_icp = opt.method != RegistrationMethod::kPlanes;
  if (use_planes) {
    const auto t0 = std::chrono::steady_clock::now();
    // The target's patches and fine ICP target on half the threads while the source's patches
    // take the other half: most of the extraction (growing, fitting) and the hash are serial.
    const int threads = detail::thread_count(opt.planes.threads);
    if (threads >= 2) {
      auto target_side = std::async(std::launch::async, [&tgt, threads] {
        tgt.planes(threads / 2);
        (void)tgt.fine();  // the point verification below needs it too
      });
      src.planes(threads - threads / 2);
      if (use_icp) (void)src.icp_points();
      target_side.get();
    }
    const auto& ps = src.planes().patches;
    const auto& pt = tgt.planes().patches;
    r = register_planes(ps, pt, prior, opt.match);
    // Verify with points: the planes' solution, its runners-up and the prior, by the share of
    // (a sample of) source points that land on the target. A better start found this way is
    // refined by the planes again, taken as the prior.
    std::vector<Eigen::Isometry3d> starts{r.T_target_source};
    for (const auto& a : r.alternatives) starts.push_back(a);
    if (prior) starts.push_back(*prior);
    std::vector<double> overlap(starts.size());
    const IcpTarget& fine = tgt.fine();
    const auto score_starts = [&](std::size_t first) {
      detail::parallel_chunks(starts.size() - first, 1, threads,
                              [&](std::size_t b, std::size_t e, int) {
                                for (std::size_t k = first + b; k < first + e; ++k)
                                  overlap[k] = point_score(src.cloud(), fine, starts[k], 0.1, 1500);
                              });
    };
    score_starts(0);
    // A prior that the planes took without a search, whose planes then do not hold (fewer
    // than three match once the gates close) and under which almost no source point lands on
    // the target (a change of step that constant motion does not know) is contradicted by the
    // points: the search from nothing joins the starts. A prior that the points merely rate
    // below an alias keeps the starts to itself: in a hall repeating at about the step, the
    // alias scores higher than the truth (docs/registration.md, "Scan-plane patches").
    const double prior_overlap = *std::max_element(overlap.begin(), overlap.end());
    if (prior && r.used_prior && !r.converged && prior_overlap < opt.prior_contradicted_overlap) {
      const RegistrationResult free = register_planes(ps, pt, std::nullopt, opt.match);
      r.hypotheses += free.hypotheses;
      const std::size_t first = starts.size();
      if (free.converged) starts.push_back(free.T_target_source);
      for (const auto& a : free.alternatives) starts.push_back(a);
      overlap.resize(starts.size());
      score_starts(first);
    }
    std::size_t best = 0;
    double best_overlap = -1.0;
    for (std::size_t k = 0; k < starts.size(); ++k) {
      const double ov = overlap[k];
      if (ov > best_overlap + 1e-9) {
        best_overlap = ov;
        best = k;
      }
    }
    if (best != 0) {
      PlaneMatchOptions mo = opt.match;
      mo.prior_accept_fraction = 0.0;
      const std::size_t hyp = r.hypotheses;
      r = register_planes(ps, pt, starts[best], mo);
      r.hypotheses += hyp;
      r.used_prior = false;
      r.verified_by_points = true;
    }
    r.seconds_planes = since(t0);
    if (r.converged) init = r.T_target_source;
  }
  r.method = method_name(opt.method);
  if (use_icp) {
    const auto t0 = std::chrono::steady_clock::now();
    const bool coarse = opt.method == RegistrationMethod::kIcp || !r.converged || r.degenerate;
    Eigen::Isometry3d T = init;
    int iterations = 0;
    if (coarse) {
      IcpOptions co = opt.icp;
      co.source_voxel_m = std::max(opt.icp.source_voxel_m, opt.coarse_cell_m / 5.0);
      co.min_correspondence_m = std::max(opt.icp.cell_m, opt.icp.min_correspondence_m);
      const RegistrationResult rc = refine_icp(src.cloud(), tgt.coarse(), T, co);
      iterations += rc.iterations;
      if (rc.icp_inliers >= 12) T = rc.T_target_source;
    }
    IcpPlaneTerms terms;
    if (opt.plane_terms && use_planes && r.converged) {
      terms.source = &src.planes().patches;
      terms.target = &tgt.planes().patches;
      // The matches that agree with the planes' solution: the search's gates still admit a
      // plane matched a degree or two off, which the closed form trims.
      terms.matches = agreeing_matches(*terms.source, *terms.target, r.matches, r.T_target_source);
    }
    const RegistrationResult rf = refine_icp(src.icp_points(), tgt.fine(), T, opt.icp, terms.source ? &terms : nullptr);
    iterations += rf.iterations;
    r.T_target_source = rf.T_target_source;
    r.iterations = iterations;
    r.icp_source_points = rf.icp_source_points;
    r.icp_inliers = rf.icp_inliers;
    r.icp_rmse_m = rf.icp_rmse_m;
    r.converged = rf.converged;
    r.message = use_planes ? (r.message + "; icp: " + rf.message) : rf.message;
    r.seconds_icp = since(t0);
  }
  if (opt.measure) measure_alignment(src.cloud(), tgt.exact(), r.T_target_source, opt.inlier_distance_m, r);
  return r;
}

RegistrationResult register_pair(const Cloud& source, const Cloud& target,
                                 const std::optional<Eigen::Isometry3d>& prior,
                                 const RegistrationOptions& opt) {
  PreparedCloud s(source, opt), t(target, opt);
  return register_prepared(s, t, prior, opt);
}

SequenceResult register_sequence(const std::vector<Cloud>& clouds, const RegistrationOptions& opt) {
  SequenceResult out;
  if (clouds.empty()) return out;
  out.T_first_k.push_back(Eigen::Isometry3d::Identity());
  std::unique_ptr<PreparedCloud> prev = std::make_unique<PreparedCloud>(clouds[0], opt);
  std::optional<Eigen::Isometry3d> prior;  // the previous motion (none for the first pair)
  for (std::size_t k = 1; k < clouds.size(); ++k) {
    auto cur = std::make_unique<PreparedCloud>(clouds[k], opt);
    RegistrationResult r = register_prepared(*cur, *prev, prior, opt);
    out.T_first_k.push_back(out.T_first_k.back() * r.T_target_source);
    prior = r.converged ? std::optional<Eigen::Isometry3d>(r.T_target_source) : std::nullopt;
    out.pairs.push_back(std::move(r));
    prev = std::move(cur);
  }
  return out;
}

void write_json(JsonWriter& j, const RegistrationResult& r) {
  const auto xyz = [&j](const Eigen::Vector3d& v) { j.begin_array().value(v.x()).value(v.y()).value(v.z()).end_array(); };
  const auto vecs = [&](const char* k, const std::vector<Eigen::Vector3d>& vs) {
    j.key(k).begin_array();
    for (const auto& v : vs) xyz(v);
    j.end_array();
  };
  j.begin_object();
  j.field("method", r.method).field("converged", r.converged).field("message", r.message);
  const Eigen::Matrix4d M = r.T_target_source.matrix();
  j.key("T_target_source").begin_array();
  for (int i = 0; i < 16; ++i) j.value(M(i / 4, i % 4));
  j.end_array();
  j.field("planes_source", r.planes_source).field("planes_target", r.planes_target);
  j.field("planes_matched", r.planes_matched).field("hypotheses", r.hypotheses);
  j.field("used_prior", r.used_prior);
  j.field("plane_rms_angle_deg", r.plane_rms_angle_deg).field("plane_rms_offset_m", r.plane_rms_offset_m);
  j.field("verified_by_points", r.verified_by_points).field("degenerate", r.degenerate);
  vecs("unconstrained_translation", r.unconstrained_translation);
  vecs("unconstrained_rotation", r.unconstrained_rotation);
  j.key("translation_eigenvalues");
  xyz(r.translation_eigenvalues);
  j.field("iterations", r.iterations).field("icp_source_points", r.icp_source_points);
  j.field("icp_inliers", r.icp_inliers).field("icp_rmse_m", r.icp_rmse_m);
  j.field("inlier_distance_m", r.inlier_distance_m).field("inlier_rmse_m", r.inlier_rmse_m);
  j.field("overlap", r.overlap).field("seconds_planes", r.seconds_planes).field("seconds_icp", r.seconds_icp);
  j.end_object();
}

std::string to_json(const RegistrationResult& r) {
  std::ostringstream o;
  JsonWriter j(o, false);
  write_json(j, r);
  std::string s = o.str();
  if (!s.empty() && s.back() == '\n') s.pop_back();  // the writer ends a top-level value with one
  return s;
}

}  // namespace lasercam::ws

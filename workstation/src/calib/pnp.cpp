// The full method: 3D reflector centroids to 2D blob centroids, paired by the robust search
// both methods share (pairing.hpp: P3P hypotheses from triples scored over every capture, PnP
// refined by nonlinear least squares over all captures together, outlier rejection); here the
// pose it gives, its held-out errors, residuals and warnings.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "pairing.hpp"

namespace lasercam::ws::calib {
namespace {

using detail::TargetView;
using Match = detail::Correspondence;  // reflector i to blob j

double rms(const std::vector<double>& e) {
  if (e.empty()) return -1.0;
  double s = 0;
  for (double x : e) s += x * x;
  return std::sqrt(s / static_cast<double>(e.size()));
}

// Step 3 of calibrate_pnp, the held-out error (docs/calibration.md): each capture predicted by
// a fit made on the other captures alone or, with one capture, each target by a fit on the
// rest. Each fold's fit starts as the full one does (assignment search, refinement, its own
// outlier rejection) and never sees the held-out data, nor anything the full fit decided with
// it. A held-out capture's targets are matched to its blobs by the fold's pose, as a new
// capture would be (mutual nearest within match_tolerance_px); a held-out target keeps its
// blob. The fold's outlier rule (above max(outlier_min_px, outlier_factor x the median of the
// fold's own residuals)) is then applied to the held-out targets too.
struct HeldOutErrors {
  std::vector<double> of_match;  // per match of the full fit; < 0 where not measured
  std::vector<double> within;    // the held-out errors within their fold's outlier rule
  std::vector<double> all;       // every held-out error
  int outliers = 0;              // all.size() - within.size()
};

HeldOutErrors held_out_errors(const std::vector<TargetView>& views, const std::vector<Match>& m, bool by_capture,
                              const CameraModel& camera, const Options& opts) {
  HeldOutErrors h;
  h.of_match.assign(m.size(), -1.0);
  const auto error_under = [&](const Isometry& T, const Match& k) -> double {
    const TargetView& v = views[static_cast<std::size_t>(k.capture)];
    const auto p = project(camera, T, v.P[static_cast<std::size_t>(k.i)]);
    return p ? (*p - v.px[static_cast<std::size_t>(k.j)]).norm() : -1.0;
  };
  // The fold's outlier threshold, from its own residuals on the data it was fitted to.
  const auto threshold = [&](const detail::Pairing& f) {
    std::vector<double> e;
    for (const Match& k : f.matches) e.push_back(std::max(0.0, error_under(f.T_camera_arm, k)));
    std::nth_element(e.begin(), e.begin() + static_cast<long>(e.size() / 2), e.end());
    return std::max(opts.outlier_min_px, opts.outlier_factor * e[e.size() / 2]);
  };
  const auto held = [&](double e, double limit) {
    h.all.push_back(e);
    if (e <= limit) h.within.push_back(e);
    else ++h.outliers;
  };
  if (by_capture) {
    for (std::size_t v = 0; v < views.size(); ++v) {
      if (views[v].P.empty() || views[v].n.empty()) continue;
      const detail::Pairing fold = detail::pair_targets(views, camera, opts, {static_cast<int>(v), -1, -1});
      if (!fold.ok()) continue;
      const double limit = threshold(fold);
      for (const Match& t : fold.held) {
        const double e = error_under(fold.T_camera_arm, t);
        if (e < 0) continue;
        held(e, limit);
        for (std::size_t k = 0; k < m.size(); ++k) {
          if (m[k].capture == t.capture && m[k].i == t.i && m[k].j == t.j) h.of_match[k] = e;
        }
      }
    }
  } else {
    for (std::size_t k = 0; k < m.size(); ++k) {
      const detail::Pairing fold = detail::pair_targets(views, camera, opts, {m[k].capture, m[k].i, m[k].j});
      if (!fold.ok()) continue;
      h.of_match[k] = error_under(fold.T_camera_arm, m[k]);
      if (h.of_match[k] >= 0) held(h.of_match[k], threshold(fold));
    }
  }
  return h;
}

// Step 4 of calibrate_pnp: the full fit's matches as residuals under its pose.
std::vector<Residual> residuals_of(const std::vector<TargetView>& views, const std::vector<Match>& m,
                                   const std::vector<double>& heldout, const CameraModel& camera,
                                   const Isometry& T_camera_arm) {
  std::vector<Residual> out;
  for (std::size_t k = 0; k < m.size(); ++k) {
    Residual r;
    r.capture = m[k].capture;
    r.reflector = m[k].i;
    r.blob = m[k].j;
    r.point_arm = views[static_cast<std::size_t>(r.capture)].P[static_cast<std::size_t>(r.reflector)];
    r.observed_px = views[static_cast<std::size_t>(r.capture)].px[static_cast<std::size_t>(r.blob)];
    r.predicted_px = project(camera, T_camera_arm, r.point_arm).value_or(Eigen::Vector2d(-1, -1));
    r.heldout_px = heldout[k];
    out.push_back(r);
  }
  return out;
}

// Step 5 of calibrate_pnp: warnings about weak geometry, from the solution's residuals.
void warn_weak_geometry(Solution& sol, std::size_t n_captures_used, const Eigen::Vector3d& spread_m,
                        int n_blobs, const CameraModel& camera, const Options& opts) {
  const std::size_t n = sol.residuals.size();
  if (n_captures_used == 1) {
    sol.warnings.push_back("one capture only: take 3 or more from different robot poses, so that "
                           "the held-out error checks the calibration on unseen targets");
  }
  if (static_cast<int>(n) < opts.recommended_targets) {
    sol.warnings.push_back("few targets (" + std::to_string(n) + " matched): use " +
                           std::to_string(opts.recommended_targets) + " or more");
  }
  Eigen::Vector2d lo(1e18, 1e18), hi(-1e18, -1e18);
  for (const Residual& r : sol.residuals) {
    lo = lo.cwiseMin(r.observed_px);
    hi = hi.cwiseMax(r.observed_px);
  }
  const Eigen::Vector2d ext = hi - lo;
  if (ext.x() < opts.min_spread_frac * camera.width || ext.y() < opts.min_spread_frac * camera.height) {
    sol.warnings.push_back("small spread: the matched targets cover " +
                           std::to_string(static_cast<int>(100 * ext.x() / camera.width)) + "% x " +
                           std::to_string(static_cast<int>(100 * ext.y() / camera.height)) +
                           "% of the image; spread them to the edges of the view");
  }
  if (spread_m(1) < opts.min_spread_ratio * spread_m(0)) {
    sol.warnings.push_back("near-collinear targets: place them off a single line");
  }
  if (sol.calibration.heldout_rms_px < 0) {
    sol.warnings.push_back("no held-out error could be measured (too few targets)");
  }
  const int unmatched = n_blobs - static_cast<int>(n);
  if (unmatched > 0) {
    sol.warnings.push_back(std::to_string(unmatched) + " camera blob(s) matched no reflector "
                           "(outside the sweep, occluded, or not a target)");
  }
}

}  // namespace

// 1. detect the targets in every capture; 2. fit T_camera_arm to all captures together
// (assignment search, refinement, outlier rejection); 3. the held-out error; 4. the residuals
// and the calibration; 5. warnings about weak geometry.
Solution calibrate_pnp(const std::vector<Capture>& captures, const CameraModel& camera, const Options& opts) {
  Solution sol;
  sol.method = "pnp";
  // 1. Detection (shared with the homography).
  detail::Detections detected = detail::detect_all(captures, &camera, opts, false);
  sol.captures = std::move(detected.findings);
  const std::vector<TargetView>& views = detected.views;
  const int nP_total = detected.reflectors, nq_total = detected.blobs;
  if (!detail::has_intrinsics(camera)) {
    sol.failure = Failure::kNoTargets;
    sol.error = "the pnp method needs the camera intrinsics (a camera model with K and the image size)";
    return sol;
  }
  if (nP_total == 0 || nq_total == 0) {
    sol.failure = Failure::kNoTargets;
    sol.error = "no targets found: " + std::to_string(nP_total) + " reflector clusters in the sweeps, " +
                std::to_string(nq_total) + " target blobs in the camera images (check that the "
                "reflectors are in both views, the HSV thresholds and the reflectivity threshold)";
    return sol;
  }
  // 2. The full fit: the pairing (shared with the homography) and the pose it was found with.
  const detail::Pairing full = detail::pair_targets(views, camera, opts);
  if (full.failure == Failure::kTooFewMatched) {
    sol.failure = Failure::kTooFewMatched;
    sol.error = "only " + std::to_string(full.matches.size()) + " targets matched between the sweeps (" +
                std::to_string(nP_total) + " reflectors) and the images (" + std::to_string(nq_total) +
                " blobs), at least 4 are needed: place 6 or more targets visible to both the laser "
                "and the camera, spread over the camera's view at different depths";
    return sol;
  }
  if (full.failure != Failure::kNone) {
    sol.failure = full.failure;
    sol.error = full.error;
    return sol;
  }
  const std::vector<Match>& m = full.matches;
  for (const auto& o : full.rejected) {
    char buf[200];
    std::snprintf(buf, sizeof buf, "%s: reflector %d / blob %d rejected as an outlier (%.1f px, median %.2f px)",
                  sol.captures[static_cast<std::size_t>(o.match.capture)].label.c_str(), o.match.i, o.match.j,
                  o.error_px, o.median_px);
    sol.warnings.push_back(std::string(buf) + " (partly hidden from one sensor, or cut?)");
  }

  // 3. Held out: by capture when the matches come from two captures or more, else by target.
  std::vector<int> caps_used;
  for (const Match& k : m) {
    if (std::find(caps_used.begin(), caps_used.end(), k.capture) == caps_used.end()) caps_used.push_back(k.capture);
  }
  const HeldOutErrors h = held_out_errors(views, m, caps_used.size() >= 2, camera, opts);
  sol.heldout.outliers = h.outliers;
  sol.heldout.n = static_cast<int>(h.all.size());
  sol.heldout.all_rms_px = rms(h.all);
  if (sol.heldout.outliers > 0) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "%d of %d held-out targets beyond their fold's outlier rule, left out of the held-out "
                  "error (%.2f px with them)",
                  sol.heldout.outliers, sol.heldout.n, sol.heldout.all_rms_px);
    sol.warnings.emplace_back(buf);
  }

  // 4. The residuals and the calibration.
  sol.residuals = residuals_of(views, m, h.of_match, camera, full.T_camera_arm);
  std::vector<double> err;
  for (const Residual& r : sol.residuals) err.push_back(r.error_px());
  Calibration& cal = sol.calibration;
  cal.camera = camera;
  cal.T_camera_arm = full.T_camera_arm;
  cal.method = CalibrationMethod::kPnp;
  cal.n_correspondences = static_cast<int>(m.size());
  cal.rms_px = rms(err);
  cal.heldout_rms_px = rms(h.within);

  // 5. Weak geometry.
  warn_weak_geometry(sol, caps_used.size(), full.spread, nq_total, camera, opts);
  return sol;
}

}  // namespace lasercam::ws::calib

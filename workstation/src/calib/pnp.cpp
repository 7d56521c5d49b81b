// The full method: 3D reflector centroids to 2D blob centroids, correspondences by a robust
// search over assignments (P3P hypotheses from triples, scored over every capture), then PnP
// refined by nonlinear least squares over all captures together, with held-out errors.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "cv_util.hpp"
#include "matching.hpp"

namespace lasercam::ws::calib {
namespace {

struct View {
  std::vector<Eigen::Vector3d> P;   // reflector centroids, arm frame
  std::vector<Eigen::Vector2d> px;  // blob centroids, distorted pixels
  std::vector<Eigen::Vector2d> n;   // blob centroids, undistorted normalised
};

using Match = detail::Correspondence;  // reflector i to blob j

Isometry from_rt(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix3d Re;
  Eigen::Vector3d te;
  cv::cv2eigen(R, Re);
  for (int k = 0; k < 3; ++k) te(k) = tvec.at<double>(k);
  return make_transform(Re, te);
}

void to_rt(const Isometry& T, cv::Mat& rvec, cv::Mat& tvec) {
  cv::Mat R;
  const Eigen::Matrix3d Re = T.linear();
  cv::eigen2cv(Re, R);
  cv::Rodrigues(R, rvec);
  tvec = (cv::Mat_<double>(3, 1) << T.translation().x(), T.translation().y(), T.translation().z());
}

// Matches of every capture's reflectors to its blobs under pose T (normalised coordinates).
std::vector<Match> associate(const std::vector<View>& views, const Isometry& T, double tol_n,
                             double* cost = nullptr) {
  std::vector<Match> out;
  double c = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    std::vector<Eigen::Vector2d> pred(views[v].P.size());
    std::vector<bool> valid(views[v].P.size(), false);
    for (std::size_t i = 0; i < views[v].P.size(); ++i) {
      const Eigen::Vector3d pc = T * views[v].P[i];
      if (pc.z() > 0.05) {
        pred[i] = pc.hnormalized();
        valid[i] = true;
      }
    }
    for (const auto& [i, j] : detail::mutual_nearest(pred, valid, views[v].n, tol_n)) {
      out.push_back({static_cast<int>(v), i, j});
      c += (pred[static_cast<std::size_t>(i)] - views[v].n[static_cast<std::size_t>(j)]).norm();
    }
  }
  if (cost) *cost = c;
  return out;
}

// PnP (Levenberg-Marquardt on the reprojection error in pixels) from an initial pose.
Isometry refine(const std::vector<View>& views, const std::vector<Match>& m, const CameraModel& cam,
                const Isometry& T0) {
  std::vector<cv::Point3d> obj;
  std::vector<cv::Point2d> img;
  for (const Match& k : m) {
    const auto& P = views[static_cast<std::size_t>(k.capture)].P[static_cast<std::size_t>(k.i)];
    const auto& q = views[static_cast<std::size_t>(k.capture)].px[static_cast<std::size_t>(k.j)];
    obj.emplace_back(P.x(), P.y(), P.z());
    img.emplace_back(q.x(), q.y());
  }
  if (obj.size() < 4) return T0;
  cv::Mat rvec, tvec;
  to_rt(T0, rvec, tvec);
  cv::solvePnPRefineLM(obj, img, detail::camera_matrix(cam), detail::distortion(cam), rvec, tvec,
                       cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  return from_rt(rvec, tvec);
}

// Singular values of the centred point set, descending.
Eigen::Vector3d spread(const std::vector<Eigen::Vector3d>& pts) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(std::max<std::size_t>(pts.size(), 1));
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 3);
  for (std::size_t i = 0; i < pts.size(); ++i) A.row(static_cast<Eigen::Index>(i)) = (pts[i] - c).transpose();
  return Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues();
}

// The robust search: P3P on every triple of reflectors and every ordered triple of blobs of a
// seed capture; the hypothesis that matches the most targets over all captures wins.
std::optional<Isometry> search(const std::vector<View>& views, int seed, const Options& opts,
                               double tol_n, int* best_count) {
  const View& s = views[static_cast<std::size_t>(seed)];
  const int nP = std::min<int>(static_cast<int>(s.P.size()), opts.max_targets_per_capture);
  const int nq = std::min<int>(static_cast<int>(s.n.size()), opts.max_targets_per_capture);
  int possible = 0;
  for (const View& v : views) possible += static_cast<int>(std::min(v.P.size(), v.n.size()));
  std::optional<Isometry> best;
  int best_n = 0;
  double best_cost = std::numeric_limits<double>::infinity();
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  for (int a = 0; a < nP; ++a) {
    for (int b = a + 1; b < nP; ++b) {
      for (int c = b + 1; c < nP; ++c) {
        const std::vector<cv::Point3d> obj{{s.P[a].x(), s.P[a].y(), s.P[a].z()},
                                           {s.P[b].x(), s.P[b].y(), s.P[b].z()},
                                           {s.P[c].x(), s.P[c].y(), s.P[c].z()}};
        for (int i = 0; i < nq; ++i) {
          for (int j = 0; j < nq; ++j) {
            if (j == i) continue;
            for (int k = 0; k < nq; ++k) {
              if (k == i || k == j) continue;
              const std::vector<cv::Point2d> img{{s.n[i].x(), s.n[i].y()},
                                                 {s.n[j].x(), s.n[j].y()},
                                                 {s.n[k].x(), s.n[k].y()}};
              std::vector<cv::Mat> rvecs, tvecs;
              int ns = 0;
              try {
                ns = cv::solveP3P(obj, img, K, cv::noArray(), rvecs, tvecs, cv::SOLVEPNP_P3P);
              } catch (const cv::Exception&) {
                continue;
              }
              for (int h = 0; h < ns; ++h) {
                const Isometry T = from_rt(rvecs[static_cast<std::size_t>(h)], tvecs[static_cast<std::size_t>(h)]);
                if (!T.matrix().allFinite()) continue;
                // The camera is mounted on the arm, close to its origin.
                if ((T.inverse().translation()).norm() > opts.max_baseline_m) continue;
                double cost = 0;
                const auto m = associate(views, T, tol_n, &cost);
                const int n = static_cast<int>(m.size());
                if (n > best_n || (n == best_n && cost < best_cost)) {
                  best_n = n;
                  best_cost = cost;
                  best = T;
                }
              }
            }
          }
        }
        if (best_n == possible && best_n >= 6) break;  // every target explained
      }
    }
  }
  *best_count = best_n;
  return best;
}

double rms(const std::vector<double>& e) {
  if (e.empty()) return -1.0;
  double s = 0;
  for (double x : e) s += x * x;
  return std::sqrt(s / static_cast<double>(e.size()));
}

// One fit from the findings alone, as calibrate_pnp makes it and as each held-out fold makes
// it again on the data it keeps: seeds, the assignment search, refinement with
// re-association, outlier rejection. Nothing is carried over from another fit.
struct Fit {
  Failure failure = Failure::kNone;
  std::string error;
  Isometry T = Isometry::Identity();
  std::vector<Match> m;
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();  // of the matched reflectors
  struct Outlier {
    Match match;
    double error_px, median_px;
  };
  std::vector<Outlier> rejected;
};

Fit fit(const std::vector<View>& views, const CameraModel& camera, const Options& opts, double tol_n) {
  Fit f;
  // Seed captures, the richest first.
  std::vector<int> seeds;
  int collinear_captures = 0;
  for (std::size_t v = 0; v < views.size(); ++v) {
    if (views[v].P.size() < 3 || views[v].n.size() < 3) continue;
    const Eigen::Vector3d s = spread(views[v].P);
    if (s(1) < 0.02 * s(0)) {
      ++collinear_captures;  // P3P on a line is degenerate
      continue;
    }
    seeds.push_back(static_cast<int>(v));
  }
  if (seeds.empty() && collinear_captures > 0) {
    f.failure = Failure::kDegenerate;
    f.error = "degenerate target layout: the reflectors of every capture lie (nearly) on one line, "
              "which leaves the rotation about it undetermined; place the targets spread over the "
              "camera's view, not in a row, at different heights and depths";
    return f;
  }
  std::sort(seeds.begin(), seeds.end(), [&](int a, int b) {
    return std::min(views[a].P.size(), views[a].n.size()) > std::min(views[b].P.size(), views[b].n.size());
  });
  std::optional<Isometry> T;
  int found = 0;
  for (std::size_t k = 0; k < seeds.size() && k < 2 && found < 4; ++k) {
    int n = 0;
    auto t = search(views, seeds[k], opts, tol_n, &n);
    if (t && n > found) {
      T = t;
      found = n;
    }
  }
  std::vector<Match> m;
  if (T) m = associate(views, *T, tol_n);
  if (!T || m.size() < 4) {
    f.failure = Failure::kTooFewMatched;
    f.m = std::move(m);
    return f;
  }
  std::vector<Eigen::Vector3d> pts;
  for (const Match& k : m) pts.push_back(views[static_cast<std::size_t>(k.capture)].P[static_cast<std::size_t>(k.i)]);
  f.spread = spread(pts);
  if (f.spread(1) < 0.02 * f.spread(0) || f.spread(0) < 1e-6) {
    f.failure = Failure::kDegenerate;
    f.error = "degenerate target layout: the " + std::to_string(m.size()) +
              " matched targets lie (nearly) on one line, which leaves the rotation about it "
              "undetermined; place the targets spread over the camera's view, not in a row, "
              "at different heights and depths";
    return f;
  }
  // Refine and re-associate in pixels until the matches settle.
  Isometry Tr = refine(views, m, camera, *T);
  for (int iter = 0; iter < 4; ++iter) {
    auto next = associate(views, Tr, tol_n);
    if (next.size() < 4) break;
    const bool same = next.size() == m.size() &&
                      std::equal(next.begin(), next.end(), m.begin(), [](const Match& a, const Match& b) {
                        return a.capture == b.capture && a.i == b.i && a.j == b.j;
                      });
    m = std::move(next);
    Tr = refine(views, m, camera, Tr);
    if (same) break;
  }

  // Outliers: a target partly hidden from one sensor only (parallax) or a stray blob near a
  // reflector's projection. Drop the worst while it is far above the rest, and refit.
  for (int iter = 0; iter < 8 && m.size() > 6; ++iter) {
    std::vector<double> e(m.size());
    for (std::size_t k = 0; k < m.size(); ++k) {
      const auto& v = views[static_cast<std::size_t>(m[k].capture)];
      const auto p = project(camera, Tr, v.P[static_cast<std::size_t>(m[k].i)]);
      e[k] = p ? (*p - v.px[static_cast<std::size_t>(m[k].j)]).norm() : 1e9;
    }
    std::vector<double> sorted = e;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(sorted.size() / 2), sorted.end());
    const double med = sorted[sorted.size() / 2];
    const auto worst = static_cast<std::size_t>(std::max_element(e.begin(), e.end()) - e.begin());
    if (e[worst] <= std::max(opts.outlier_min_px, opts.outlier_factor * med)) break;
    f.rejected.push_back({m[worst], e[worst], med});
    m.erase(m.begin() + static_cast<long>(worst));
    Tr = refine(views, m, camera, Tr);
  }
  f.T = Tr;
  f.m = std::move(m);
  return f;
}

// The held-out fold's view of the data: capture `capture` emptied (by capture), or target
// (reflector i, blob j) of it removed (by target). Indices of what stays are unchanged for
// captures, and remapped within the capture for a removed target.
std::vector<View> without_capture(std::vector<View> views, int capture) {
  View& v = views[static_cast<std::size_t>(capture)];
  v.P.clear();
  v.px.clear();
  v.n.clear();
  return views;
}

std::vector<View> without_target(std::vector<View> views, const Match& t) {
  View& v = views[static_cast<std::size_t>(t.capture)];
  v.P.erase(v.P.begin() + t.i);
  v.px.erase(v.px.begin() + t.j);
  v.n.erase(v.n.begin() + t.j);
  return views;
}

// A fold: the fit from scratch on `views` less `out`, with the indices of `views`, and what it
// predicts for `out` (detail::PnpFold). Without anything left out, the full fit.
struct Fold {
  Fit fit;
  std::vector<Match> held;
};

Fold fit_without(const std::vector<View>& views, const detail::LeaveOut& out, const CameraModel& camera,
                 const Options& opts, double tol_n) {
  Fold f;
  if (out.capture < 0) {
    f.fit = fit(views, camera, opts, tol_n);
    return f;
  }
  if (out.i >= 0) {
    const Match t{out.capture, out.i, out.j};
    f.fit = fit(without_target(views, t), camera, opts, tol_n);
    // Back to the indices of `views`: the fold's copy of the capture lost reflector t.i and
    // blob t.j.
    const auto back = [&t](Match& k) {
      if (k.capture != t.capture) return;
      if (k.i >= t.i) ++k.i;
      if (k.j >= t.j) ++k.j;
    };
    for (Match& k : f.fit.m) back(k);
    for (auto& o : f.fit.rejected) back(o.match);
    if (f.fit.failure == Failure::kNone) f.held = {t};
    return f;
  }
  f.fit = fit(without_capture(views, out.capture), camera, opts, tol_n);
  if (f.fit.failure != Failure::kNone) return f;
  std::vector<View> alone(views.size());
  alone[static_cast<std::size_t>(out.capture)] = views[static_cast<std::size_t>(out.capture)];
  f.held = associate(alone, f.fit.T, tol_n);
  return f;
}

View view_of(const CaptureFindings& f, const CameraModel& camera) {
  View v;
  for (const Reflector& r : f.reflectors) v.P.push_back(r.centroid);
  for (const Blob& b : f.blobs) v.px.push_back(b.centroid);
  v.n = detail::undistort_normalised(camera, v.px);
  return v;
}

}  // namespace

detail::PnpFold detail::pnp_fold(const std::vector<CaptureFindings>& findings, const CameraModel& camera,
                                 const Options& opts, const LeaveOut& out) {
  PnpFold r;
  if (camera.K(0, 0) <= 0 || camera.width <= 0) return r;
  std::vector<View> views;
  for (const CaptureFindings& f : findings) views.push_back(view_of(f, camera));
  Fold f = fit_without(views, out, camera, opts, opts.match_tolerance_px / camera.K(0, 0));
  r.ok = f.fit.failure == Failure::kNone;
  if (!r.ok) return r;
  r.kept = std::move(f.fit.m);
  r.held = std::move(f.held);
  return r;
}

namespace {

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

HeldOutErrors held_out_errors(const std::vector<View>& views, const std::vector<Match>& m, bool by_capture,
                              const CameraModel& camera, const Options& opts, double tol_n) {
  HeldOutErrors h;
  h.of_match.assign(m.size(), -1.0);
  const auto error_under = [&](const Isometry& T, const Match& k) -> double {
    const View& v = views[static_cast<std::size_t>(k.capture)];
    const auto p = project(camera, T, v.P[static_cast<std::size_t>(k.i)]);
    return p ? (*p - v.px[static_cast<std::size_t>(k.j)]).norm() : -1.0;
  };
  // The fold's outlier threshold, from its own residuals on the data it was fitted to.
  const auto threshold = [&](const Fit& f) {
    std::vector<double> e;
    for (const Match& k : f.m) e.push_back(std::max(0.0, error_under(f.T, k)));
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
      const Fold fold = fit_without(views, {static_cast<int>(v), -1, -1}, camera, opts, tol_n);
      if (fold.fit.failure != Failure::kNone) continue;
      const double limit = threshold(fold.fit);
      for (const Match& t : fold.held) {
        const double e = error_under(fold.fit.T, t);
        if (e < 0) continue;
        held(e, limit);
        for (std::size_t k = 0; k < m.size(); ++k) {
          if (m[k].capture == t.capture && m[k].i == t.i && m[k].j == t.j) h.of_match[k] = e;
        }
      }
    }
  } else {
    for (std::size_t k = 0; k < m.size(); ++k) {
      const Fold fold = fit_without(views, {m[k].capture, m[k].i, m[k].j}, camera, opts, tol_n);
      if (fold.fit.failure != Failure::kNone) continue;
      h.of_match[k] = error_under(fold.fit.T, m[k]);
      if (h.of_match[k] >= 0) held(h.of_match[k], threshold(fold.fit));
    }
  }
  return h;
}

// Step 4 of calibrate_pnp: the full fit's matches as residuals under its pose.
std::vector<Residual> residuals_of(const std::vector<View>& views, const std::vector<Match>& m,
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
  // 1. Detection.
  std::vector<View> views;
  int nP_total = 0, nq_total = 0;
  for (const Capture& cap : captures) {
    CaptureFindings f = detect_targets(cap, opts, false);
    View v = view_of(f, camera);
    nP_total += static_cast<int>(v.P.size());
    nq_total += static_cast<int>(v.px.size());
    views.push_back(std::move(v));
    sol.captures.push_back(std::move(f));
  }
  if (camera.K(0, 0) <= 0 || camera.width <= 0) {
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
  // 2. The full fit.
  const double tol_n = opts.match_tolerance_px / camera.K(0, 0);
  Fit full = fit(views, camera, opts, tol_n);
  if (full.failure == Failure::kTooFewMatched) {
    sol.failure = Failure::kTooFewMatched;
    sol.error = "only " + std::to_string(full.m.size()) + " targets matched between the sweeps (" +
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
  const std::vector<Match>& m = full.m;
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
  const HeldOutErrors h = held_out_errors(views, m, caps_used.size() >= 2, camera, opts, tol_n);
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
  sol.residuals = residuals_of(views, m, h.of_match, camera, full.T);
  std::vector<double> err;
  for (const Residual& r : sol.residuals) err.push_back(r.error_px());
  Calibration& cal = sol.calibration;
  cal.camera = camera;
  cal.T_camera_arm = full.T;
  cal.method = CalibrationMethod::kPnp;
  cal.n_correspondences = static_cast<int>(m.size());
  cal.rms_px = rms(err);
  cal.heldout_rms_px = rms(h.within);

  // 5. Weak geometry.
  warn_weak_geometry(sol, caps_used.size(), full.spread, nq_total, camera, opts);
  return sol;
}

}  // namespace lasercam::ws::calib

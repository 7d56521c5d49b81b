// The detection and pairing step of both calibration methods (pairing.hpp).
#include "pairing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib::detail {
namespace {

using Match = Correspondence;  // reflector i to blob j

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
std::vector<Match> associate(const std::vector<TargetView>& views, const Isometry& T, double tol_n,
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
    for (const auto& [i, j] : mutual_nearest(pred, valid, views[v].n, tol_n)) {
      out.push_back({static_cast<int>(v), i, j});
      c += (pred[static_cast<std::size_t>(i)] - views[v].n[static_cast<std::size_t>(j)]).norm();
    }
  }
  if (cost) *cost = c;
  return out;
}

// PnP (Levenberg-Marquardt on the reprojection error in pixels) from an initial pose.
Isometry refine(const std::vector<TargetView>& views, const std::vector<Match>& m, const CameraModel& cam,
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
  cv::solvePnPRefineLM(obj, img, camera_matrix(cam), distortion(cam), rvec, tvec,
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
std::optional<Isometry> search(const std::vector<TargetView>& views, int seed, const Options& opts,
                               double tol_n, int* best_count) {
  const TargetView& s = views[static_cast<std::size_t>(seed)];
  const int nP = std::min<int>(static_cast<int>(s.P.size()), opts.max_targets_per_capture);
  const int nq = std::min<int>(static_cast<int>(s.n.size()), opts.max_targets_per_capture);
  int possible = 0;
  for (const TargetView& v : views) possible += static_cast<int>(std::min(v.P.size(), v.n.size()));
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

// One pairing from the views alone, as the full fit and each held-out fold make it: seeds (the
// richest captures first), the assignment search, refinement with re-association, outlier
// rejection.
Pairing fit(const std::vector<TargetView>& views, const CameraModel& camera, const Options& opts, double tol_n) {
  Pairing f;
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
    f.matches = std::move(m);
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
  f.T_camera_arm = Tr;
  f.matches = std::move(m);
  return f;
}

// The held-out fold's view of the data: capture `capture` emptied (by capture), or target
// (reflector i, blob j) of it removed (by target). Indices of what stays are unchanged for
// captures, and remapped within the capture for a removed target.
std::vector<TargetView> without_capture(std::vector<TargetView> views, int capture) {
  TargetView& v = views[static_cast<std::size_t>(capture)];
  v.P.clear();
  v.px.clear();
  v.n.clear();
  return views;
}

std::vector<TargetView> without_target(std::vector<TargetView> views, const Match& t) {
  TargetView& v = views[static_cast<std::size_t>(t.capture)];
  v.P.erase(v.P.begin() + t.i);
  v.px.erase(v.px.begin() + t.j);
  v.n.erase(v.n.begin() + t.j);
  return views;
}

// The fit from scratch on `views` less `out`, back in the indices of `views`, with what it
// predicts for `out`. Without anything left out, the full fit.
Pairing fit_without(const std::vector<TargetView>& views, const LeaveOut& out, const CameraModel& camera,
                    const Options& opts, double tol_n) {
  if (out.capture < 0) return fit(views, camera, opts, tol_n);
  if (out.i >= 0) {
    const Match t{out.capture, out.i, out.j};
    Pairing f = fit(without_target(views, t), camera, opts, tol_n);
    // Back to the indices of `views`: the fold's copy of the capture lost reflector t.i and
    // blob t.j.
    const auto back = [&t](Match& k) {
      if (k.capture != t.capture) return;
      if (k.i >= t.i) ++k.i;
      if (k.j >= t.j) ++k.j;
    };
    for (Match& k : f.matches) back(k);
    for (auto& o : f.rejected) back(o.match);
    if (f.ok()) f.held = {t};
    return f;
  }
  Pairing f = fit(without_capture(views, out.capture), camera, opts, tol_n);
  if (!f.ok()) return f;
  std::vector<TargetView> alone(views.size());
  alone[static_cast<std::size_t>(out.capture)] = views[static_cast<std::size_t>(out.capture)];
  f.held = associate(alone, f.T_camera_arm, tol_n);
  return f;
}

TargetView view_of(const CaptureFindings& f, const CameraModel& camera) {
  TargetView v;
  for (const Reflector& r : f.reflectors) v.P.push_back(r.centroid);
  for (const Blob& b : f.blobs) v.px.push_back(b.centroid);
  v.n = undistort_normalised(camera, v.px);
  return v;
}

}  // namespace

bool has_intrinsics(const CameraModel& camera) { return camera.K(0, 0) > 0 && camera.width > 0; }

Detections detect_all(const std::vector<Capture>& captures, const CameraModel* camera, const Options& opts,
                      bool laser_blobs) {
  Detections d;
  const bool views = camera && has_intrinsics(*camera);
  for (const Capture& cap : captures) {
    CaptureFindings f = detect_targets(cap, opts, laser_blobs);
    d.reflectors += static_cast<int>(f.reflectors.size());
    d.blobs += static_cast<int>(f.blobs.size());
    d.laser_blobs += static_cast<int>(f.laser_blobs.size());
    if (views) d.views.push_back(view_of(f, *camera));
    d.findings.push_back(std::move(f));
  }
  return d;
}

Pairing pair_targets(const std::vector<TargetView>& views, const CameraModel& camera, const Options& opts,
                     const LeaveOut& out) {
  return fit_without(views, out, camera, opts, opts.match_tolerance_px / camera.K(0, 0));
}

}  // namespace lasercam::ws::calib::detail

// The paper's method: a projective map from the laser's virtual image to the camera image,
// fitted by normalised DLT from matched reflector centroids.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <utility>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "pairing.hpp"

namespace lasercam::ws::calib {
namespace {

constexpr const char* kPlacement =
    "place at least 4 targets (6 or more is better) spread over the camera's view, no three "
    "on one line: e.g. one near each corner of the view and one or two near the centre, at "
    "different heights and depths";

// Hartley normalisation: centroid to the origin, mean distance sqrt(2).
Eigen::Matrix3d normaliser(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& p : pts) c += p;
  c /= static_cast<double>(pts.size());
  double d = 0;
  for (const auto& p : pts) d += (p - c).norm();
  d /= static_cast<double>(pts.size());
  const double s = d > 1e-12 ? std::numbers::sqrt2 / d : 1.0;
  Eigen::Matrix3d T;
  T << s, 0, -s * c.x(), 0, s, -s * c.y(), 0, 0, 1;
  return T;
}

std::vector<Eigen::Vector2d> transformed(const Eigen::Matrix3d& T, const std::vector<Eigen::Vector2d>& pts) {
  std::vector<Eigen::Vector2d> out;
  out.reserve(pts.size());
  for (const auto& p : pts) out.push_back(apply_homography(T, p));
  return out;
}

// Why a normalised point set cannot carry a homography, or empty.
std::string layout_problem(const std::vector<Eigen::Vector2d>& n, const char* which) {
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const auto& p : n) cov += p * p.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(cov);
  if (es.eigenvalues()(0) < 1e-3 * es.eigenvalues()(1)) {
    return std::string("the targets in the ") + which + " lie (nearly) on one line";
  }
  if (n.size() == 4) {
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        for (int c = b + 1; c < 4; ++c) {
          const Eigen::Vector2d u = n[b] - n[a];
          const Eigen::Vector2d v = n[c] - n[a];
          const double area = 0.5 * std::abs(u.x() * v.y() - u.y() * v.x());
          // Normalised sets have mean distance sqrt(2): a triangle of area < 0.05 is a line.
          if (area < 0.05) {
            return std::string("three of the four targets in the ") + which + " are (nearly) collinear";
          }
        }
      }
    }
  }
  return {};
}

}  // namespace

Eigen::Vector2d apply_homography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p) {
  const Eigen::Vector3d q = H * p.homogeneous();
  return q.hnormalized();
}

Result<Eigen::Matrix3d> fit_homography(const std::vector<Eigen::Vector2d>& src,
                                       const std::vector<Eigen::Vector2d>& dst) {
  if (src.size() != dst.size()) return fail("homography: ", std::to_string(src.size()), " source and ",
                                            std::to_string(dst.size()), " destination points");
  if (src.size() < 4) {
    return fail("homography: ", std::to_string(src.size()),
                " matched targets, at least 4 are needed; ", kPlacement);
  }
  const Eigen::Matrix3d Ts = normaliser(src);
  const Eigen::Matrix3d Td = normaliser(dst);
  const auto ns = transformed(Ts, src);
  const auto nd = transformed(Td, dst);
  for (const auto& [pts, which] : {std::pair{&ns, "laser image"}, std::pair{&nd, "camera image"}}) {
    const std::string why = layout_problem(*pts, which);
    if (!why.empty()) return fail("degenerate target layout: ", why, "; ", kPlacement);
  }
  const auto n = static_cast<Eigen::Index>(src.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * n, 9);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double x = ns[i].x(), y = ns[i].y(), u = nd[i].x(), v = nd[i].y();
    A.row(2 * i) << -x, -y, -1, 0, 0, 0, u * x, u * y, u;
    A.row(2 * i + 1) << 0, 0, 0, -x, -y, -1, v * x, v * y, v;
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  // The solution is the null vector; a second (near) null direction means the system does not
  // pin the map down.
  if (s(7) < 1e-6 * s(0)) {
    return fail("degenerate target layout: the system for the homography is ill-conditioned "
                "(condition ", std::to_string(s(0) / std::max(s(7), 1e-300)), "); ", kPlacement);
  }
  const Eigen::VectorXd h = svd.matrixV().col(8);
  Eigen::Matrix3d Hn;
  Hn << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), h(8);
  Eigen::Matrix3d H = Td.inverse() * Hn * Ts;
  if (std::abs(H(2, 2)) > 1e-12) H /= H(2, 2);
  if (!H.allFinite()) return fail("degenerate target layout: the homography is not finite; ", kPlacement);
  return H;
}

namespace {

// The virtual-pixel distance within which a residual's laser blob is a reflector's virtual
// projection, to give the report the reflector's 3D point.
constexpr double kReflectorOfBlobPx = 4.0;

// Per capture, the points the homography maps: laser blob centroids (virtual pixels) and
// camera blob centroids (ideal pixels with intrinsics, else as found).
struct BlobPoints {
  std::vector<std::vector<Eigen::Vector2d>> laser, camera;
};

// Pairs from the shared pairing's correspondences (pairing.hpp): each matched reflector goes
// with the laser blob nearest its virtual projection within laser_pair_tolerance_px.
std::vector<detail::Pair2d> pairs_of(const std::vector<detail::Correspondence>& cs,
                                     const std::vector<CaptureFindings>& findings, const BlobPoints& pts,
                                     const Options& opts) {
  std::vector<detail::Pair2d> out;
  for (const auto& k : cs) {
    const auto c = static_cast<std::size_t>(k.capture);
    const CaptureFindings& f = findings[c];
    const auto uv = f.virtual_image.project(f.reflectors[static_cast<std::size_t>(k.i)].centroid);
    if (!uv) continue;
    int best = -1;
    double bd = opts.laser_pair_tolerance_px;
    for (std::size_t i = 0; i < pts.laser[c].size(); ++i) {
      if ((pts.laser[c][i] - *uv).norm() < bd) {
        bd = (pts.laser[c][i] - *uv).norm();
        best = static_cast<int>(i);
      }
    }
    if (best >= 0) {
      out.push_back({k.capture, best, k.j, pts.laser[c][static_cast<std::size_t>(best)],
                     pts.camera[c][static_cast<std::size_t>(k.j)], k.i});
    }
  }
  return out;
}

// Step 4 of calibrate_homography, the held-out error, as in the full method: each capture
// predicted by a map fitted on the other captures alone (each target by the map fitted
// without it when there is one capture). Seeded (with intrinsics), a fold's pairs are picked
// again by the shared pairing on the data the fold keeps (its own search and outlier
// rejection: nothing decided with the held-out data), and the held-out capture's by that
// pairing's pose, as a new capture's would be. Otherwise the 2D matching is done capture by
// capture, so a fold keeps the other captures' pairs. Returns the error per pair (< 0 where
// not measured) and every held-out error.
std::pair<std::vector<double>, std::vector<double>> held_out_errors(
    const std::vector<detail::Pair2d>& pairs, bool seeded, const std::vector<CaptureFindings>& findings,
    const std::vector<detail::TargetView>& views, const BlobPoints& pts, const std::optional<CameraModel>& camera,
    const Options& opts) {
  std::vector<double> heldout(pairs.size(), -1.0);
  std::vector<double> herr;
  const auto same = [](const detail::Pair2d& x, const detail::Pair2d& y) {
    return x.capture == y.capture && x.i == y.i && x.j == y.j;
  };
  const auto evaluate = [&](const std::vector<detail::Pair2d>& train, const std::vector<detail::Pair2d>& test) {
    if (test.empty()) return;
    std::vector<Eigen::Vector2d> s2, d2;
    for (const auto& q : train) {
      s2.push_back(q.a);
      d2.push_back(q.b);
    }
    const auto Hk = fit_homography(s2, d2);
    if (!Hk) return;
    for (const auto& q : test) {
      const double e = (apply_homography(*Hk, q.a) - q.b).norm();
      herr.push_back(e);
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        if (same(pairs[k], q)) heldout[k] = e;
      }
    }
  };
  std::vector<int> caps_used;
  for (const auto& p : pairs) {
    if (std::find(caps_used.begin(), caps_used.end(), p.capture) == caps_used.end()) caps_used.push_back(p.capture);
  }
  if (caps_used.size() >= 2) {
    for (const int c : caps_used) {
      if (seeded) {
        const detail::Pairing fold = detail::pair_targets(views, *camera, opts, {c, -1, -1});
        if (fold.ok()) {
          evaluate(pairs_of(fold.matches, findings, pts, opts), pairs_of(fold.held, findings, pts, opts));
        }
        continue;
      }
      std::vector<detail::Pair2d> train, test;
      for (const auto& p : pairs) (p.capture == c ? test : train).push_back(p);
      evaluate(train, test);
    }
  } else {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (seeded) {
        const detail::Pairing fold =
            detail::pair_targets(views, *camera, opts, {pairs[k].capture, pairs[k].reflector, pairs[k].j});
        if (fold.ok()) evaluate(pairs_of(fold.matches, findings, pts, opts), {pairs[k]});
        continue;
      }
      std::vector<detail::Pair2d> train;
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        if (i != k) train.push_back(pairs[i]);
      }
      evaluate(train, {pairs[k]});
    }
  }
  return {std::move(heldout), std::move(herr)};
}

// Step 5: the approximate T_camera_arm a homography gives with intrinsics. For far targets,
// camera ~ K R Kv^-1 virtual: the rotation nearest to K^-1 H Kv, at the virtual camera's
// centre.
Isometry T_camera_arm_of(const Eigen::Matrix3d& H, const HomographyModel& model, const CameraModel& camera,
                         const VirtualImage& vi) {
  Eigen::Matrix3d Kv;
  Kv << model.focal_px, 0, model.cx, 0, model.focal_px, model.cy, 0, 0, 1;
  Eigen::Matrix3d M = camera.K.inverse() * H * Kv;
  if (M.determinant() < 0) M = -M;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
  const Eigen::Matrix3d R_camera_arm = R * vi.R_virtual_arm;
  const Eigen::Vector3d o = vi.origin_arm;
  return make_transform(R_camera_arm, -R_camera_arm * o);
}

}  // namespace

// 1. detect the targets in every capture (with the laser image's blobs); 2. pair laser and
// camera blobs: with intrinsics by the pairing both methods share (pairing.hpp), else by the
// paper's 2D layout matching capture by capture; 3. fit the homography; 4. the held-out
// error; 5. the calibration (with intrinsics, an approximate T_camera_arm); 6. residuals and
// warnings.
Solution calibrate_homography(const std::vector<Capture>& captures,
                              const std::optional<CameraModel>& camera, const Options& opts) {
  Solution sol;
  sol.method = "homography";
  const bool have_camera = camera && detail::has_intrinsics(*camera);
  // 1. Detection (shared with the full method), and the points the homography maps.
  detail::Detections detected = detail::detect_all(captures, have_camera ? &*camera : nullptr, opts, true);
  sol.captures = std::move(detected.findings);
  const std::vector<detail::TargetView>& views = detected.views;
  const int laser_total = detected.laser_blobs, camera_total = detected.blobs;
  BlobPoints pts;
  pts.laser.resize(captures.size());
  pts.camera.resize(captures.size());
  for (std::size_t c = 0; c < captures.size(); ++c) {
    const CaptureFindings& f = sol.captures[c];
    for (const Blob& bl : f.laser_blobs) pts.laser[c].push_back(bl.centroid);
    for (const Blob& bl : f.blobs) pts.camera[c].push_back(bl.centroid);
    if (have_camera) pts.camera[c] = detail::ideal_pixels(*camera, pts.camera[c]);
  }
  // 2. Pairs: with intrinsics, the shared pairing (its robust fit over all captures) picks
  // them; the 2D layout matching of the paper, capture by capture, is the fallback.
  std::vector<detail::Pair2d> pairs;  // all captures
  bool seeded = false;
  if (have_camera) {
    const detail::Pairing full = detail::pair_targets(views, *camera, opts);
    if (full.ok()) {
      seeded = true;
      pairs = pairs_of(full.matches, sol.captures, pts, opts);
    }
  }
  if (!seeded) {
    for (std::size_t c = 0; c < captures.size(); ++c) {
      for (const auto& [i, j] : detail::match_2d(pts.laser[c], pts.camera[c], opts.match_tolerance_px)) {
        pairs.push_back({static_cast<int>(c), i, j, pts.laser[c][static_cast<std::size_t>(i)],
                         pts.camera[c][static_cast<std::size_t>(j)]});
      }
    }
  }
  if (sol.captures.empty() || laser_total == 0 || camera_total == 0) {
    sol.failure = Failure::kNoTargets;
    sol.error = "no targets found: " + std::to_string(laser_total) + " reflector blobs in the laser "
                "images, " + std::to_string(camera_total) + " target blobs in the camera images "
                "(check the HSV thresholds and that the reflectors are in both views)";
    return sol;
  }
  if (pairs.size() < 4) {
    sol.failure = Failure::kTooFewMatched;
    sol.error = "only " + std::to_string(pairs.size()) + " targets matched between the laser and "
                "camera images, at least 4 are needed; " + kPlacement;
    return sol;
  }
  // 3. The homography.
  std::vector<Eigen::Vector2d> src, dst;
  for (const auto& p : pairs) {
    src.push_back(p.a);
    dst.push_back(p.b);
  }
  auto H = fit_homography(src, dst);
  if (!H) {
    sol.failure = Failure::kDegenerate;
    sol.error = H.error().message;
    return sol;
  }
  // 4. Held out.
  const auto [heldout, herr] = held_out_errors(pairs, seeded, sol.captures, views, pts, camera, opts);
  // 5. The calibration.
  HomographyModel model = sol.captures.front().virtual_image.model;
  model.H = *H;
  Calibration& cal = sol.calibration;
  cal.method = CalibrationMethod::kHomography;
  cal.homography = model;
  if (have_camera) {
    cal.camera = *camera;
    cal.T_camera_arm = T_camera_arm_of(*H, model, *camera, sol.captures.front().virtual_image);
  }
  // 6. Residuals and warnings.
  double sum2 = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto& p = pairs[k];
    const CaptureFindings& f = sol.captures[static_cast<std::size_t>(p.capture)];
    Residual r;
    r.capture = p.capture;
    r.reflector = p.i;
    r.blob = p.j;
    r.observed_px = f.blobs[static_cast<std::size_t>(p.j)].centroid;
    const Eigen::Vector2d ideal = apply_homography(*H, p.a);
    r.predicted_px = have_camera ? detail::distort_ideal(*camera, ideal) : ideal;
    const double e = (ideal - p.b).norm();
    sum2 += e * e;
    // The reflector whose virtual projection is this laser blob, for the report.
    double best = kReflectorOfBlobPx;
    for (const Reflector& rf : f.reflectors) {
      const auto uv = f.virtual_image.project(rf.centroid);
      if (uv && (*uv - p.a).norm() < best) {
        best = (*uv - p.a).norm();
        r.point_arm = rf.centroid;
      }
    }
    r.heldout_px = heldout[k];
    sol.residuals.push_back(r);
  }
  cal.n_correspondences = static_cast<int>(pairs.size());
  cal.rms_px = std::sqrt(sum2 / static_cast<double>(pairs.size()));
  double hsum2 = 0;
  for (const double e : herr) hsum2 += e * e;
  cal.heldout_rms_px = herr.empty() ? -1.0 : std::sqrt(hsum2 / static_cast<double>(herr.size()));
  sol.heldout.n = static_cast<int>(herr.size());
  sol.heldout.all_rms_px = cal.heldout_rms_px;  // the homography has no outlier rule
  if (herr.empty()) sol.warnings.push_back("no held-out error could be measured (too few targets)");
  if (static_cast<int>(pairs.size()) < opts.recommended_targets) {
    sol.warnings.push_back("few targets (" + std::to_string(pairs.size()) + "): use " +
                           std::to_string(opts.recommended_targets) + " or more");
  }
  sol.warnings.push_back(
      "the homography is exact only for targets on one plane or a camera sharing the laser's "
      "centre; with depth variation its error grows with the baseline (the pnp method assumes "
      "neither)");
  if (!have_camera) sol.warnings.push_back("no camera model: T_camera_arm left identity");
  return sol;
}

}  // namespace lasercam::ws::calib

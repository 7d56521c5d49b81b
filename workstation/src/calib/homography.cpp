// The paper's method: a projective map from the laser's virtual image to the camera image,
// fitted by normalised DLT from matched reflector centroids.
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "cv_util.hpp"
#include "matching.hpp"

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

// Sub-pixel laser centroids: the mean of the unrounded virtual projections of the reflective
// points that make each blob (the virtual image's pixels are a beam step wide).
void refine_laser_centroids(const Cloud& cloud, const VirtualImage& vi, float intensity_min,
                            std::vector<Blob>& blobs) {
  if (!cloud.has_intensity()) return;
  std::vector<Eigen::Vector2d> sum(blobs.size(), Eigen::Vector2d::Zero());
  std::vector<int> n(blobs.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.intensity[i] < intensity_min) continue;
    const auto uv = vi.project(cloud.xyz[i].cast<double>());
    if (!uv) continue;
    const double u = std::round(uv->x()), v = std::round(uv->y());
    for (std::size_t b = 0; b < blobs.size(); ++b) {
      if (u >= blobs[b].min_x && u <= blobs[b].max_x && v >= blobs[b].min_y && v <= blobs[b].max_y) {
        sum[b] += *uv;
        ++n[b];
        break;
      }
    }
  }
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    if (n[b] > 0) blobs[b].centroid = sum[b] / n[b];
  }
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

Solution calibrate_homography(const std::vector<Capture>& captures,
                              const std::optional<CameraModel>& camera, const Options& opts) {
  Solution sol;
  sol.method = "homography";
  const bool have_camera = camera && camera->K(0, 0) > 0 && camera->width > 0;
  std::vector<detail::Pair2d> pairs;  // all captures
  int laser_total = 0, camera_total = 0;
  // Per capture: laser blob centroids (virtual pixels), camera blob centroids (ideal pixels
  // with intrinsics).
  std::vector<std::vector<Eigen::Vector2d>> laser(captures.size()), cam(captures.size());
  for (std::size_t c = 0; c < captures.size(); ++c) {
    CaptureFindings f;
    f.label = captures[c].label;
    f.reflectors = find_reflectors(captures[c].cloud_arm, opts.reflectors);
    f.virtual_image = render_virtual_image(captures[c].cloud_arm, opts.virtual_image);
    f.laser_blobs = segment_grey(f.virtual_image.grey, opts.laser_grey_threshold, opts.laser_blobs);
    refine_laser_centroids(captures[c].cloud_arm, f.virtual_image, opts.reflectors.intensity_min, f.laser_blobs);
    f.blobs = segment_colour(captures[c].image, opts.hsv, opts.camera_blobs);
    laser_total += static_cast<int>(f.laser_blobs.size());
    camera_total += static_cast<int>(f.blobs.size());
    for (const Blob& bl : f.laser_blobs) laser[c].push_back(bl.centroid);
    for (const Blob& bl : f.blobs) cam[c].push_back(bl.centroid);
    if (have_camera) cam[c] = detail::ideal_pixels(*camera, cam[c]);
    sol.captures.push_back(std::move(f));
  }
  // With intrinsics, the full method's correspondences (its robust fit over all captures) pick
  // the pairs: each matched reflector goes with the laser blob at its virtual projection. The
  // 2D layout matching of the paper, capture by capture, is the fallback.
  const auto pairs_of = [&](const std::vector<detail::Correspondence>& cs) {
    std::vector<detail::Pair2d> out;
    for (const auto& k : cs) {
      const auto c = static_cast<std::size_t>(k.capture);
      const CaptureFindings& f = sol.captures[c];
      const auto uv = f.virtual_image.project(f.reflectors[static_cast<std::size_t>(k.i)].centroid);
      if (!uv) continue;
      int best = -1;
      double bd = 3.0;  // virtual pixels
      for (std::size_t i = 0; i < laser[c].size(); ++i) {
        if ((laser[c][i] - *uv).norm() < bd) {
          bd = (laser[c][i] - *uv).norm();
          best = static_cast<int>(i);
        }
      }
      if (best >= 0) {
        out.push_back({k.capture, best, k.j, laser[c][static_cast<std::size_t>(best)],
                       cam[c][static_cast<std::size_t>(k.j)], k.i});
      }
    }
    return out;
  };
  bool seeded = false;
  if (have_camera) {
    const detail::PnpFold full = detail::pnp_fold(sol.captures, *camera, opts, {});
    if (full.ok) {
      seeded = true;
      pairs = pairs_of(full.kept);
    }
  }
  if (!seeded) {
    for (std::size_t c = 0; c < captures.size(); ++c) {
      for (const auto& [i, j] : detail::match_2d(laser[c], cam[c], opts.match_tolerance_px)) {
        pairs.push_back({static_cast<int>(c), i, j, laser[c][static_cast<std::size_t>(i)],
                         cam[c][static_cast<std::size_t>(j)]});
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
  // Held out, as in the full method: each capture predicted by a map fitted on the other
  // captures alone (each target by the map fitted without it when there is one capture).
  // With intrinsics, a fold's pairs are picked again by the full method's fit on the data the
  // fold keeps (its own search and outlier rejection: nothing decided with the held-out data),
  // and the held-out capture's by that fit's pose, as a new capture's would be. Without, the
  // 2D matching is done capture by capture, so a fold keeps the other captures' pairs.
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
        const detail::PnpFold fold = detail::pnp_fold(sol.captures, *camera, opts, {c, -1, -1});
        if (fold.ok) evaluate(pairs_of(fold.kept), pairs_of(fold.held));
        continue;
      }
      std::vector<detail::Pair2d> train, test;
      for (const auto& p : pairs) (p.capture == c ? test : train).push_back(p);
      evaluate(train, test);
    }
  } else {
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (seeded) {
        const detail::PnpFold fold =
            detail::pnp_fold(sol.captures, *camera, opts, {pairs[k].capture, pairs[k].reflector, pairs[k].j});
        if (fold.ok) evaluate(pairs_of(fold.kept), {pairs[k]});
        continue;
      }
      std::vector<detail::Pair2d> train;
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        if (i != k) train.push_back(pairs[i]);
      }
      evaluate(train, {pairs[k]});
    }
  }
  HomographyModel model = sol.captures.front().virtual_image.model;
  model.H = *H;
  Calibration& cal = sol.calibration;
  cal.method = CalibrationMethod::kHomography;
  cal.homography = model;
  if (have_camera) {
    cal.camera = *camera;
    // Far targets: camera ~ K R Kv^-1 virtual. The rotation nearest to K^-1 H Kv.
    Eigen::Matrix3d Kv;
    Kv << model.focal_px, 0, model.cx, 0, model.focal_px, model.cy, 0, 0, 1;
    Eigen::Matrix3d M = camera->K.inverse() * (*H) * Kv;
    if (M.determinant() < 0) M = -M;
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d R = svd.matrixU() * svd.matrixV().transpose();
    const Eigen::Matrix3d R_camera_arm = R * sol.captures.front().virtual_image.R_virtual_arm;
    const Eigen::Vector3d o = sol.captures.front().virtual_image.origin_arm;
    cal.T_camera_arm = make_transform(R_camera_arm, -R_camera_arm * o);
  }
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
    double best = 4.0;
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
  if (pairs.size() < 6) sol.warnings.push_back("few targets (" + std::to_string(pairs.size()) + "): use 6 or more");
  sol.warnings.push_back(
      "the homography is exact only for targets on one plane or a camera sharing the laser's "
      "centre; with depth variation its error grows with the baseline (the pnp method assumes "
      "neither)");
  if (!have_camera) sol.warnings.push_back("no camera model: T_camera_arm left identity");
  return sol;
}

}  // namespace lasercam::ws::calib

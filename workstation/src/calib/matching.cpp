#include "matching.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>

#include <opencv2/calib3d.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib::detail {

std::vector<Eigen::Vector2d> ideal_pixels(const CameraModel& cam, const std::vector<Eigen::Vector2d>& px) {
  std::vector<Eigen::Vector2d> out = undistort_normalised(cam, px);
  for (auto& p : out) p = (cam.K * p.homogeneous()).hnormalized();
  return out;
}

Eigen::Vector2d distort_ideal(const CameraModel& cam, const Eigen::Vector2d& ideal) {
  const Eigen::Vector3d n = cam.K.inverse() * ideal.homogeneous();
  std::vector<cv::Point3d> obj{{n.x() / n.z(), n.y() / n.z(), 1.0}};
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera_matrix(cam), distortion(cam), img);
  return {img[0].x, img[0].y};
}

std::vector<std::pair<int, int>> mutual_nearest(const std::vector<Eigen::Vector2d>& pred,
                                                const std::vector<bool>& valid,
                                                const std::vector<Eigen::Vector2d>& obs, double tol) {
  const auto n = static_cast<int>(pred.size());
  const auto m = static_cast<int>(obs.size());
  std::vector<int> best_j(n, -1);
  std::vector<double> best_jd(n, tol);
  std::vector<int> best_i(m, -1);
  std::vector<double> best_id(m, tol);
  for (int i = 0; i < n; ++i) {
    if (!valid.empty() && !valid[i]) continue;
    for (int j = 0; j < m; ++j) {
      const double d = (pred[i] - obs[j]).norm();
      if (d < best_jd[i]) {
        best_jd[i] = d;
        best_j[i] = j;
      }
      if (d < best_id[j]) {
        best_id[j] = d;
        best_i[j] = i;
      }
    }
  }
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < n; ++i) {
    if (best_j[i] >= 0 && best_i[best_j[i]] == i) out.emplace_back(i, best_j[i]);
  }
  return out;
}

namespace {

struct Score {
  int count = 0;
  double cost = std::numeric_limits<double>::infinity();
  [[nodiscard]] bool better(const Score& o) const {
    return count > o.count || (count == o.count && cost < o.cost);
  }
};

}  // namespace

std::vector<std::pair<int, int>> match_2d(const std::vector<Eigen::Vector2d>& a,
                                          const std::vector<Eigen::Vector2d>& b, double tol) {
  using C = std::complex<double>;
  const int na = std::min<int>(static_cast<int>(a.size()), 15);
  const int nb = std::min<int>(static_cast<int>(b.size()), 15);
  if (na < 2 || nb < 2) return {};
  const double loose = 4.0 * tol;
  C best_s(1, 0), best_t(0, 0);
  Score best;
  std::vector<Eigen::Vector2d> pred(static_cast<std::size_t>(na));
  const std::vector<Eigen::Vector2d> bb(b.begin(), b.begin() + nb);
  for (int i1 = 0; i1 < na; ++i1) {
    for (int i2 = 0; i2 < na; ++i2) {
      if (i1 == i2) continue;
      const C a1(a[i1].x(), a[i1].y()), a2(a[i2].x(), a[i2].y());
      if (std::abs(a2 - a1) < 1e-9) continue;
      for (int j1 = 0; j1 < nb; ++j1) {
        for (int j2 = 0; j2 < nb; ++j2) {
          if (j1 == j2) continue;
          const C b1(b[j1].x(), b[j1].y()), b2(b[j2].x(), b[j2].y());
          const C s = (b2 - b1) / (a2 - a1);
          if (std::abs(std::arg(s)) > std::numbers::pi / 4) continue;
          const C t = b1 - s * a1;
          Score sc{0, 0.0};
          for (int k = 0; k < na; ++k) {
            const C p = s * C(a[k].x(), a[k].y()) + t;
            double dmin = loose;
            for (int j = 0; j < nb; ++j) dmin = std::min(dmin, std::abs(p - C(b[j].x(), b[j].y())));
            if (dmin < loose) {
              ++sc.count;
              sc.cost += dmin;
            }
          }
          if (sc.better(best)) {
            best = sc;
            best_s = s;
            best_t = t;
          }
        }
      }
    }
  }
  for (int k = 0; k < na; ++k) {
    const C p = best_s * C(a[k].x(), a[k].y()) + best_t;
    pred[static_cast<std::size_t>(k)] = {p.real(), p.imag()};
  }
  std::vector<std::pair<int, int>> m = mutual_nearest(pred, {}, bb, loose);
  // Refine: homography from the matches, re-match tighter.
  for (int iter = 0; iter < 4 && m.size() >= 4; ++iter) {
    std::vector<Eigen::Vector2d> s, d;
    for (const auto& [i, j] : m) {
      s.push_back(a[i]);
      d.push_back(b[j]);
    }
    auto H = fit_homography(s, d);
    if (!H) break;
    std::vector<Eigen::Vector2d> all_a(a.begin(), a.begin() + na);
    for (int k = 0; k < na; ++k) pred[static_cast<std::size_t>(k)] = apply_homography(*H, all_a[k]);
    auto next = mutual_nearest(pred, {}, bb, iter < 2 ? loose : 2.0 * tol);
    if (next.size() < 4) break;
    m = std::move(next);
  }
  return m;
}

}  // namespace lasercam::ws::calib::detail

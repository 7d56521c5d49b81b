#include "synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/ws/image_io.hpp"

namespace lasercam::ws::calib::synth {
namespace {

cv::Mat K_of(const CameraModel& c) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) K.at<double>(r, k) = c.K(r, k);
  }
  return K;
}

cv::Mat D_of(const CameraModel& c) {
  cv::Mat D(1, static_cast<int>(c.distortion.size()), CV_64F);
  for (std::size_t i = 0; i < c.distortion.size(); ++i) D.at<double>(0, static_cast<int>(i)) = c.distortion[i];
  return D;
}

Disc disc_towards_origin(const Eigen::Vector3d& c, double radius, std::mt19937& rng) {
  std::uniform_real_distribution<double> tilt(-0.35, 0.35);
  Eigen::Vector3d n = -c.normalized();
  n = (Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt(rng), Eigen::Vector3d::UnitY()) *
       n)
          .normalized();
  return {c, n, radius};
}

}  // namespace

Rig default_rig() {
  Rig r;
  r.camera.K << 520, 0, 322, 0, 518, 238, 0, 0, 1;
  r.camera.distortion = {-0.28, 0.09, 0.0008, -0.0005, 0.0};
  r.camera.width = 640;
  r.camera.height = 480;
  const Eigen::Matrix3d R_opt = R_virtual_arm();
  const Eigen::Matrix3d R_mis =
      (Eigen::AngleAxisd(deg_to_rad(1.5), Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(deg_to_rad(-2.0), Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(deg_to_rad(0.8), Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  const Eigen::Matrix3d R = R_mis * R_opt;
  const Eigen::Vector3d c_arm(0.02, -0.03, 0.10);  // camera centre in the arm frame
  r.T_camera_arm = make_transform(R, -R * c_arm);
  return r;
}

std::vector<Disc> discs_at_pixels(const Rig& rig, const std::vector<Eigen::Vector2d>& px,
                                  const std::vector<double>& depth, double radius) {
  std::mt19937 rng(7);
  std::vector<Disc> out;
  const Isometry T_arm_camera = rig.T_camera_arm.inverse();
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Eigen::Vector3d ray = rig.camera.K.inverse() * px[i].homogeneous();
    out.push_back(disc_towards_origin(T_arm_camera * (depth[i] * ray), radius, rng));
  }
  return out;
}

std::vector<Disc> random_discs(const Rig& rig, int n, double zmin, double zmax, std::uint32_t seed, double radius) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(60, rig.camera.width - 60.0), uy(60, rig.camera.height - 60.0),
      uz(zmin, zmax);
  std::vector<Eigen::Vector2d> px;
  std::vector<double> z;
  for (int tries = 0; static_cast<int>(px.size()) < n && tries < 10000; ++tries) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    const double d = uz(rng);
    const double r_px = rig.camera.K(0, 0) * radius / d;
    bool clear = true;
    for (std::size_t k = 0; k < px.size(); ++k) {
      const double rk = rig.camera.K(0, 0) * radius / z[k];
      if ((px[k] - p).norm() < r_px + rk + 40) clear = false;
    }
    if (!clear) continue;
    px.push_back(p);
    z.push_back(d);
  }
  std::mt19937 rng2(seed + 1);
  std::vector<Disc> out;
  const Isometry T_arm_camera = rig.T_camera_arm.inverse();
  for (std::size_t i = 0; i < px.size(); ++i) {
    const Eigen::Vector3d ray = rig.camera.K.inverse() * px[i].homogeneous();
    out.push_back(disc_towards_origin(T_arm_camera * (z[i] * ray), radius, rng2));
  }
  return out;
}

Cloud render_sweep(const std::vector<Disc>& discs, const SweepParams& p, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, p.range_noise_m);
  Cloud c;
  const int nt = static_cast<int>(std::lround((p.tilt_max_deg - p.tilt_min_deg) / p.tilt_step_deg)) + 1;
  const int na = static_cast<int>(std::lround((p.az_max_deg - p.az_min_deg) / p.az_step_deg)) + 1;
  c.reserve(static_cast<std::size_t>(nt * na));
  for (int t = 0; t < nt; ++t) {
    const double phi = deg_to_rad(p.tilt_min_deg + t * p.tilt_step_deg);
    const Eigen::Matrix3d Rt = Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitY()).toRotationMatrix();
    for (int a = 0; a < na; ++a) {
      const double az = deg_to_rad(p.az_min_deg + a * p.az_step_deg);
      const Eigen::Vector3d d = Rt * Eigen::Vector3d(std::cos(az), std::sin(az), 0.0);
      double best = d.x() > 1e-6 ? p.wall_x_m / d.x() : 1e9;
      float inten = 0.0f;
      for (const Disc& disc : discs) {
        const double den = disc.normal.dot(d);
        if (std::abs(den) < 1e-9) continue;
        const double s = disc.normal.dot(disc.centre) / den;
        if (s <= 0 || s >= best) continue;
        if ((s * d - disc.centre).norm() <= disc.radius) {
          best = s;
          inten = 3.0f;
        }
      }
      if (best > 30.0) continue;
      const double r = best + noise(rng);
      c.xyz.push_back((r * d).cast<float>());
      c.intensity.push_back(inten);
      c.row.push_back(static_cast<std::uint16_t>(t));
      c.col.push_back(static_cast<std::uint16_t>(a));
    }
  }
  c.grid_rows = nt;
  c.grid_cols = na;
  return c;
}

RgbImage render_image(const Rig& rig, const std::vector<Disc>& discs, const ImageParams& p, std::uint32_t seed) {
  const int W = rig.camera.width, H = rig.camera.height;
  cv::RNG rng(seed);
  // Background: smooth grey texture.
  cv::Mat small(12, 16, CV_8UC1);
  rng.fill(small, cv::RNG::UNIFORM, cv::Scalar(70), cv::Scalar(150));
  cv::Mat grey;
  cv::resize(small, grey, cv::Size(W, H), 0, 0, cv::INTER_CUBIC);
  cv::Mat img;
  cv::cvtColor(grey, img, cv::COLOR_GRAY2BGR);
  if (p.draw_distractors) {
    // Brownish, low-saturation shapes and a bright white patch: not targets.
    cv::rectangle(img, cv::Rect(W / 10, H * 2 / 3, W / 6, H / 5), cv::Scalar(85, 100, 120), cv::FILLED);
    cv::circle(img, cv::Point(W * 4 / 5, H / 6), 18, cv::Scalar(235, 235, 235), cv::FILLED);
  }
  // Discs, far to near.
  std::vector<std::size_t> order(discs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return (rig.T_camera_arm * discs[a].centre).z() > (rig.T_camera_arm * discs[b].centre).z();
  });
  const cv::Mat K = K_of(rig.camera), D = D_of(rig.camera);
  for (std::size_t idx : order) {
    const Disc& d = discs[idx];
    Eigen::Vector3d u = d.normal.cross(Eigen::Vector3d::UnitZ());
    if (u.norm() < 1e-6) u = d.normal.cross(Eigen::Vector3d::UnitX());
    u.normalize();
    const Eigen::Vector3d v = d.normal.cross(u);
    std::vector<cv::Point3d> rim;
    bool front = true;
    for (int k = 0; k < 120; ++k) {
      const double th = 2 * CV_PI * k / 120.0;
      const Eigen::Vector3d q = rig.T_camera_arm * (d.centre + d.radius * (std::cos(th) * u + std::sin(th) * v));
      if (q.z() < 0.05) front = false;
      rim.emplace_back(q.x(), q.y(), q.z());
    }
    if (!front) continue;
    std::vector<cv::Point2d> px;
    cv::projectPoints(rim, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, px);
    constexpr int kShift = 4;
    std::vector<cv::Point> poly;
    for (const auto& q : px) {
      poly.emplace_back(static_cast<int>(std::lround(q.x * (1 << kShift))), static_cast<int>(std::lround(q.y * (1 << kShift))));
    }
    const double shade = 0.85 + 0.15 * rng.uniform(0.0, 1.0);
    cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, cv::Scalar(30 * shade, 120 * shade, 245 * shade),
                 cv::LINE_AA, kShift);
  }
  cv::GaussianBlur(img, img, cv::Size(3, 3), 0.6);
  cv::Mat n(img.size(), CV_16SC3);
  rng.fill(n, cv::RNG::NORMAL, cv::Scalar::all(0), cv::Scalar::all(p.pixel_noise));
  cv::Mat img16;
  img.convertTo(img16, CV_16SC3);
  img16 += n;
  img16.convertTo(img, CV_8UC3);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", img, jpeg, {cv::IMWRITE_JPEG_QUALITY, p.jpeg_quality});
  return *decode_rgb(jpeg);
}

Capture make_capture(const Rig& rig, const std::vector<Disc>& discs, std::uint32_t seed, const SweepParams& sp,
                     const ImageParams& ip) {
  Capture c;
  c.cloud_arm = render_sweep(discs, sp, seed);
  c.image = render_image(rig, discs, ip, seed + 100);
  c.label = "synthetic " + std::to_string(seed);
  return c;
}

}  // namespace lasercam::ws::calib::synth

#include "lasercam/sim/camera_render.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

namespace lasercam::sim {
namespace {

// Distorts a normalised point (OpenCV model).
Eigen::Vector2d distort(const std::array<double, 5>& d, const Eigen::Vector2d& x) {
  const double r2 = x.squaredNorm();
  const double radial = 1 + d[0] * r2 + d[1] * r2 * r2 + d[4] * r2 * r2 * r2;
  const double dx = 2 * d[2] * x.x() * x.y() + d[3] * (r2 + 2 * x.x() * x.x());
  const double dy = d[2] * (r2 + 2 * x.y() * x.y()) + 2 * d[3] * x.x() * x.y();
  return {x.x() * radial + dx, x.y() * radial + dy};
}

// Counter-based noise: a Gaussian-ish sample per (seed, index).
float noise_at(std::uint64_t seed, std::uint64_t i) {
  std::uint64_t h = seed * 0x9E3779B97F4A7C15ull + i * 0xD1B54A32D192ED03ull;
  float sum = 0.0f;
  for (int k = 0; k < 4; ++k) {
    h ^= h >> 33;
    h *= 0xFF51AFD7ED558CCDull;
    h ^= h >> 29;
    sum += static_cast<float>(h & 0xFFFF) * (1.0f / 65535.0f);
    h += 0x632BE59BD9B4E019ull;
  }
  // Sum of 4 uniforms: mean 2, variance 1/3.
  return (sum - 2.0f) * 1.7320508f;
}

}  // namespace

CameraRenderer::CameraRenderer(const Scene& scene, const RayCaster& caster, int supersample,
                               int threads)
    : scene_(scene), caster_(caster), ss_(std::max(1, supersample)), threads_(std::clamp(threads, 1, 16)) {
  const CameraModel& c = scene_.camera;
  const int W = c.width * ss_, H = c.height * ss_;
  rays_.resize(static_cast<std::size_t>(W) * static_cast<std::size_t>(H));
  for (int y = 0; y < H; ++y) {
    for (int x = 0; x < W; ++x) {
      const double u = (x + 0.5) / ss_ - 0.5, v = (y + 0.5) / ss_ - 0.5;
      rays_[static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x)] =
          pixel_ray(u, v).cast<float>();
    }
  }
  vignette_.resize(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height));
  const double rc2 = c.cx * c.cx + c.cy * c.cy;
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const double r2 = (x - c.cx) * (x - c.cx) + (y - c.cy) * (y - c.cy);
      vignette_[static_cast<std::size_t>(y * c.width + x)] =
          static_cast<float>(1.0 - c.vignetting * r2 / rc2);
    }
  }
}

Eigen::Vector3d CameraRenderer::pixel_ray(double u, double v) const {
  const CameraModel& c = scene_.camera;
  const Eigen::Vector2d xd((u - c.cx) / c.fx, (v - c.cy) / c.fy);
  // Invert the distortion by Gauss-Newton on distort(x) = xd (numeric Jacobian).
  Eigen::Vector2d x = xd;
  for (int it = 0; it < 30; ++it) {
    const Eigen::Vector2d f = distort(c.distortion, x) - xd;
    if (f.norm() < 1e-14) break;
    constexpr double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (distort(c.distortion, x + Eigen::Vector2d(h, 0)) - distort(c.distortion, x)) / h;
    J.col(1) = (distort(c.distortion, x + Eigen::Vector2d(0, h)) - distort(c.distortion, x)) / h;
    x -= J.inverse() * f;
  }
  return Eigen::Vector3d(x.x(), x.y(), 1.0).normalized();
}

Eigen::Vector2d CameraRenderer::project(const Eigen::Vector3d& p) const {
  const CameraModel& c = scene_.camera;
  const Eigen::Vector2d xd = distort(c.distortion, Eigen::Vector2d(p.x() / p.z(), p.y() / p.z()));
  return {c.fx * xd.x() + c.cx, c.fy * xd.y() + c.cy};
}

std::vector<float> CameraRenderer::trace(const Isometry& T_world_camera, int step) const {
  const CameraModel& c = scene_.camera;
  std::vector<float> out(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height) * 3);
  step = std::max(1, step);
  // Bands of rows, each a multiple of the step so repeated pixels stay in one band.
  const int band = ((c.height + threads_ - 1) / threads_ + step - 1) / step * step;
  std::vector<std::thread> pool;
  for (int y0 = band; y0 < c.height; y0 += band) {
    pool.emplace_back([&, y0] { trace_rows(T_world_camera, step, y0, std::min(c.height, y0 + band), out); });
  }
  trace_rows(T_world_camera, step, 0, std::min(c.height, band), out);
  for (auto& t : pool) t.join();
  return out;
}

void CameraRenderer::trace_rows(const Isometry& T_world_camera, int step, int y0, int y1,
                                std::vector<float>& out) const {
  const CameraModel& c = scene_.camera;
  const Eigen::Matrix3d R = T_world_camera.linear();
  const Eigen::Vector3d o = T_world_camera.translation();
  const int W = c.width * ss_;
  const double inv_n = 1.0 / (ss_ * ss_);
  for (int y = y0; y < y1; ++y) {
    for (int x = 0; x < c.width; ++x) {
      if (step > 1 && (x % step != 0 || y % step != 0)) {
        const std::size_t src = static_cast<std::size_t>((y - y % step) * c.width + (x - x % step));
        const std::size_t dst = static_cast<std::size_t>(y * c.width + x);
        for (std::size_t k = 0; k < 3; ++k) out[dst * 3 + k] = out[src * 3 + k];
        continue;
      }
      Eigen::Vector3d acc = Eigen::Vector3d::Zero();
      for (int sy = 0; sy < ss_; ++sy) {
        for (int sx = 0; sx < ss_; ++sx) {
          const std::size_t ri = static_cast<std::size_t>(y * ss_ + sy) * static_cast<std::size_t>(W) +
                                 static_cast<std::size_t>(x * ss_ + sx);
          const Eigen::Vector3d d = R * rays_[ri].cast<double>();
          const auto hit = caster_.cast(o, d, 200.0);
          if (!hit) {
            acc += scene_.background;
            continue;
          }
          double shade = 1.0;
          if (hit->material == Material::Ordinary) {
            shade = c.ambient + (1.0 - c.ambient) * std::max(0.0, hit->normal.dot(c.light_dir));
          }
          acc += hit->colour * shade;
        }
      }
      const std::size_t pi = static_cast<std::size_t>(y * c.width + x);
      for (int k = 0; k < 3; ++k) out[pi * 3 + static_cast<std::size_t>(k)] = static_cast<float>(acc[k] * inv_n);
    }
  }
}

RgbImage CameraRenderer::finish(const std::vector<float>& traced, const SweepLight& light,
                                std::uint64_t noise_seed) const {
  const CameraModel& c = scene_.camera;
  RgbImage img;
  img.width = c.width;
  img.height = c.height;
  img.rgb.resize(static_cast<std::size_t>(c.width) * static_cast<std::size_t>(c.height) * 3);
  const Eigen::Vector3d gain = light.white_balance * light.gain;
  for (std::size_t pi = 0; pi < vignette_.size(); ++pi) {
    const double vig = vignette_[pi];
    for (std::size_t k = 0; k < 3; ++k) {
      double val = 255.0 * std::clamp(traced[pi * 3 + k] * gain[static_cast<int>(k)] * vig, 0.0, 1.0);
      if (c.noise_sigma > 0) val += c.noise_sigma * noise_at(noise_seed, pi * 3 + k);
      img.rgb[pi * 3 + k] = static_cast<std::uint8_t>(std::clamp(std::lround(val), 0L, 255L));
    }
  }
  return img;
}

RgbImage CameraRenderer::render(const Isometry& T_world_camera, const SweepLight& light,
                                std::uint64_t noise_seed) const {
  return finish(trace(T_world_camera), light, noise_seed);
}

}  // namespace lasercam::sim

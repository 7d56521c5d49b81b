// Occlusion-aware colouring (ws/colour.hpp). Pure: no files, no OpenCV.
#include "lasercam/ws/colour.hpp"

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>

#include "core/parallel.hpp"

namespace lasercam::ws {

Eigen::Vector3f sample_bilinear(const RgbImageView& image, double u, double v) {
  const double x = std::clamp(u, 0.0, static_cast<double>(image.width - 1));
  const double y = std::clamp(v, 0.0, static_cast<double>(image.height - 1));
  const int x0 = std::min(static_cast<int>(x), image.width - 1);
  const int y0 = std::min(static_cast<int>(y), image.height - 1);
  const int x1 = std::min(x0 + 1, image.width - 1);
  const int y1 = std::min(y0 + 1, image.height - 1);
  const float fx = static_cast<float>(x - x0);
  const float fy = static_cast<float>(y - y0);
  const std::uint8_t* p00 = image.pixel(x0, y0);
  const std::uint8_t* p10 = image.pixel(x1, y0);
  const std::uint8_t* p01 = image.pixel(x0, y1);
  const std::uint8_t* p11 = image.pixel(x1, y1);
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    const float top = static_cast<float>(p00[c]) * (1.0f - fx) + static_cast<float>(p10[c]) * fx;
    const float bot = static_cast<float>(p01[c]) * (1.0f - fx) + static_cast<float>(p11[c]) * fx;
    out[c] = top * (1.0f - fy) + bot * fy;
  }
  return out;
}

float centre_weight(double u, double v, int width, int height) {
  // Paper: "max value of 1 to pixels in the center of the image, and zero in borders.
  // A progressive linear function is then used for the rest."
  const double half_w = 0.5 * width;
  const double half_h = 0.5 * height;
  const double cu = 0.5 * (width - 1);
  const double cv = 0.5 * (height - 1);
  const double d = std::max(std::abs(u - cu) / half_w, std::abs(v - cv) / half_h);
  return d >= 1.0 ? 0.0f : static_cast<float>(1.0 - d);
}

CameraProjector::CameraProjector(const CameraModel& camera) : camera_(camera) {
  for (std::size_t i = 0; i < camera.distortion.size() && i < d_.size(); ++i) {
    d_[i] = camera.distortion[i];
  }
  // The valid field: where the radial map r -> r * radial(r) still increases. Beyond it a
  // distortion polynomial folds far-off points back into the image.
  double last = 0.0;
  max_r_ = 20.0;
  for (double r = 0.005; r < 20.0; r += 0.005) {
    const double rd = distort(Eigen::Vector2d(r, 0.0)).x();
    if (rd <= last) {
      max_r_ = r - 0.005;
      break;
    }
    last = rd;
  }
}

Eigen::Vector2d CameraProjector::distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  const double r4 = r2 * r2;
  const double r6 = r4 * r2;
  const double num = 1.0 + d_[0] * r2 + d_[1] * r4 + d_[4] * r6;
  const double den = 1.0 + d_[5] * r2 + d_[6] * r4 + d_[7] * r6;
  const double radial = num / den;
  const double xd = x * radial + 2.0 * d_[2] * x * y + d_[3] * (r2 + 2.0 * x * x) + d_[8] * r2 +
                    d_[9] * r4;
  const double yd = y * radial + d_[2] * (r2 + 2.0 * y * y) + 2.0 * d_[3] * x * y + d_[10] * r2 +
                    d_[11] * r4;
  return {xd, yd};
}

std::optional<Eigen::Vector2d> CameraProjector::project(const Eigen::Vector3d& p) const {
  if (p.z() <= 1e-6) return std::nullopt;
  const Eigen::Vector2d xy(p.x() / p.z(), p.y() / p.z());
  if (xy.squaredNorm() > max_r_ * max_r_) return std::nullopt;
  const Eigen::Vector2d d = distort(xy);
  const Eigen::Matrix3d& K = camera_.K;
  return Eigen::Vector2d(K(0, 0) * d.x() + K(0, 1) * d.y() + K(0, 2), K(1, 1) * d.y() + K(1, 2));
}

namespace {

double angle_between(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::atan2(static_cast<double>(a.cross(b).norm()), static_cast<double>(a.dot(b)));
}

double median(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

double grid_spacing(const Cloud& c) {
  const int rows = c.grid_rows;
  const int cols = c.grid_cols;
  std::vector<std::int64_t> at(static_cast<std::size_t>(rows) * cols, -1);
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (c.row[i] < rows && c.col[i] < cols) {
      at[static_cast<std::size_t>(c.row[i]) * cols + c.col[i]] = static_cast<std::int64_t>(i);
    }
  }
  std::vector<double> along_row, along_col;
  const std::size_t stride = std::max<std::size_t>(1, c.size() / 20000);
  for (std::size_t i = 0; i < c.size(); i += stride) {
    const int r = c.row[i];
    const int k = c.col[i];
    if (r >= rows || k >= cols) continue;
    if (k + 1 < cols) {
      const auto j = at[static_cast<std::size_t>(r) * cols + k + 1];
      if (j >= 0) along_row.push_back(angle_between(c.xyz[i], c.xyz[static_cast<std::size_t>(j)]));
    }
    if (r + 1 < rows) {
      const auto j = at[static_cast<std::size_t>(r + 1) * cols + k];
      if (j >= 0) along_col.push_back(angle_between(c.xyz[i], c.xyz[static_cast<std::size_t>(j)]));
    }
  }
  return std::max(median(along_row), median(along_col));
}

double solid_angle_spacing(const Cloud& c) {
  // Occupied cells of an azimuth x elevation histogram; the cell is coarsened until the
  // occupied cells hold several points each, so that they are filled, not sampled.
  const std::size_t n = c.size();
  for (double cell_deg = 0.25; cell_deg <= 16.0; cell_deg *= 2.0) {
    const double cell = cell_deg * std::numbers::pi / 180.0;
    const int n_az = static_cast<int>(std::ceil(2.0 * std::numbers::pi / cell));
    const int n_el = static_cast<int>(std::ceil(std::numbers::pi / cell));
    std::vector<std::uint8_t> occupied(static_cast<std::size_t>(n_az) * n_el, 0);
    std::size_t n_occ = 0;
    for (const auto& p : c.xyz) {
      const double r = p.norm();
      if (!(r > 1e-6)) continue;
      const double az = std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x())) +
                        std::numbers::pi;
      const double el = std::asin(std::clamp(static_cast<double>(p.z()) / r, -1.0, 1.0)) +
                        0.5 * std::numbers::pi;
      const int ia = std::min(n_az - 1, static_cast<int>(az / cell));
      const int ie = std::min(n_el - 1, static_cast<int>(el / cell));
      auto& o = occupied[static_cast<std::size_t>(ie) * n_az + ia];
      if (o == 0) {
        o = 1;
        ++n_occ;
      }
    }
    if (n_occ == 0) return 0.0;
    if (static_cast<double>(n) / static_cast<double>(n_occ) < 4.0 && cell_deg < 16.0) continue;
    double omega = 0.0;
    for (int ie = 0; ie < n_el; ++ie) {
      const double e0 = ie * cell - 0.5 * std::numbers::pi;
      const double e1 = std::min(e0 + cell, 0.5 * std::numbers::pi);
      const double cell_omega = cell * (std::sin(e1) - std::sin(e0));
      for (int ia = 0; ia < n_az; ++ia) {
        if (occupied[static_cast<std::size_t>(ie) * n_az + ia]) omega += cell_omega;
      }
    }
    return std::sqrt(omega / static_cast<double>(n));
  }
  return 0.0;
}

// Per-point projection result.
struct Projected {
  float u = 0.0f;
  float v = 0.0f;
  float depth = 0.0f;  // > 0 when the point projects in front of the camera
  float splat_px = 0.0f;
};

// Positive floats order like their bit patterns, so an atomic unsigned min is a depth min.
void atomic_min_depth(std::uint32_t& cell, float depth) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(depth);
  std::atomic_ref<std::uint32_t> ref(cell);
  std::uint32_t cur = ref.load(std::memory_order_relaxed);
  while (bits < cur && !ref.compare_exchange_weak(cur, bits, std::memory_order_relaxed)) {
  }
}

// The shared core: `project(p) -> optional (u, v, depth)` in the image's pixels;
// px_per_rad converts the angular spacing at unit depth to pixels.
template <typename ProjectFn>
ColourResult colour_core(const Cloud& cloud, const RgbImageView& image, ProjectFn&& project,
                         double px_per_rad, const ColourOptions& opt) {
  ColourResult res;
  res.cloud = cloud;
  Cloud& out = res.cloud;
  const std::size_t n = cloud.size();
  out.rgb.assign(n, Rgb{});
  out.weight.assign(n, Cloud::kNoColour);
  out.capture.assign(n, 0);
  res.stats.n_points = n;
  if (n == 0 || image.empty()) {
    res.stats.n_outside = n;
    return res;
  }

  const double alpha =
      opt.angular_spacing_rad > 0.0 ? opt.angular_spacing_rad : estimate_angular_spacing(cloud);
  res.stats.angular_spacing_rad = alpha;
  const int W = image.width;
  const int H = image.height;

  std::vector<Projected> proj(n);
  detail::parallel_chunks(n, 8192, opt.threads, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const Eigen::Vector3d p = cloud.xyz[i].cast<double>();
      const auto q = project(p);
      if (!q) continue;
      Projected& pr = proj[i];
      pr.u = static_cast<float>((*q)[0]);
      pr.v = static_cast<float>((*q)[1]);
      pr.depth = static_cast<float>((*q)[2]);
      // The point's footprint: its spacing in metres (angular spacing times its range from
      // the frame origin, near the laser), seen from the camera at its depth.
      const double spacing_m = alpha * p.norm();
      const double r_px = opt.splat_scale * px_per_rad * spacing_m / (*q)[2];
      pr.splat_px = static_cast<float>(std::clamp(r_px, opt.min_splat_px, opt.max_splat_px));
    }
  });

  auto inside = [&](const Projected& pr) {
    return pr.depth > 0.0f && pr.u >= -0.5f && pr.u < W - 0.5f && pr.v >= -0.5f &&
           pr.v < H - 0.5f;
  };

  // Depth buffer: every point in front of the camera whose disc reaches the image.
  std::vector<std::uint32_t> zbuf;
  if (opt.occlusion) {
    zbuf.assign(static_cast<std::size_t>(W) * H,
                std::bit_cast<std::uint32_t>(std::numeric_limits<float>::infinity()));
    detail::parallel_chunks(n, 4096, opt.threads, [&](std::size_t b, std::size_t e, int) {
      for (std::size_t i = b; i < e; ++i) {
        const Projected& pr = proj[i];
        if (!(pr.depth > 0.0f)) continue;
        const float rad = pr.splat_px;
        const int x0 = std::max(0, static_cast<int>(std::ceil(pr.u - rad)));
        const int x1 = std::min(W - 1, static_cast<int>(std::floor(pr.u + rad)));
        const int y0 = std::max(0, static_cast<int>(std::ceil(pr.v - rad)));
        const int y1 = std::min(H - 1, static_cast<int>(std::floor(pr.v + rad)));
        const float r2 = rad * rad;
        for (int y = y0; y <= y1; ++y) {
          const float dy = static_cast<float>(y) - pr.v;
          for (int x = x0; x <= x1; ++x) {
            const float dx = static_cast<float>(x) - pr.u;
            if (dx * dx + dy * dy > r2) continue;
            atomic_min_depth(zbuf[static_cast<std::size_t>(y) * W + x], pr.depth);
          }
        }
        // The pixel the point falls in is always covered, however small the disc.
        const int px = std::clamp(static_cast<int>(std::lround(pr.u)), 0, W - 1);
        const int py = std::clamp(static_cast<int>(std::lround(pr.v)), 0, H - 1);
        if (inside(pr)) atomic_min_depth(zbuf[static_cast<std::size_t>(py) * W + px], pr.depth);
      }
    });
  }

  std::atomic<std::size_t> n_col{0}, n_out{0}, n_occ{0};
  detail::parallel_chunks(n, 8192, opt.threads, [&](std::size_t b, std::size_t e, int) {
    std::size_t c = 0, o = 0, h = 0;
    for (std::size_t i = b; i < e; ++i) {
      const Projected& pr = proj[i];
      if (!inside(pr)) {
        ++o;
        continue;
      }
      if (opt.occlusion) {
        const int px = std::clamp(static_cast<int>(std::lround(pr.u)), 0, W - 1);
        const int py = std::clamp(static_cast<int>(std::lround(pr.v)), 0, H - 1);
        const float front = std::bit_cast<float>(zbuf[static_cast<std::size_t>(py) * W + px]);
        const double tol = opt.depth_tolerance_m + opt.depth_tolerance_per_m * pr.depth;
        if (static_cast<double>(pr.depth) > static_cast<double>(front) + tol) {
          ++h;
          continue;
        }
      }
      const Eigen::Vector3f c3 = sample_bilinear(image, pr.u, pr.v);
      out.rgb[i] = Rgb{static_cast<std::uint8_t>(std::lround(std::clamp(c3[0], 0.0f, 255.0f))),
                       static_cast<std::uint8_t>(std::lround(std::clamp(c3[1], 0.0f, 255.0f))),
                       static_cast<std::uint8_t>(std::lround(std::clamp(c3[2], 0.0f, 255.0f)))};
      out.weight[i] = centre_weight(pr.u, pr.v, W, H);
      out.capture[i] = opt.capture;
      ++c;
    }
    n_col += c;
    n_out += o;
    n_occ += h;
  });
  res.stats.n_coloured = n_col;
  res.stats.n_outside = n_out;
  res.stats.n_occluded = n_occ;
  return res;
}

}  // namespace

double estimate_angular_spacing(const Cloud& cloud) {
  if (cloud.size() < 2) return 0.0;
  if (cloud.has_grid() && cloud.grid_rows > 0 && cloud.grid_cols > 0) {
    const double a = grid_spacing(cloud);
    if (a > 0.0) return a;
  }
  return solid_angle_spacing(cloud);
}

ColourResult colorize(const Cloud& cloud, const RgbImageView& image, const CameraModel& camera,
                      const Isometry& T_camera_arm, const ColourOptions& options) {
  const CameraProjector projector(camera);
  const Eigen::Matrix3d R = T_camera_arm.linear();
  const Eigen::Vector3d t = T_camera_arm.translation();
  auto project = [&](const Eigen::Vector3d& p_arm) -> std::optional<Eigen::Vector3d> {
    const Eigen::Vector3d pc = R * p_arm + t;
    const auto uv = projector.project(pc);
    if (!uv) return std::nullopt;
    return Eigen::Vector3d(uv->x(), uv->y(), pc.z());
  };
  const double px_per_rad = 0.5 * (camera.K(0, 0) + camera.K(1, 1));
  return colour_core(cloud, image, project, px_per_rad, options);
}

std::optional<Eigen::Vector2d> virtual_pixel(const HomographyModel& h, const Eigen::Vector3d& p_arm,
                                             const Eigen::Vector3d& origin_arm) {
  const Eigen::Vector3d d = p_arm - origin_arm;
  if (d.x() <= 1e-6) return std::nullopt;
  return Eigen::Vector2d(h.focal_px * (-d.y() / d.x()) + h.cx, h.focal_px * (-d.z() / d.x()) + h.cy);
}

ColourResult colorize_homography(const Cloud& cloud, const RgbImageView& image,
                                 const HomographyModel& h, const ColourOptions& options,
                                 const Eigen::Vector3d& origin_arm) {
  auto project = [&](const Eigen::Vector3d& p) -> std::optional<Eigen::Vector3d> {
    const auto vp = virtual_pixel(h, p, origin_arm);
    if (!vp) return std::nullopt;
    const Eigen::Vector3d q = h.H * Eigen::Vector3d(vp->x(), vp->y(), 1.0);
    if (!(q.z() > 1e-12)) return std::nullopt;
    return Eigen::Vector3d(q.x() / q.z(), q.y() / q.z(), p.x() - origin_arm.x());
  };
  // Pixels per radian: the virtual focal length scaled by the homography's local scale.
  const double scale = std::sqrt(std::abs(h.H.topLeftCorner<2, 2>().determinant())) /
                       std::max(1e-12, std::abs(h.H(2, 2)));
  return colour_core(cloud, image, project, h.focal_px * scale, options);
}

Eigen::Vector3f srgb_to_lab(const Eigen::Vector3f& rgb255) {
  auto lin = [](float c) {
    const float s = std::clamp(c / 255.0f, 0.0f, 1.0f);
    return s <= 0.04045f ? s / 12.92f : std::pow((s + 0.055f) / 1.055f, 2.4f);
  };
  const float r = lin(rgb255[0]);
  const float g = lin(rgb255[1]);
  const float b = lin(rgb255[2]);
  // sRGB -> XYZ (D65), normalised by the white point.
  const float X = (0.4124564f * r + 0.3575761f * g + 0.1804375f * b) / 0.95047f;
  const float Y = 0.2126729f * r + 0.7151522f * g + 0.0721750f * b;
  const float Z = (0.0193339f * r + 0.1191920f * g + 0.9503041f * b) / 1.08883f;
  auto f = [](float t) {
    constexpr float d = 6.0f / 29.0f;
    return t > d * d * d ? std::cbrt(t) : t / (3.0f * d * d) + 4.0f / 29.0f;
  };
  const float fx = f(X), fy = f(Y), fz = f(Z);
  return {116.0f * fy - 16.0f, 500.0f * (fx - fy), 200.0f * (fy - fz)};
}

float delta_e76(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).norm(); }

}  // namespace lasercam::ws

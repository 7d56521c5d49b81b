#include "lasercam/ws/render.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <tuple>

namespace lasercam::ws {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::infinity();

// A robust extent: the 1st and 99th percentiles of a coordinate, so that a few stray
// points far away do not shrink the picture to a dot.
std::pair<float, float> robust_range(std::vector<float> v) {
  if (v.empty()) return {0.0f, 1.0f};
  const auto lo = static_cast<std::ptrdiff_t>(v.size() / 100);
  const auto hi = static_cast<std::ptrdiff_t>(v.size() - 1 - v.size() / 100);
  std::nth_element(v.begin(), v.begin() + lo, v.end());
  const float a = v[static_cast<std::size_t>(lo)];
  std::nth_element(v.begin(), v.begin() + hi, v.end());
  const float b = v[static_cast<std::size_t>(hi)];
  return {a, std::max(b, a + 1e-3f)};
}

// The intensity that maps to the top of the ramp: the cloud's largest, at least 1.
float intensity_max(const Cloud& cloud) {
  float imax = 1.0f;
  for (float v : cloud.intensity) imax = std::max(imax, v);
  return imax;
}

struct Projector {
  ViewKind view = ViewKind::kTop;
  Eigen::Matrix3f R = Eigen::Matrix3f::Identity();  // world -> camera rows (right, down, forward)
  Eigen::Vector3f eye = Eigen::Vector3f::Zero();
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  float scale = 1.0f;  // top: pixels per metre; perspective: focal length in pixels
  float cx = 0.0f, cy = 0.0f;

  // Pixel coordinates and depth (larger = farther); false when behind the camera.
  bool project(const Eigen::Vector3f& p, float& u, float& v, float& depth) const {
    if (view == ViewKind::kTop) {
      u = cx + (p.x() - centre.x()) * scale;
      v = cy - (p.y() - centre.y()) * scale;
      depth = -p.z();
      return true;
    }
    const Eigen::Vector3f q = R * (p - eye);
    if (q.z() <= 0.05f) return false;
    u = cx + scale * q.x() / q.z();
    v = cy + scale * q.y() / q.z();
    depth = q.z();
    return true;
  }
};

// A perceptually ordered ramp (dark blue - teal - green - yellow), t in [0, 1].
Rgb ramp(float t) {
  static constexpr std::array<std::array<float, 3>, 5> stops{{{68, 1, 84},
                                                               {59, 82, 139},
                                                               {33, 145, 140},
                                                               {94, 201, 98},
                                                               {253, 231, 37}}};
  t = std::clamp(t, 0.0f, 1.0f) * (stops.size() - 1);
  const auto i = std::min(static_cast<std::size_t>(t), stops.size() - 2);
  const float f = t - static_cast<float>(i);
  Rgb c;
  c.r = static_cast<std::uint8_t>(stops[i][0] + f * (stops[i + 1][0] - stops[i][0]));
  c.g = static_cast<std::uint8_t>(stops[i][1] + f * (stops[i + 1][1] - stops[i][1]));
  c.b = static_cast<std::uint8_t>(stops[i][2] + f * (stops[i + 1][2] - stops[i][2]));
  return c;
}

}  // namespace

Rgb point_colour(const Cloud& cloud, std::size_t i, ColourMode mode, const ColourScale& s) {
  const float h = (cloud.xyz[i].z() - s.z0) / (s.z1 - s.z0);
  switch (mode) {
    case ColourMode::kAuto:
      return cloud.coloured(i) ? cloud.rgb[i] : ramp(h);
    case ColourMode::kRgb:
      return cloud.coloured(i) ? cloud.rgb[i] : Rgb{150, 150, 150};
    case ColourMode::kHeight:
      return ramp(h);
    case ColourMode::kIntensity:
      return cloud.has_intensity() ? ramp(cloud.intensity[i] / s.imax) : ramp(h);
  }
  return ramp(h);
}

ColourScale colour_scale(const Cloud& cloud) {
  std::vector<float> zs;
  zs.reserve(cloud.size());
  for (const auto& p : cloud.xyz) {
    if (p.allFinite()) zs.push_back(p.z());
  }
  ColourScale s;
  std::tie(s.z0, s.z1) = robust_range(std::move(zs));
  s.imax = intensity_max(cloud);
  return s;
}

RgbImage render_cloud(const Cloud& cloud, const RenderOptions& opts, RenderStats* stats) {
  RgbImage img;
  img.width = std::max(opts.width, 16);
  img.height = std::max(opts.height, 16);
  img.data.assign(static_cast<std::size_t>(img.width) * img.height * 3, opts.background);
  RenderStats local;
  if (cloud.empty()) {
    if (stats != nullptr) *stats = local;
    return img;
  }

  const bool clip_top = !std::isnan(opts.max_z);
  std::vector<float> xs, ys, zs;
  xs.reserve(cloud.size());
  ys.reserve(cloud.size());
  zs.reserve(cloud.size());
  for (const auto& p : cloud.xyz) {
    if (!p.allFinite()) continue;
    if (clip_top && p.z() > opts.max_z) continue;
    xs.push_back(p.x());
    ys.push_back(p.y());
    zs.push_back(p.z());
  }
  const std::size_t n_used = xs.size();
  const auto [x0, x1] = robust_range(std::move(xs));
  const auto [y0, y1] = robust_range(std::move(ys));
  const auto [z0, z1] = robust_range(zs);

  Projector proj;
  proj.view = opts.view;
  proj.cx = 0.5f * static_cast<float>(img.width);
  proj.cy = 0.5f * static_cast<float>(img.height);
  proj.centre = Eigen::Vector3f(0.5f * (x0 + x1), 0.5f * (y0 + y1), 0.5f * (z0 + z1));
  float base_splat = 1.0f;
  float ref_depth = 1.0f;
  if (opts.view == ViewKind::kTop) {
    proj.scale = 0.95f * std::min(static_cast<float>(img.width) / (x1 - x0),
                                  static_cast<float>(img.height) / (y1 - y0));
  } else {
    const float radius = 0.5f * Eigen::Vector3f(x1 - x0, y1 - y0, z1 - z0).norm();
    const auto half_fov = static_cast<float>(opts.fov_deg * std::numbers::pi / 360.0);
    const float dist = 1.05f * radius / std::sin(half_fov);
    const auto az = static_cast<float>(opts.azimuth_deg * std::numbers::pi / 180.0);
    const auto el = static_cast<float>(opts.elevation_deg * std::numbers::pi / 180.0);
    const Eigen::Vector3f dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
    proj.eye = proj.centre + dist * dir;
    const Eigen::Vector3f forward = -dir;
    Eigen::Vector3f right = forward.cross(Eigen::Vector3f::UnitZ());
    if (right.norm() < 1e-6f) right = Eigen::Vector3f::UnitX();
    right.normalize();
    const Eigen::Vector3f down = forward.cross(right);
    proj.R.row(0) = right;
    proj.R.row(1) = down;
    proj.R.row(2) = forward;
    proj.scale = 0.5f * static_cast<float>(img.width) / std::tan(half_fov);
    ref_depth = dist;
  }
  if (opts.point_size_px > 0.0) {
    base_splat = static_cast<float>(opts.point_size_px);
  } else {
    // Splats large enough to close the gaps of an evenly spread cloud over half the image.
    const float area = 0.5f * static_cast<float>(img.width) * static_cast<float>(img.height);
    base_splat = std::clamp(2.4f * std::sqrt(area / static_cast<float>(std::max<std::size_t>(
                                                        n_used, 1))),
                            1.0f, 6.0f);
  }

  const std::size_t npx = static_cast<std::size_t>(img.width) * img.height;
  std::vector<float> zbuf(npx, kEmpty);
  std::vector<Rgb> cbuf(npx);
  const ColourScale scale{z0, z1, intensity_max(cloud)};

  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    if (!p.allFinite()) continue;
    if (clip_top && p.z() > opts.max_z) continue;
    float u = 0, v = 0, depth = 0;
    if (!proj.project(p, u, v, depth)) continue;
    const Rgb c = point_colour(cloud, i, opts.colour, scale);
    float splat = base_splat;
    if (opts.view == ViewKind::kPerspective) {
      splat = std::clamp(base_splat * ref_depth / depth, 1.0f, 4.0f * base_splat);
    }
    const int r = std::max(0, static_cast<int>(std::lround(0.5f * (splat - 1.0f))));
    const int ui = static_cast<int>(std::lround(u));
    const int vi = static_cast<int>(std::lround(v));
    if (ui + r < 0 || vi + r < 0 || ui - r >= img.width || vi - r >= img.height) continue;
    ++local.points_drawn;
    for (int dy = -r; dy <= r; ++dy) {
      const int y = vi + dy;
      if (y < 0 || y >= img.height) continue;
      for (int dx = -r; dx <= r; ++dx) {
        const int x = ui + dx;
        if (x < 0 || x >= img.width) continue;
        const std::size_t k = static_cast<std::size_t>(y) * img.width + x;
        if (depth < zbuf[k]) {
          zbuf[k] = depth;
          cbuf[k] = c;
        }
      }
    }
  }

  // Depth shading: darken pixels that lie behind their neighbours (eye-dome lighting idea),
  // which outlines edges and steps without normals.
  const float depth_unit = opts.view == ViewKind::kTop ? std::max(z1 - z0, 0.5f) * 0.05f : 0.0f;
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * img.width + x;
      if (zbuf[k] == kEmpty) continue;
      ++local.pixels_covered;
      float shade = 1.0f;
      if (opts.shade) {
        float response = 0.0f;
        static constexpr std::array<std::array<int, 2>, 4> offs{{{2, 0}, {-2, 0}, {0, 2}, {0, -2}}};
        for (const auto& o : offs) {
          const int xx = x + o[0];
          const int yy = y + o[1];
          if (xx < 0 || yy < 0 || xx >= img.width || yy >= img.height) continue;
          const float zn = zbuf[static_cast<std::size_t>(yy) * img.width + xx];
          if (zn == kEmpty) continue;
          const float dz = opts.view == ViewKind::kTop
                               ? (zbuf[k] - zn) / depth_unit
                               : std::log(zbuf[k] / zn) * 20.0f;
          response += std::max(0.0f, dz);
        }
        shade = std::exp(-0.35f * response);
        shade = 0.35f + 0.65f * shade;
      }
      std::uint8_t* px = img.at(x, y);
      px[0] = static_cast<std::uint8_t>(static_cast<float>(cbuf[k].r) * shade);
      px[1] = static_cast<std::uint8_t>(static_cast<float>(cbuf[k].g) * shade);
      px[2] = static_cast<std::uint8_t>(static_cast<float>(cbuf[k].b) * shade);
    }
  }
  local.top_centre = proj.centre.head<2>();
  local.top_scale = opts.view == ViewKind::kTop ? proj.scale : 0.0f;
  if (stats != nullptr) *stats = local;
  return img;
}

void draw_disc(RgbImage& img, Eigen::Vector2f c, float radius, Rgb colour) {
  const int r = static_cast<int>(std::ceil(radius));
  const int cx = static_cast<int>(std::lround(c.x()));
  const int cy = static_cast<int>(std::lround(c.y()));
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const int x = cx + dx;
      const int y = cy + dy;
      if (x < 0 || y < 0 || x >= img.width || y >= img.height) continue;
      if (static_cast<float>(dx * dx + dy * dy) > radius * radius) continue;
      std::uint8_t* px = img.at(x, y);
      px[0] = colour.r;
      px[1] = colour.g;
      px[2] = colour.b;
    }
  }
}

void draw_line(RgbImage& img, Eigen::Vector2f a, Eigen::Vector2f b, Rgb colour, int thickness) {
  const float len = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(len)));
  const float radius = 0.5f * static_cast<float>(std::max(thickness, 1));
  for (int i = 0; i <= steps; ++i) {
    const Eigen::Vector2f p = a + (b - a) * (static_cast<float>(i) / static_cast<float>(steps));
    draw_disc(img, p, radius, colour);
  }
}

Result<RenderOptions> parse_view(const std::string& spec, RenderOptions base) {
  if (spec == "top") {
    base.view = ViewKind::kTop;
    return base;
  }
  if (spec.rfind("persp", 0) == 0) {
    base.view = ViewKind::kPerspective;
    if (spec.size() == 5) return base;
    // persp:AZ:EL
    std::istringstream in(spec.substr(5));
    char c1 = 0, c2 = 0;
    double az = 0, el = 0;
    if ((in >> c1 >> az >> c2 >> el) && c1 == ':' && c2 == ':' && in.peek() == EOF &&
        el > -90 && el < 90) {
      base.azimuth_deg = az;
      base.elevation_deg = el;
      return base;
    }
  }
  return fail("view '", spec,
              "': expected top, persp or persp:AZIMUTH:ELEVATION (degrees, elevation in "
              "(-90, 90))");
}

}  // namespace lasercam::ws

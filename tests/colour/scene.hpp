// Synthetic scenes for the colour tests: a laser at the arm origin scanning a wall, a floor
// and a box in front of the wall, and a camera offset from the laser that renders the same
// scene, so that the wall behind the box is seen by the laser but hidden from the camera.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/colour.hpp"

namespace lasercam::ws::test {

enum class Surface { kNone, kWall, kFloor, kBox };

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  Surface s = Surface::kNone;
};

struct WallBoxScene {
  double wall_x = 6.0;
  double floor_z = -1.0;
  Eigen::Vector3d box_min{3.5, -0.4, -0.4};
  Eigen::Vector3d box_max{4.0, 0.4, 0.4};
  Rgb wall{40, 80, 200};
  Rgb floor{150, 150, 150};
  Rgb box{220, 30, 30};

  // First surface along o + t d (arm frame), t > 1e-9.
  [[nodiscard]] Hit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) const {
    Hit h;
    if (d.x() > 1e-12) {
      const double t = (wall_x - o.x()) / d.x();
      if (t > 1e-9 && t < h.t) h = {t, Surface::kWall};
    }
    if (d.z() < -1e-12) {
      const double t = (floor_z - o.z()) / d.z();
      if (t > 1e-9 && t < h.t && (o + t * d).x() < wall_x) h = {t, Surface::kFloor};
    }
    double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d[a]) < 1e-12) {
        if (o[a] < box_min[a] || o[a] > box_max[a]) miss = true;
        continue;
      }
      double ta = (box_min[a] - o[a]) / d[a];
      double tb = (box_max[a] - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (!miss && t0 <= t1 && t0 > 1e-9 && t0 < h.t) h = {t0, Surface::kBox};
    return h;
  }

  [[nodiscard]] Rgb colour(Surface s) const {
    switch (s) {
      case Surface::kWall: return wall;
      case Surface::kFloor: return floor;
      case Surface::kBox: return box;
      default: return Rgb{};
    }
  }
};

// Camera looking along arm +x (optical z = arm x, x = -arm y, y = -arm z) from centre c_arm.
inline Isometry camera_looking_forward(const Eigen::Vector3d& c_arm) {
  Eigen::Matrix3d R;
  R << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  Isometry T = Isometry::Identity();
  T.linear() = R;
  T.translation() = -R * c_arm;
  return T;
}

inline CameraModel simple_camera(int w = 640, int h = 480, double f = 500.0) {
  CameraModel cam;
  cam.K << f, 0, 0.5 * (w - 1), 0, f, 0.5 * (h - 1), 0, 0, 1;
  cam.width = w;
  cam.height = h;
  return cam;
}

// The scene as the camera sees it (no distortion).
inline RgbImage render(const WallBoxScene& scene, const CameraModel& cam,
                       const Isometry& T_camera_arm) {
  RgbImage img(cam.width, cam.height);
  const Isometry T_arm_camera = T_camera_arm.inverse();
  const Eigen::Vector3d o = T_arm_camera.translation();
  for (int y = 0; y < cam.height; ++y) {
    for (int x = 0; x < cam.width; ++x) {
      const Eigen::Vector3d dc((x - cam.K(0, 2)) / cam.K(0, 0), (y - cam.K(1, 2)) / cam.K(1, 1), 1);
      const Hit h = scene.cast(o, T_arm_camera.linear() * dc);
      img.set(x, y, scene.colour(h.s));
    }
  }
  return img;
}

struct ScannedCloud {
  Cloud cloud;
  std::vector<Surface> surface;
};

// The laser at the arm origin: a grid of rays, step_deg apart in azimuth and elevation.
inline ScannedCloud scan(const WallBoxScene& scene, double half_az_deg = 30.0,
                         double half_el_deg = 22.0, double step_deg = 0.25) {
  ScannedCloud sc;
  const int n_az = static_cast<int>(std::lround(2 * half_az_deg / step_deg)) + 1;
  const int n_el = static_cast<int>(std::lround(2 * half_el_deg / step_deg)) + 1;
  sc.cloud.grid_rows = n_el;
  sc.cloud.grid_cols = n_az;
  for (int r = 0; r < n_el; ++r) {
    for (int c = 0; c < n_az; ++c) {
      const double az = deg_to_rad(-half_az_deg + c * step_deg);
      const double el = deg_to_rad(-half_el_deg + r * step_deg);
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az),
                              std::sin(el));
      const Hit h = scene.cast(Eigen::Vector3d::Zero(), d);
      if (h.s == Surface::kNone) continue;
      sc.cloud.xyz.push_back((h.t * d).cast<float>());
      sc.cloud.row.push_back(static_cast<std::uint16_t>(r));
      sc.cloud.col.push_back(static_cast<std::uint16_t>(c));
      sc.surface.push_back(h.s);
    }
  }
  return sc;
}

}  // namespace lasercam::ws::test

// Synthetic structured scenes for registration tests and benchmarks: axis-aligned boxes
// (a room seen from inside, obstacles from outside) ray cast by a tilting 2D scanner into an
// organised sweep (rows = tilt steps, cols = beams), with Gaussian range noise.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::test {

struct Box {
  Eigen::Vector3d lo, hi;
  bool inside = false;  // the sensor is inside it (a room or a corridor)
};

struct Scene {
  std::vector<Box> boxes;
};

struct Scanner {
  double az_min_deg = -90.0, az_max_deg = 90.0, az_step_deg = 0.5;   // beams
  double el_min_deg = -45.0, el_max_deg = 40.0, el_step_deg = 0.5;   // tilt steps
  double max_range_m = 16.0;
  double noise_m = 0.01;
  unsigned seed = 1;
};

// Distance along the ray to the nearest surface, or infinity.
inline double cast(const Scene& s, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const Box& b : s.boxes) {
    double tn = -std::numeric_limits<double>::infinity();
    double tf = std::numeric_limits<double>::infinity();
    bool miss = false;
    for (int a = 0; a < 3; ++a) {
      if (std::abs(d(a)) < 1e-12) {
        if (o(a) < b.lo(a) || o(a) > b.hi(a)) miss = true;
        continue;
      }
      double t1 = (b.lo(a) - o(a)) / d(a);
      double t2 = (b.hi(a) - o(a)) / d(a);
      if (t1 > t2) std::swap(t1, t2);
      tn = std::max(tn, t1);
      tf = std::min(tf, t2);
    }
    if (miss || tn > tf) continue;
    const double t = b.inside ? tf : tn;
    if (t > 1e-6) best = std::min(best, t);
  }
  return best;
}

// A sweep from sensor pose T_world_sensor, in the sensor frame (x forward, z up).
inline ws::Cloud sweep(const Scene& s, const Eigen::Isometry3d& T_world_sensor, const Scanner& sc) {
  ws::Cloud c;
  const int cols = static_cast<int>(std::lround((sc.az_max_deg - sc.az_min_deg) / sc.az_step_deg)) + 1;
  const int rows = static_cast<int>(std::lround((sc.el_max_deg - sc.el_min_deg) / sc.el_step_deg)) + 1;
  c.grid_rows = rows;
  c.grid_cols = cols;
  std::mt19937 rng(sc.seed);
  std::normal_distribution<double> noise(0.0, sc.noise_m);
  const Eigen::Vector3d o = T_world_sensor.translation();
  const double k = std::numbers::pi / 180.0;
  for (int r = 0; r < rows; ++r) {
    const double el = (sc.el_min_deg + r * sc.el_step_deg) * k;
    for (int col = 0; col < cols; ++col) {
      const double az = (sc.az_min_deg + col * sc.az_step_deg) * k;
      const Eigen::Vector3d ds(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const Eigen::Vector3d dw = T_world_sensor.linear() * ds;
      const double t = cast(s, o, dw);
      if (!(t < sc.max_range_m)) continue;
      const double rr = t + noise(rng);
      c.xyz.push_back((ds * rr).cast<float>());
      c.row.push_back(static_cast<std::uint16_t>(r));
      c.col.push_back(static_cast<std::uint16_t>(col));
    }
  }
  return c;
}

// A 12 x 9 x 3 m room with furniture that breaks its symmetry.
inline Scene room() {
  Scene s;
  s.boxes.push_back({{-4, -4.5, 0}, {8, 4.5, 3}, true});
  s.boxes.push_back({{5.0, 2.5, 0}, {6.2, 4.5, 2.0}, false});    // cabinet
  s.boxes.push_back({{2.5, -2.0, 0}, {4.0, -1.2, 0.75}, false});  // table
  s.boxes.push_back({{3.0, 1.0, 0}, {3.4, 1.4, 3}, false});       // pillar
  s.boxes.push_back({{6.5, -4.5, 0}, {8.0, -2.5, 1.2}, false});   // counter
  s.boxes.push_back({{-1.0, 3.6, 0.8}, {1.5, 4.5, 1.8}, false});  // shelf
  return s;
}

// A long featureless corridor (2.2 m wide, 2.6 m high) whose ends lie beyond the range.
inline Scene corridor() {
  Scene s;
  s.boxes.push_back({{-60, -1.1, 0}, {60, 1.1, 2.6}, true});
  return s;
}

inline ws::Cloud unorganised(ws::Cloud c) {
  c.row.clear();
  c.col.clear();
  c.grid_rows = c.grid_cols = 0;
  std::mt19937 rng(7);
  std::shuffle(c.xyz.begin(), c.xyz.end(), rng);
  return c;
}

inline Eigen::Isometry3d pose(double x, double y, double z, double roll_deg, double pitch_deg,
                              double yaw_deg) {
  const double k = std::numbers::pi / 180.0;
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = (Eigen::AngleAxisd(yaw_deg * k, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(pitch_deg * k, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(roll_deg * k, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(x, y, z);
  return T;
}

inline double rot_err_deg(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle() * 180.0 / std::numbers::pi;
}
inline double trans_err_m(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return (A.translation() - B.translation()).norm();
}

}  // namespace lasercam::test

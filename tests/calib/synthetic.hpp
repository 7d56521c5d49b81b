// Synthetic calibration scenes: a sweep-like cloud (rays from the laser at the arm origin,
// range noise, retro-reflective discs with reflectivity 3 on a wall with 0) and the camera
// image of the same discs rendered with OpenCV through a distorting lens at a known
// T_camera_arm, with sensor noise and JPEG compression.
#pragma once

#include <cstdint>
#include <vector>

#include "lasercam/ws/calib.hpp"

namespace lasercam::ws::calib::synth {

struct Disc {
  Eigen::Vector3d centre;  // arm frame
  Eigen::Vector3d normal;  // unit, towards the sensors
  double radius = 0.1;
};

struct Rig {
  CameraModel camera;
  Isometry T_camera_arm;
};

struct SweepParams {
  double az_min_deg = -55, az_max_deg = 55, az_step_deg = 0.5;
  double tilt_min_deg = -35, tilt_max_deg = 35, tilt_step_deg = 0.3;
  double range_noise_m = 0.01;
  double wall_x_m = 8.0;
};

struct ImageParams {
  double pixel_noise = 3.0;
  int jpeg_quality = 90;
  bool draw_distractors = true;
};

// 640x480, f = 520 px, k1 = -0.28: a wide-ish webcam; the camera 10 cm above and a little to
// the side of the laser, looking along the arm's x axis with a slight misalignment.
Rig default_rig();

// n discs at depths in [zmin, zmax] spread over the camera's view, separated in the image.
std::vector<Disc> random_discs(const Rig& rig, int n, double zmin, double zmax, std::uint32_t seed,
                               double radius = 0.1);
// Discs on one plane at depth z (x in the arm frame), at the given pixel positions (ideal).
std::vector<Disc> discs_at_pixels(const Rig& rig, const std::vector<Eigen::Vector2d>& px,
                                  const std::vector<double>& depth, double radius = 0.1);

Cloud render_sweep(const std::vector<Disc>& discs, const SweepParams& p, std::uint32_t seed);
RgbImage render_image(const Rig& rig, const std::vector<Disc>& discs, const ImageParams& p, std::uint32_t seed);

Capture make_capture(const Rig& rig, const std::vector<Disc>& discs, std::uint32_t seed,
                     const SweepParams& sp = {}, const ImageParams& ip = {});

}  // namespace lasercam::ws::calib::synth

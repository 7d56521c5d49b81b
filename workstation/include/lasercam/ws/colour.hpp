// Colouring a laser cloud from one camera image (docs/colour.md).
//
// A pure function of (cloud in the frame T_camera_arm maps from, RGB image, camera model,
// T_camera_arm): each point is projected with the intrinsics and distortion, its colour is
// sampled bilinearly, and it keeps the paper's weight (1 at the image centre, falling
// linearly to 0 at the borders). Points hidden from the camera behind a nearer surface are
// found with a depth buffer: every point is splatted as a disc whose size follows the
// cloud's angular spacing, and a point is visible when it is no deeper than the buffer plus
// a tolerance that grows with range. Points outside the image, behind the camera or hidden
// get Cloud::kNoColour (their rgb is left 0 0 0 but means nothing).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/image.hpp"

namespace lasercam::ws {

// Pixel convention: pixel (x, y) has its centre at (x, y); the image spans
// [-0.5, width - 0.5] x [-0.5, height - 0.5].

// Bilinear interpolation between the four nearest pixel centres (clamped at the edges).
[[nodiscard]] Eigen::Vector3f sample_bilinear(const RgbImageView& image, double u, double v);

// The paper's weight: 1 at the image centre, falling linearly to 0 at the borders
// (w = 1 - max(|u - cu| / half_width, |v - cv| / half_height)); 0 outside.
[[nodiscard]] float centre_weight(double u, double v, int width, int height);

// Pinhole + OpenCV distortion (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]]) of a point in the
// camera frame. Empty when the point is behind the camera or outside the lens' valid field
// (where the polynomial would fold far points back into the image).
class CameraProjector {
 public:
  explicit CameraProjector(const CameraModel& camera);
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera) const;
  // Normalised image coordinates -> distorted normalised coordinates.
  [[nodiscard]] Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;
  [[nodiscard]] const CameraModel& camera() const { return camera_; }
  [[nodiscard]] double max_radius() const { return max_r_; }

 private:
  CameraModel camera_;
  std::array<double, 12> d_{};
  double max_r_ = 0.0;  // largest valid undistorted radius (normalised), with margin
};

struct ColourOptions {
  bool occlusion = true;
  // Angular spacing of the cloud's points seen from the frame origin (radians); 0 = estimate
  // it (from the scan grid when the cloud has one, else from the solid angle it covers).
  double angular_spacing_rad = 0.0;
  // Splat disc radius = splat_scale * spacing projected into the image (pixels), clamped.
  double splat_scale = 0.75;
  double min_splat_px = 0.5;
  double max_splat_px = 12.0;
  // Depth tolerance = depth_tolerance_m + depth_tolerance_per_m * depth (metres).
  double depth_tolerance_m = 0.03;
  double depth_tolerance_per_m = 0.02;
  std::uint16_t capture = 0;  // written into Cloud::capture for every coloured point
  int threads = 0;            // 0 = all cores
};

struct ColourStats {
  std::size_t n_points = 0;
  std::size_t n_coloured = 0;
  std::size_t n_outside = 0;   // behind the camera or outside the image
  std::size_t n_occluded = 0;  // inside the image but hidden by a nearer surface
  double angular_spacing_rad = 0.0;  // used for the splats
};

struct ColourResult {
  Cloud cloud;  // the input with rgb, weight and capture set
  ColourStats stats;
};

// Colours `cloud` (frame "arm": T_camera_arm maps it into the camera) from `image`.
// The image must have the camera model's size.
[[nodiscard]] ColourResult colorize(const Cloud& cloud, const RgbImageView& image,
                                    const CameraModel& camera, const Isometry& T_camera_arm,
                                    const ColourOptions& options = {});

// The paper's mapping: the point's pixel in the virtual pinhole image of the laser cloud
// (virtual_pixel), then the homography to the camera image. No lens model; occlusion uses
// the virtual camera's depth. The virtual camera is calib::VirtualImage's: centre origin_arm
// (the laser's origin, T_arm_laser's translation, as `lasercam calibrate` renders it),
// looking along arm x (arm frame: x forward, y left, z up), so with d = p - origin_arm:
// u = f * (-d.y / d.x) + cx, v = f * (-d.z / d.x) + cy.
[[nodiscard]] std::optional<Eigen::Vector2d> virtual_pixel(
    const HomographyModel& h, const Eigen::Vector3d& p_arm,
    const Eigen::Vector3d& origin_arm = Eigen::Vector3d::Zero());
[[nodiscard]] ColourResult colorize_homography(
    const Cloud& cloud, const RgbImageView& image, const HomographyModel& h,
    const ColourOptions& options = {}, const Eigen::Vector3d& origin_arm = Eigen::Vector3d::Zero());

// Angular spacing (radians) of the points seen from the origin of their frame: the median
// angle between grid neighbours (the coarser of the two grid directions), or for
// unorganised clouds sqrt(solid angle covered / points).
[[nodiscard]] double estimate_angular_spacing(const Cloud& cloud);

// sRGB (0..255) -> CIELAB (D65), and the CIE76 colour difference.
[[nodiscard]] Eigen::Vector3f srgb_to_lab(const Eigen::Vector3f& rgb255);
[[nodiscard]] float delta_e76(const Eigen::Vector3f& lab_a, const Eigen::Vector3f& lab_b);

}  // namespace lasercam::ws

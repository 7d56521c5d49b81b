// The calibration file (calib.yaml, OpenCV FileStorage) and the simulator's ground truth
// (rig.yaml) share this content: camera intrinsics and distortion, and T_camera_arm. The
// files of these values (calibration, camera.yaml, a rig TOML's camera) are read and written
// here, in one io unit (src/core/calibration_io.cpp); the stages take and return values.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/transform.hpp"

namespace lasercam::ws {

struct CameraModel {
  Eigen::Matrix3d K = Eigen::Matrix3d::Identity();  // camera_matrix, pixels
  std::vector<double> distortion;                    // OpenCV order: k1 k2 p1 p2 [k3 ...]
  int width = 0;
  int height = 0;
};

// The paper's method: a projective map from the laser's virtual pinhole image to the camera.
struct HomographyModel {
  Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // camera pixel ~ H * virtual pixel
  double focal_px = 0.0;                             // virtual image: u = f X/Z + cx
  int width = 0;
  int height = 0;
  double cx = 0.0;
  double cy = 0.0;
};

// How a calibration was made, and so how it maps an arm-frame point to a pixel: kPnp
// (`lasercam calibrate`'s 6-DoF fit) and kTruth (the simulator's rig.yaml, a file without a
// method) through the camera model and T_camera_arm; kHomography (the paper's method)
// through the laser's virtual image and the homography. In the file: `method: pnp`,
// `homography` or `truth`.
enum class CalibrationMethod { kPnp, kHomography, kTruth };

[[nodiscard]] constexpr const char* calibration_method_name(CalibrationMethod m) {
  switch (m) {
    case CalibrationMethod::kPnp: return "pnp";
    case CalibrationMethod::kHomography: return "homography";
    case CalibrationMethod::kTruth: return "truth";
  }
  return "pnp";
}
[[nodiscard]] constexpr std::optional<CalibrationMethod> parse_calibration_method(std::string_view name) {
  for (const auto m : {CalibrationMethod::kPnp, CalibrationMethod::kHomography, CalibrationMethod::kTruth}) {
    if (name == calibration_method_name(m)) return m;
  }
  return std::nullopt;
}

struct Calibration {
  CameraModel camera;
  Isometry T_camera_arm = Isometry::Identity();
  CalibrationMethod method = CalibrationMethod::kPnp;
  double rms_px = 0.0;
  double heldout_rms_px = 0.0;
  int n_correspondences = 0;
  std::optional<HomographyModel> homography;  // method == kHomography
  std::optional<Isometry> T_arm_laser;         // present in the simulator's rig.yaml
};

// OpenCV FileStorage YAML. Errors name the file and the missing or malformed field.
Result<Calibration> read_calibration(const std::string& path);
Result<void> write_calibration(const Calibration& calib, const std::string& path);

// camera.yaml (OpenCV FileStorage: camera_matrix, distortion_coefficients, image_width,
// image_height, rms_px), from `lasercam intrinsics`. The reader also takes a calib.yaml or
// the simulator's rig.yaml. Errors name the file and the field.
Result<CameraModel> read_camera_model(const std::string& path);
Result<void> write_camera_model(const CameraModel& camera, double rms_px, const std::string& path);

// The camera intrinsics of a rig TOML (a --rig file): its [camera] table's fx, fy, cx, cy,
// width, height and distortion, as sim/scenes/robot.toml has them; nullopt when the file has
// no [camera] table or one without fx (a daemon config's [camera] device table). The rig
// itself is lasercam::load_rig's. Errors name the file, line and key.
Result<std::optional<CameraModel>> read_rig_camera(const std::string& rig_path);

}  // namespace lasercam::ws

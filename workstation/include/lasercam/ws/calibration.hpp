// The calibration file (calib.yaml, OpenCV FileStorage) and the simulator's ground truth
// (rig.yaml) share this content: camera intrinsics and distortion, and T_camera_arm.
#pragma once

#include <optional>
#include <string>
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

struct Calibration {
  CameraModel camera;
  Isometry T_camera_arm = Isometry::Identity();
  std::string method = "pnp";  // "pnp" | "homography" | "truth"
  double rms_px = 0.0;
  double heldout_rms_px = 0.0;
  int n_correspondences = 0;
  std::optional<HomographyModel> homography;  // method == "homography"
  std::optional<Isometry> T_arm_laser;         // present in the simulator's rig.yaml
};

// OpenCV FileStorage YAML. Errors name the file and the missing or malformed field.
Result<Calibration> read_calibration(const std::string& path);
Result<void> write_calibration(const Calibration& calib, const std::string& path);

}  // namespace lasercam::ws

// Correspondence search between two sets of 2D centroids, and pixel conversions; shared by the
// calibration methods.
#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lasercam/ws/calib.hpp"

namespace lasercam::ws::calib::detail {

struct Pair2d {
  int capture = 0;
  int i = 0;  // index in the first set
  int j = 0;  // index in the second set
  Eigen::Vector2d a = Eigen::Vector2d::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  int reflector = -1;  // the pairing's reflector (CaptureFindings::reflectors), if it chose the pair
};

// Distorted pixels to the pixels of the ideal (undistorted) pinhole camera with the same K.
std::vector<Eigen::Vector2d> ideal_pixels(const CameraModel& cam, const std::vector<Eigen::Vector2d>& px);
// The reverse: an ideal pixel to where the real lens images it.
Eigen::Vector2d distort_ideal(const CameraModel& cam, const Eigen::Vector2d& ideal);

// Mutual nearest neighbours of pred[i] among obs within tol: (i, j) pairs.
std::vector<std::pair<int, int>> mutual_nearest(const std::vector<Eigen::Vector2d>& pred,
                                                const std::vector<bool>& valid,
                                                const std::vector<Eigen::Vector2d>& obs, double tol);

// Matches a (laser virtual image) to b (camera image) with no prior: the best similarity from
// two pairs (rotation within 45 degrees), then refined by homographies; tol in b's pixels.
std::vector<std::pair<int, int>> match_2d(const std::vector<Eigen::Vector2d>& a,
                                          const std::vector<Eigen::Vector2d>& b, double tol);

}  // namespace lasercam::ws::calib::detail

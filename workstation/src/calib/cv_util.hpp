// Conversions between the calibration's plain types and OpenCV, for the calib .cpp files only.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "lasercam/ws/calib.hpp"

namespace lasercam::ws::calib::detail {

// Views of the workstation's images (no copy); the image must outlive the Mat. The RGB view
// is R G B: OpenCV calls that take an order are told so (COLOR_RGB2HSV, COLOR_RGB2BGR).
inline cv::Mat as_mat(const RgbImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
}
inline cv::Mat as_mat(const GreyImage& img) {
  return cv::Mat(img.height, img.width, CV_8UC1, const_cast<std::uint8_t*>(img.data.data()));
}

// An 8-bit, 1-channel matrix as a grey image (a copy).
inline GreyImage grey_of_mat(const cv::Mat& m) {
  GreyImage img(m.cols, m.rows);
  cv::Mat view = as_mat(img);
  m.copyTo(view);
  return img;
}

inline cv::Mat camera_matrix(const CameraModel& cam) {
  cv::Mat K(3, 3, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) K.at<double>(r, c) = cam.K(r, c);
  }
  return K;
}

inline cv::Mat distortion(const CameraModel& cam) {
  cv::Mat D(1, static_cast<int>(cam.distortion.size()), CV_64F);
  for (std::size_t i = 0; i < cam.distortion.size(); ++i) {
    D.at<double>(0, static_cast<int>(i)) = cam.distortion[i];
  }
  return cam.distortion.empty() ? cv::Mat::zeros(1, 5, CV_64F) : D;
}

// Distorted pixels to undistorted normalised coordinates (x/z, y/z).
std::vector<Eigen::Vector2d> undistort_normalised(const CameraModel& cam,
                                                  const std::vector<Eigen::Vector2d>& px);

}  // namespace lasercam::ws::calib::detail

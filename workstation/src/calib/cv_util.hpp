// Conversions between the calibration's plain types and OpenCV, for the calib .cpp files only.
#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "lasercam/ws/calib.hpp"

namespace lasercam::ws::calib::detail {

// A view of img (no copy); the Image must outlive the Mat.
inline cv::Mat as_mat(const Image& img) {
  return cv::Mat(img.height, img.width, img.channels == 3 ? CV_8UC3 : CV_8UC1,
                 const_cast<std::uint8_t*>(img.data.data()));
}

inline Image from_mat(const cv::Mat& m) {
  Image img;
  cv::Mat c = m.isContinuous() ? m : m.clone();
  img.width = c.cols;
  img.height = c.rows;
  img.channels = c.channels();
  img.data.assign(c.data, c.data + c.total() * c.elemSize());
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

// Undistortion and projection through a camera model (OpenCV's calib3d).
#include <opencv2/calib3d.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib {

namespace detail {
std::vector<Eigen::Vector2d> undistort_normalised(const CameraModel& cam,
                                                  const std::vector<Eigen::Vector2d>& px) {
  std::vector<Eigen::Vector2d> out;
  if (px.empty()) return out;
  std::vector<cv::Point2d> in;
  in.reserve(px.size());
  for (const auto& p : px) in.emplace_back(p.x(), p.y());
  std::vector<cv::Point2d> und;
  cv::undistortPoints(in, und, camera_matrix(cam), distortion(cam), cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 50, 1e-12));
  for (const auto& p : und) out.emplace_back(p.x, p.y);
  return out;
}
}  // namespace detail

std::optional<Eigen::Vector2d> project(const CameraModel& camera, const Isometry& T_camera_arm,
                                       const Eigen::Vector3d& p_arm) {
  const Eigen::Vector3d pc = T_camera_arm * p_arm;
  if (pc.z() <= 1e-6) return std::nullopt;
  std::vector<cv::Point3d> obj{{pc.x(), pc.y(), pc.z()}};
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), detail::camera_matrix(camera),
                    detail::distortion(camera), img);
  return Eigen::Vector2d(img[0].x, img[0].y);
}

}  // namespace lasercam::ws::calib

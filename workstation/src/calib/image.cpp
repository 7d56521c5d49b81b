// Image decoding and files for the calibration.
#include <filesystem>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib {

Result<Image> decode_image(const std::vector<std::uint8_t>& bytes) {
  if (bytes.empty()) return fail("empty image buffer");
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U,
                             const_cast<std::uint8_t*>(bytes.data())),
                     cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return fail("cannot decode image (", e.err, ")");
  }
  if (m.empty()) return fail("cannot decode image (not a JPEG or PNG, or truncated)");
  return detail::from_mat(m);
}

Result<Image> read_image(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path, ": no such file");
  cv::Mat m = cv::imread(path, cv::IMREAD_COLOR);
  if (m.empty()) return fail(path, ": not a readable image");
  return detail::from_mat(m);
}

Result<void> write_png(const Image& img, const std::string& path) {
  try {
    if (!cv::imwrite(path, detail::as_mat(img))) return fail(path, ": cannot write PNG");
  } catch (const cv::Exception& e) {
    return fail(path, ": cannot write PNG (", e.err, ")");
  }
  return ok();
}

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

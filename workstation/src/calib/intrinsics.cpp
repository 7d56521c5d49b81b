// Camera intrinsics from chessboard images (OpenCV), with the images rejected and why. The
// images arrive decoded (the command reads them, lasercam/ws/image_io.hpp).
#include <algorithm>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib {

Result<IntrinsicsResult> calibrate_intrinsics(const std::vector<ChessboardImage>& images, int cols, int rows,
                                              double square_m) {
  if (cols < 2 || rows < 2) return fail("chessboard: need at least 2x2 inner corners, got ", std::to_string(cols), "x",
                                        std::to_string(rows));
  if (!(square_m > 0)) return fail("chessboard: the square size must be positive");
  IntrinsicsResult res;
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  std::vector<cv::Point3f> board;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      board.emplace_back(static_cast<float>(c * square_m), static_cast<float>(r * square_m), 0.0f);
    }
  }
  cv::Size size;
  for (const ChessboardImage& image : images) {
    const std::string& p = image.name;
    if (image.grey.empty()) {
      res.rejected.emplace_back(p, "not a readable image");
      continue;
    }
    const cv::Mat m = detail::as_mat(image.grey);
    if (size.area() == 0) size = m.size();
    if (m.size() != size) {
      res.rejected.emplace_back(p, "size " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                                       " differs from the first image's " + std::to_string(size.width) + "x" +
                                       std::to_string(size.height));
      continue;
    }
    std::vector<cv::Point2f> corners;
    const bool found = cv::findChessboardCorners(
        m, cv::Size(cols, rows), corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (!found) {
      res.rejected.emplace_back(p, "no " + std::to_string(cols) + "x" + std::to_string(rows) +
                                       " chessboard (inner corners) found: board not fully in view, too small, or another size");
      continue;
    }
    cv::cornerSubPix(m, corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 50, 1e-3));
    obj.push_back(board);
    img.push_back(corners);
    res.used.push_back(p);
  }
  if (img.size() < 3) {
    return fail("intrinsics: ", std::to_string(img.size()), " usable chessboard images of ",
                std::to_string(images.size()), ", at least 3 are needed (10 or more, tilted and covering the "
                "image, are better)");
  }
  cv::Mat K, D;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_intr, std_extr, per_view;
  const double rms = cv::calibrateCamera(obj, img, size, K, D, rvecs, tvecs, std_intr, std_extr, per_view, 0,
                                         cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  // Views far worse than the rest (a misdetected board) are dropped and the fit repeated.
  std::vector<std::size_t> keep;
  for (std::size_t i = 0; i < img.size(); ++i) {
    if (per_view.at<double>(static_cast<int>(i)) <= std::max(1.0, 3.0 * rms)) keep.push_back(i);
  }
  double final_rms = rms;
  if (keep.size() < img.size() && keep.size() >= 3) {
    std::vector<std::vector<cv::Point3f>> o2;
    std::vector<std::vector<cv::Point2f>> i2;
    std::vector<std::string> used2;
    for (std::size_t k = 0; k < img.size(); ++k) {
      if (std::find(keep.begin(), keep.end(), k) != keep.end()) {
        o2.push_back(obj[k]);
        i2.push_back(img[k]);
        used2.push_back(res.used[k]);
      } else {
        res.rejected.emplace_back(res.used[k], "reprojection error " + std::to_string(per_view.at<double>(static_cast<int>(k))) +
                                                   " px, far above the others' (misdetected board?)");
      }
    }
    res.used = used2;
    final_rms = cv::calibrateCamera(o2, i2, size, K, D, rvecs, tvecs, 0,
                                    cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) res.camera.K(r, c) = K.at<double>(r, c);
  }
  const cv::Mat d = D.reshape(1, 1);
  for (int i = 0; i < d.cols; ++i) res.camera.distortion.push_back(d.at<double>(0, i));
  res.camera.width = size.width;
  res.camera.height = size.height;
  res.rms_px = final_rms;
  return res;
}

}  // namespace lasercam::ws::calib

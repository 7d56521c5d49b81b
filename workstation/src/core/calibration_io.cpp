// calib.yaml / rig.yaml: OpenCV FileStorage YAML. Every read error names the file and the
// field, so a hand-edited calibration that is missing a key is fixed in one go.
#include <cmath>
#include <exception>
#include <filesystem>
#include <string>

#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "lasercam/ws/calibration.hpp"

namespace lasercam::ws {
namespace {

// The reader of one file: each accessor returns false and records the first error.
class Reader {
 public:
  Reader(cv::FileStorage& fs, std::string path) : fs_(fs), path_(std::move(path)) {}

  [[nodiscard]] bool has(const char* key) const { return !fs_[key].empty() && !fs_[key].isNone(); }

  bool matrix(const char* key, int rows, int cols, cv::Mat& out) {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return missing(key);
    try {
      n >> out;
    } catch (const cv::Exception&) {
      return malformed(key, "expected an OpenCV matrix (!!opencv-matrix)");
    }
    if (out.empty()) return malformed(key, "expected an OpenCV matrix (!!opencv-matrix)");
    if ((rows > 0 && out.rows != rows) || (cols > 0 && out.cols != cols)) {
      return malformed(key, "expected " + std::to_string(rows) + "x" + std::to_string(cols) +
                                ", found " + std::to_string(out.rows) + "x" +
                                std::to_string(out.cols));
    }
    out.convertTo(out, CV_64F);
    for (int r = 0; r < out.rows; ++r) {
      for (int c = 0; c < out.cols; ++c) {
        if (!std::isfinite(out.at<double>(r, c))) return malformed(key, "contains a non-finite value");
      }
    }
    return true;
  }

  bool integer(const char* key, int& out) {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return missing(key);
    if (!n.isInt()) return malformed(key, "expected an integer");
    out = static_cast<int>(n);
    return true;
  }

  bool real(const char* key, double& out) {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return missing(key);
    if (!n.isReal() && !n.isInt()) return malformed(key, "expected a number");
    out = n.isInt() ? static_cast<double>(static_cast<int>(n)) : static_cast<double>(n);
    if (!std::isfinite(out)) return malformed(key, "is not finite");
    return true;
  }

  bool string(const char* key, std::string& out) {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return missing(key);
    if (!n.isString()) return malformed(key, "expected a string");
    out = static_cast<std::string>(n);
    return true;
  }

  bool transform(const char* key, Isometry& out) {
    cv::Mat m;
    if (!matrix(key, 4, 4, m)) return false;
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) M(r, c) = m.at<double>(r, c);
    }
    if (!is_rigid(M, 1e-4)) {
      return malformed(key, "is not a rigid transform (rotation not orthonormal with det +1, or "
                            "bottom row not 0 0 0 1)");
    }
    out.matrix() = M;
    // Re-orthonormalise what was printed with limited precision.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M.topLeftCorner<3, 3>(),
                                                Eigen::ComputeFullU | Eigen::ComputeFullV);
    out.linear() = svd.matrixU() * svd.matrixV().transpose();
    return true;
  }

  bool missing(const char* key) { return record(std::string("missing field '") + key + "'"); }
  bool malformed(const char* key, const std::string& why) {
    return record(std::string("field '") + key + "' " + why);
  }
  bool record(const std::string& msg) {
    if (error_.empty()) error_ = path_ + ": " + msg;
    return false;
  }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  cv::FileStorage& fs_;
  std::string path_;
  std::string error_;
};

cv::Mat to_mat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

}  // namespace

Result<Calibration> read_calibration(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path, ": no such file");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) return fail(path, ": cannot open (missing or unreadable)");
  } catch (const cv::Exception& e) {
    return fail(path, ": not a valid OpenCV FileStorage YAML file (", e.err, ")");
  }
  Reader rd(fs, path);
  Calibration c;
  cv::Mat K;
  cv::Mat D;
  if (rd.matrix("camera_matrix", 3, 3, K)) {
    for (int r = 0; r < 3; ++r) {
      for (int col = 0; col < 3; ++col) c.camera.K(r, col) = K.at<double>(r, col);
    }
    if (c.camera.K(0, 0) <= 0 || c.camera.K(1, 1) <= 0 || c.camera.K(2, 2) != 1.0) {
      rd.malformed("camera_matrix", "must have positive focal lengths and a bottom-right 1");
    }
  }
  if (rd.matrix("distortion_coefficients", 0, 0, D)) {
    if (D.rows != 1 && D.cols != 1) {
      rd.malformed("distortion_coefficients", "must be a row or a column");
    } else if (D.total() != 4 && D.total() != 5 && D.total() != 8 && D.total() != 12 &&
               D.total() != 14) {
      rd.malformed("distortion_coefficients", "must have 4, 5, 8, 12 or 14 entries");
    } else {
      const cv::Mat d = D.reshape(1, 1);
      for (int i = 0; i < d.cols; ++i) c.camera.distortion.push_back(d.at<double>(0, i));
    }
  }
  if (rd.integer("image_width", c.camera.width) && c.camera.width <= 0) {
    rd.malformed("image_width", "must be positive");
  }
  if (rd.integer("image_height", c.camera.height) && c.camera.height <= 0) {
    rd.malformed("image_height", "must be positive");
  }
  rd.transform("T_camera_arm", c.T_camera_arm);

  // The simulator's truth file carries T_arm_laser and no method.
  if (rd.has("T_arm_laser")) {
    Isometry T;
    if (rd.transform("T_arm_laser", T)) c.T_arm_laser = T;
  }
  c.method = "truth";
  if (rd.has("method")) rd.string("method", c.method);
  if (c.method != "pnp" && c.method != "homography" && c.method != "truth") {
    rd.malformed("method", "must be pnp, homography or truth, found '" + c.method + "'");
  }
  if (rd.has("rms_px")) rd.real("rms_px", c.rms_px);
  if (rd.has("heldout_rms_px")) rd.real("heldout_rms_px", c.heldout_rms_px);
  if (rd.has("n_correspondences")) rd.integer("n_correspondences", c.n_correspondences);

  if (c.method == "homography") {
    HomographyModel h;
    cv::Mat H;
    if (rd.matrix("homography", 3, 3, H)) {
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col) h.H(r, col) = H.at<double>(r, col);
      }
    }
    if (rd.real("focal_px", h.focal_px) && h.focal_px <= 0) rd.malformed("focal_px", "must be positive");
    rd.integer("virtual_image_width", h.width);
    rd.integer("virtual_image_height", h.height);
    rd.real("virtual_cx", h.cx);
    rd.real("virtual_cy", h.cy);
    c.homography = h;
  }
  if (!rd.error().empty()) return fail(rd.error());
  return c;
}

Result<void> write_calibration(const Calibration& calib, const std::string& path) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail(path, ": cannot open for writing");
    fs << "camera_matrix" << to_mat(calib.camera.K);
    Eigen::MatrixXd D(1, static_cast<Eigen::Index>(calib.camera.distortion.size()));
    for (std::size_t i = 0; i < calib.camera.distortion.size(); ++i) {
      D(0, static_cast<Eigen::Index>(i)) = calib.camera.distortion[i];
    }
    if (calib.camera.distortion.empty()) D = Eigen::MatrixXd::Zero(1, 5);
    fs << "distortion_coefficients" << to_mat(D);
    fs << "image_width" << calib.camera.width;
    fs << "image_height" << calib.camera.height;
    fs << "T_camera_arm" << to_mat(calib.T_camera_arm.matrix());
    if (calib.T_arm_laser) fs << "T_arm_laser" << to_mat(calib.T_arm_laser->matrix());
    fs << "method" << calib.method;
    fs << "rms_px" << calib.rms_px;
    fs << "heldout_rms_px" << calib.heldout_rms_px;
    fs << "n_correspondences" << calib.n_correspondences;
    if (calib.homography) {
      const HomographyModel& h = *calib.homography;
      fs << "homography" << to_mat(h.H);
      fs << "focal_px" << h.focal_px;
      fs << "virtual_image_width" << h.width;
      fs << "virtual_image_height" << h.height;
      fs << "virtual_cx" << h.cx;
      fs << "virtual_cy" << h.cy;
    }
    fs.release();
  } catch (const cv::Exception& e) {
    return fail(path, ": cannot write (", e.err, ")");
  }
  return ok();
}

}  // namespace lasercam::ws

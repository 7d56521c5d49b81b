// The calibration's io unit: calib.yaml / rig.yaml and camera.yaml (OpenCV FileStorage YAML),
// and a rig TOML's [camera] table. Every read error names the file and the field (and the
// field's line, where it has one), so a hand-edited calibration that is missing a key is
// fixed in one go.
//
// Before OpenCV parses a file, its size is bounded and its layout checked (see
// check_yaml_layout: OpenCV 4.6's YAML parser loops for ever on some layouts). Matrices are
// read entry by entry from the parsed nodes, their declared rows and cols checked first:
// OpenCV's own `FileNode >> Mat` allocates whatever a file declares (a crafted file made it
// ask for 16 GiB). Both were found by fuzz_calibration (docs/fuzzing.md).
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <string_view>

#include <Eigen/SVD>
#include <opencv2/core.hpp>

#include "lasercam/config.hpp"
#include "lasercam/ws/calibration.hpp"

namespace lasercam::ws {
namespace {

// A calibration is a few KiB; anything much larger is not one (and is not handed to OpenCV).
constexpr std::uintmax_t kMaxFileBytes = 1u << 20;
// The largest matrix a calibration holds is 4x4; distortion has up to 14 entries.
constexpr int kMaxMatrixSide = 16;

// The reader of one file: each accessor returns false and records the first error.
class Reader {
 public:
  Reader(cv::FileStorage& fs, std::string path, std::string text)
      : fs_(fs), path_(std::move(path)), text_(std::move(text)) {}

  [[nodiscard]] bool has(const char* key) const { return !fs_[key].empty() && !fs_[key].isNone(); }

  // An OpenCV matrix (rows, cols, dt, data) into a CV_64F matrix; rows/cols 0: any size.
  bool matrix(const char* key, int rows, int cols, cv::Mat& out) {
    const cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return missing(key);
    const char* kNotMatrix = "expected an OpenCV matrix (!!opencv-matrix with rows, cols, dt and data)";
    if (!n.isMap()) return malformed(key, kNotMatrix);
    const cv::FileNode nr = n["rows"], nc = n["cols"], dt = n["dt"], data = n["data"];
    if (!nr.isInt() || !nc.isInt() || !dt.isString() || !data.isSeq()) return malformed(key, kNotMatrix);
    const int r = static_cast<int>(nr), c = static_cast<int>(nc);
    if ((rows > 0 && r != rows) || (cols > 0 && c != cols)) {
      return malformed(key, "expected " + std::to_string(rows) + "x" + std::to_string(cols) +
                                ", found " + std::to_string(r) + "x" + std::to_string(c));
    }
    if (r < 1 || c < 1 || r > kMaxMatrixSide || c > kMaxMatrixSide) {
      return malformed(key, "declares " + std::to_string(r) + "x" + std::to_string(c) +
                                " (rows and cols must be 1 to " + std::to_string(kMaxMatrixSide) + ")");
    }
    const std::string type = static_cast<std::string>(dt);
    if (type.size() != 1 || std::string_view("ucwsifd").find(type[0]) == std::string_view::npos)
      return malformed(key, "dt '" + type + "' is not one channel of u, c, w, s, i, f or d");
    if (data.size() != static_cast<std::size_t>(r) * static_cast<std::size_t>(c)) {
      return malformed(key, "data has " + std::to_string(data.size()) + " entries, " +
                                std::to_string(r) + "x" + std::to_string(c) + " needs " +
                                std::to_string(r * c));
    }
    out.create(r, c, CV_64F);
    int i = 0;
    for (auto it = data.begin(); it != data.end(); ++it, ++i) {
      const cv::FileNode e = *it;
      if (!e.isInt() && !e.isReal())
        return malformed(key, "data entry " + std::to_string(i) + " is not a number");
      const double v = e.isInt() ? static_cast<double>(static_cast<int>(e)) : static_cast<double>(e);
      if (!std::isfinite(v)) return malformed(key, "contains a non-finite value");
      out.at<double>(i / c, i % c) = v;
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

  bool missing(const char* key) { return record(0, std::string("missing field '") + key + "'"); }
  bool malformed(const char* key, const std::string& why) {
    return record(line_of(key), std::string("field '") + key + "' " + why);
  }
  bool record(int line, const std::string& msg) {
    if (error_.empty())
      error_ = path_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + msg;
    return false;
  }
  [[nodiscard]] const std::string& error() const { return error_; }

 private:
  // The line of a top-level key ("key:" at the start of a line), 0 if not found.
  [[nodiscard]] int line_of(const char* key) const {
    const std::string_view k(key);
    std::size_t pos = 0;
    int line = 1;
    while (pos < text_.size()) {
      const std::size_t eol = std::min(text_.find('\n', pos), text_.size());
      std::string_view l(text_.data() + pos, eol - pos);
      if (l.substr(0, k.size()) == k) {
        l.remove_prefix(k.size());
        while (!l.empty() && l.front() == ' ') l.remove_prefix(1);
        if (!l.empty() && l.front() == ':') return line;
      }
      pos = eol + 1;
      ++line;
    }
    return 0;
  }

  cv::FileStorage& fs_;
  std::string path_;
  std::string text_;
  std::string error_;
};

// OpenCV 4.6's YAML parser (persistence_yml.cpp) loops for ever when its top-level
// collection ends before the end of the file at anything but '---': when the first key is
// indented and a later line is less so ("   rows: 3" then "70, -1.0, ..."), or after a '...'
// line followed by one starting with '-'. So a calibration file must be one document whose
// keys start at the beginning of their line: directives ('%') and one '---' line before the
// first key, no '---' or '...' line after it. Blank and comment lines go anywhere. A line
// that starts with ':' (an empty key) is refused too: OpenCV 4.6 then scans back from the key
// past the start of its line and throws std::length_error. So are control characters other
// than tab, and a carriage return not followed by a line feed: OpenCV reads lines with C
// string functions, so a NUL byte (or a lone CR) makes it see other lines than these checks
// do (a NUL in the first line led to the hang above).
Result<void> check_yaml_layout(const std::string& path, std::string_view text) {
  bool started = false, seen_dashes = false;
  int line_no = 0;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t eol = std::min(text.find('\n', pos), text.size());
    const std::string_view line = text.substr(pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const std::string where = path + ":" + std::to_string(line_no);
    for (std::size_t i = 0; i < line.size(); ++i) {
      const auto c = static_cast<unsigned char>(line[i]);
      const bool crlf = c == '\r' && i + 1 == line.size() && eol < text.size();
      if ((c < 0x20 && c != '\t' && !crlf) || c == 0x7f) {
        char hex[8];
        std::snprintf(hex, sizeof(hex), "0x%02x", c);
        return fail(where, ": control character ", hex, " in column ", std::to_string(i + 1),
                    " (a calibration file is text)");
      }
    }
    const std::size_t indent = std::min(line.find_first_not_of(' '), line.size());
    const std::string_view rest = line.substr(indent);
    if (rest.empty() || rest[0] == '#' || rest[0] == '\r') continue;  // blank or comment
    if (rest[0] == ':') return fail(where, ": a key is empty (the line starts with ':')");
    const bool dashes = rest.substr(0, 3) == "---", dots = rest.substr(0, 3) == "...";
    if (started) {
      if (dashes || dots)
        return fail(where, ": '", std::string(rest.substr(0, 3)),
                    "' ends the YAML document (a calibration file is one document)");
      continue;
    }
    if (rest[0] == '%' && !seen_dashes) continue;  // a directive, e.g. %YAML:1.0
    if (dashes && !seen_dashes) {
      const std::size_t more = rest.find_first_not_of(" \r", 3);
      if (more != std::string_view::npos && rest[more] != '#')
        return fail(where, ": text after '---' (the keys start on the lines below it)");
      seen_dashes = true;
      continue;
    }
    if (indent != 0)
      return fail(where, ": the first key is indented by ", std::to_string(indent),
                  " spaces (top-level keys start at the beginning of their line)");
    started = true;
  }
  return ok();
}

cv::Mat to_mat(const Eigen::MatrixXd& m) {
  cv::Mat out(static_cast<int>(m.rows()), static_cast<int>(m.cols()), CV_64F);
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) out.at<double>(r, c) = m(r, c);
  }
  return out;
}

// The distortion as a row (OpenCV's layout); five zeros when the model has none.
cv::Mat distortion_row(const CameraModel& camera) {
  if (camera.distortion.empty()) return cv::Mat::zeros(1, 5, CV_64F);
  cv::Mat out(1, static_cast<int>(camera.distortion.size()), CV_64F);
  for (std::size_t i = 0; i < camera.distortion.size(); ++i) {
    out.at<double>(0, static_cast<int>(i)) = camera.distortion[i];
  }
  return out;
}

// The fields of an opened file (OpenCV may throw on a node of the wrong kind).
Result<Calibration> read_fields(cv::FileStorage& fs, const std::string& path, std::string text) {
  if (!fs.root().isMap())
    return fail(path, ": the top level is not a map of keys (camera_matrix: ..., image_width: ...)");
  Reader rd(fs, path, std::move(text));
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
  c.method = CalibrationMethod::kTruth;
  if (std::string name; rd.has("method") && rd.string("method", name)) {
    if (const auto m = parse_calibration_method(name)) {
      c.method = *m;
    } else {
      rd.malformed("method", "must be pnp, homography or truth, found '" + name + "'");
    }
  }
  if (rd.has("rms_px")) rd.real("rms_px", c.rms_px);
  if (rd.has("heldout_rms_px")) rd.real("heldout_rms_px", c.heldout_rms_px);
  if (rd.has("n_correspondences")) rd.integer("n_correspondences", c.n_correspondences);

  if (c.method == CalibrationMethod::kHomography) {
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

}  // namespace

Result<Calibration> read_calibration(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path, ": no such file");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return fail(path, ": cannot read: ", ec.message());
  if (size > kMaxFileBytes)
    return fail(path, ": ", std::to_string(size), " bytes, too large for a calibration file (at most ",
                std::to_string(kMaxFileBytes), ")");
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) return fail(path, ": cannot open: ", std::strerror(errno));
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (text.size() > kMaxFileBytes) return fail(path, ": too large for a calibration file");
  }
  if (auto r = check_yaml_layout(path, text); !r) return tl::unexpected(r.error());
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) return fail(path, ": cannot open (missing or unreadable)");
  } catch (const cv::Exception& e) {
    return fail(path, ": not a valid OpenCV FileStorage YAML file (", e.err, ")");
  } catch (const std::exception& e) {  // OpenCV's parser lets others through (std::length_error)
    return fail(path, ": not a valid OpenCV FileStorage YAML file (", e.what(), ")");
  }
  try {
    return read_fields(fs, path, std::move(text));
  } catch (const cv::Exception& e) {
    return fail(path, ": not a valid calibration file (OpenCV: ", e.err, ")");
  } catch (const std::exception& e) {
    return fail(path, ": not a valid calibration file (", e.what(), ")");
  }
}

Result<void> write_calibration(const Calibration& calib, const std::string& path) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail(path, ": cannot open for writing");
    fs << "camera_matrix" << to_mat(calib.camera.K);
    fs << "distortion_coefficients" << distortion_row(calib.camera);
    fs << "image_width" << calib.camera.width;
    fs << "image_height" << calib.camera.height;
    fs << "T_camera_arm" << to_mat(calib.T_camera_arm.matrix());
    if (calib.T_arm_laser) fs << "T_arm_laser" << to_mat(calib.T_arm_laser->matrix());
    fs << "method" << std::string(calibration_method_name(calib.method));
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

Result<CameraModel> read_camera_model(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path, ": no such file");
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) return fail(path, ": cannot open");
  } catch (const cv::Exception& e) {
    return fail(path, ": not a valid OpenCV FileStorage YAML file (", e.err, ")");
  }
  CameraModel cam;
  cv::Mat K, D;
  try {
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
  } catch (const cv::Exception&) {
    return fail(path, ": field 'camera_matrix' or 'distortion_coefficients' is not an OpenCV matrix");
  }
  if (K.empty()) return fail(path, ": missing field 'camera_matrix'");
  if (K.rows != 3 || K.cols != 3) return fail(path, ": field 'camera_matrix' must be 3x3");
  if (D.empty()) return fail(path, ": missing field 'distortion_coefficients'");
  K.convertTo(K, CV_64F);
  D.convertTo(D, CV_64F);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) cam.K(r, c) = K.at<double>(r, c);
  }
  if (!(cam.K(0, 0) > 0 && cam.K(1, 1) > 0)) return fail(path, ": field 'camera_matrix' has no positive focal lengths");
  const cv::Mat d = D.reshape(1, 1);
  for (int i = 0; i < d.cols; ++i) cam.distortion.push_back(d.at<double>(0, i));
  const cv::FileNode w = fs["image_width"], h = fs["image_height"];
  if (w.empty() || !w.isInt()) return fail(path, ": missing or malformed field 'image_width'");
  if (h.empty() || !h.isInt()) return fail(path, ": missing or malformed field 'image_height'");
  cam.width = static_cast<int>(w);
  cam.height = static_cast<int>(h);
  if (cam.width <= 0 || cam.height <= 0) return fail(path, ": image_width and image_height must be positive");
  return cam;
}

Result<void> write_camera_model(const CameraModel& cam, double rms_px, const std::string& path) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return fail(path, ": cannot open for writing");
    fs << "camera_matrix" << to_mat(cam.K);
    fs << "distortion_coefficients" << distortion_row(cam);
    fs << "image_width" << cam.width;
    fs << "image_height" << cam.height;
    fs << "rms_px" << rms_px;
  } catch (const cv::Exception& e) {
    return fail(path, ": cannot write (", e.err, ")");
  }
  return ok();
}

Result<std::optional<CameraModel>> read_rig_camera(const std::string& rig_path) {
  auto doc = config::Document::parse_file(rig_path);
  if (!doc) return fail(doc.error().to_string());
  config::Table root = doc->root();
  std::optional<CameraModel> camera;
  if (auto cam = root.optional_table("camera"); cam && cam->has("fx")) {
    CameraModel m;
    m.K << cam->number("fx"), 0, cam->number("cx"), 0, cam->number("fy"), cam->number("cy"), 0, 0, 1;
    m.width = static_cast<int>(cam->integer("width"));
    m.height = static_cast<int>(cam->integer("height"));
    m.distortion = cam->numbers("distortion", 0, false);
    camera = m;
  }
  if (auto err = doc->error()) return fail(err->to_string());
  return camera;
}

}  // namespace lasercam::ws

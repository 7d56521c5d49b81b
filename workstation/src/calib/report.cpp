// The calibration report: what was found in each capture (blobs, reflectors, matches,
// reprojections and residual vectors) drawn on its images, and a JSON summary; the caller
// writes them (write_files).
#include <cmath>
#include <sstream>
#include <string_view>

#include <opencv2/imgproc.hpp>

#include "cv_util.hpp"
#include "lasercam/ws/json.hpp"

namespace lasercam::ws::calib {
namespace {

const cv::Scalar kGreen(0, 220, 0), kRed(0, 0, 255), kYellow(0, 255, 255), kCyan(255, 255, 0),
    kMagenta(255, 0, 255);
constexpr double kResidualScale = 10.0;  // residual vectors drawn 10x

// A drawing (OpenCV's B G R) as the workstation's RGB image.
RgbImage rgb_of_bgr(const cv::Mat& bgr) {
  RgbImage out(bgr.cols, bgr.rows);
  cv::Mat view = detail::as_mat(out);
  cv::cvtColor(bgr, view, cv::COLOR_BGR2RGB);
  return out;
}

cv::Point pt(const Eigen::Vector2d& p, double s = 1.0) {
  return {static_cast<int>(std::lround(p.x() * s)), static_cast<int>(std::lround(p.y() * s))};
}

void cross(cv::Mat& img, const cv::Point& c, const cv::Scalar& col, int r = 6) {
  cv::line(img, c + cv::Point(-r, 0), c + cv::Point(r, 0), col, 1, cv::LINE_AA);
  cv::line(img, c + cv::Point(0, -r), c + cv::Point(0, r), col, 1, cv::LINE_AA);
}

// A point as a JSON array under `key`.
void put_xy(JsonWriter& j, std::string_view key, const Eigen::Vector2d& p) {
  j.key(key).begin_array().value(p.x()).value(p.y()).end_array();
}
void put_xyz(JsonWriter& j, std::string_view key, const Eigen::Vector3d& p) {
  j.key(key).begin_array().value(p.x()).value(p.y()).value(p.z()).end_array();
}

const char* failure_name(Failure f) {
  switch (f) {
    case Failure::kNone: return "none";
    case Failure::kNoTargets: return "no_targets";
    case Failure::kTooFewMatched: return "too_few_matched";
    case Failure::kDegenerate: return "degenerate";
  }
  return "unknown";
}

}  // namespace

std::string summary_json(const Solution& s) {
  std::ostringstream o;
  JsonWriter j(o);
  j.begin_object();
  j.field("method", s.method).field("ok", s.ok()).field("failure", failure_name(s.failure));
  j.field("error", s.error);
  if (s.ok()) {
    const Calibration& c = s.calibration;
    j.field("rms_px", c.rms_px).field("heldout_rms_px", c.heldout_rms_px);
    j.field("heldout_n", s.heldout.n).field("heldout_outliers", s.heldout.outliers);
    j.field("heldout_all_rms_px", s.heldout.all_rms_px).field("n_correspondences", c.n_correspondences);
    j.key("T_camera_arm").begin_array();
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) j.value(c.T_camera_arm.matrix()(r, k));
    }
    j.end_array();
  }
  j.key("warnings").begin_array();
  for (const std::string& w : s.warnings) j.value(w);
  j.end_array();
  j.key("captures").begin_array();
  for (std::size_t i = 0; i < s.captures.size(); ++i) {
    const CaptureFindings& f = s.captures[i];
    int matched = 0;
    for (const Residual& r : s.residuals) matched += r.capture == static_cast<int>(i);
    j.begin_object().field("label", f.label);
    j.key("reflectors").begin_array();
    for (const Reflector& r : f.reflectors) {
      j.begin_object();
      put_xyz(j, "xyz", r.centroid);
      j.field("points", r.n_points).end_object();
    }
    j.end_array();
    j.key("camera_blobs").begin_array();
    for (const Blob& b : f.blobs) {
      j.begin_object();
      put_xy(j, "px", b.centroid);
      j.field("area", b.area_px).end_object();
    }
    j.end_array();
    j.field("laser_blobs", f.laser_blobs.size()).field("matched", matched).end_object();
  }
  j.end_array();
  j.key("residuals").begin_array();
  for (const Residual& r : s.residuals) {
    j.begin_object().field("capture", r.capture).field("reflector", r.reflector).field("blob", r.blob);
    put_xy(j, "observed_px", r.observed_px);
    put_xy(j, "predicted_px", r.predicted_px);
    j.field("error_px", r.error_px()).key("heldout_px");
    if (r.heldout_px >= 0) {
      j.value(r.heldout_px);
    } else {
      j.null();  // not measured
    }
    j.end_object();
  }
  j.end_array();
  j.end_object();
  return o.str();
}

OutputFiles report_files(const Solution& s, const std::vector<Capture>& captures) {
  OutputFiles files;
  for (std::size_t i = 0; i < s.captures.size(); ++i) {
    const CaptureFindings& f = s.captures[i];
    // The laser's virtual intensity image, enlarged 3x.
    constexpr double kScale = 3.0;
    if (!f.virtual_image.grey.empty()) {
      cv::Mat g = detail::as_mat(f.virtual_image.grey);
      cv::Mat big;
      cv::resize(g, big, cv::Size(), kScale, kScale, cv::INTER_NEAREST);
      cv::cvtColor(big, big, cv::COLOR_GRAY2BGR);
      for (const Blob& b : f.laser_blobs) {
        cv::circle(big, pt(b.centroid, kScale), static_cast<int>(kScale * std::sqrt(b.area_px / CV_PI)) + 3, kGreen, 1,
                   cv::LINE_AA);
      }
      for (std::size_t k = 0; k < f.reflectors.size(); ++k) {
        const auto uv = f.virtual_image.project(f.reflectors[k].centroid);
        if (!uv) continue;
        cross(big, pt(*uv, kScale), kCyan);
        cv::putText(big, std::to_string(k), pt(*uv, kScale) + cv::Point(6, -6), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                    kCyan, 1, cv::LINE_AA);
      }
      files.images.emplace_back("laser_" + std::to_string(i) + ".png", rgb_of_bgr(big));
    }
    if (i < captures.size() && !captures[i].image.empty()) {
      cv::Mat img;  // drawn on in OpenCV's order, B G R
      cv::cvtColor(detail::as_mat(captures[i].image), img, cv::COLOR_RGB2BGR);
      std::vector<bool> matched(f.blobs.size(), false);
      for (const Residual& r : s.residuals) {
        if (r.capture != static_cast<int>(i)) continue;
        matched[static_cast<std::size_t>(r.blob)] = true;
        const cv::Point o = pt(r.observed_px), p = pt(r.predicted_px);
        cross(img, o, kGreen);
        cross(img, p, kRed, 4);
        cv::line(img, o, pt(r.observed_px + kResidualScale * (r.predicted_px - r.observed_px)), kYellow, 1,
                 cv::LINE_AA);
        cv::putText(img, std::to_string(r.reflector), o + cv::Point(8, -8), cv::FONT_HERSHEY_SIMPLEX, 0.45, kGreen,
                    1, cv::LINE_AA);
      }
      for (std::size_t k = 0; k < f.blobs.size(); ++k) {
        const Blob& b = f.blobs[k];
        cv::rectangle(img, cv::Point(b.min_x - 2, b.min_y - 2), cv::Point(b.max_x + 2, b.max_y + 2),
                      matched[k] ? kGreen : kMagenta, 1);
      }
      cv::putText(img, "blob: box (magenta unmatched)  observed: green  predicted: red  residual x10: yellow",
                  cv::Point(6, img.rows - 8), cv::FONT_HERSHEY_SIMPLEX, 0.38, kYellow, 1, cv::LINE_AA);
      files.images.emplace_back("camera_" + std::to_string(i) + ".png", rgb_of_bgr(img));
    }
  }
  files.texts.emplace_back("summary.json", summary_json(s));
  return files;
}

}  // namespace lasercam::ws::calib

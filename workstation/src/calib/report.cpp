// The calibration report: what was found in each capture (blobs, reflectors, matches,
// reprojections and residual vectors) drawn on its images, and a JSON summary; the caller
// writes them (write_files).
#include <cmath>
#include <cstdio>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "cv_util.hpp"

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

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') {
      o += "\\n";
      continue;
    }
    o += c;
  }
  return o;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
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
  o << "{\n  \"method\": \"" << esc(s.method) << "\",\n  \"ok\": " << (s.ok() ? "true" : "false")
    << ",\n  \"failure\": \"" << failure_name(s.failure) << "\",\n  \"error\": \"" << esc(s.error) << "\",\n";
  if (s.ok()) {
    const Calibration& c = s.calibration;
    o << "  \"rms_px\": " << num(c.rms_px) << ",\n  \"heldout_rms_px\": " << num(c.heldout_rms_px)
      << ",\n  \"heldout_n\": " << s.heldout.n << ",\n  \"heldout_outliers\": " << s.heldout.outliers
      << ",\n  \"heldout_all_rms_px\": " << num(s.heldout.all_rms_px)
      << ",\n  \"n_correspondences\": " << c.n_correspondences << ",\n  \"T_camera_arm\": [";
    for (int r = 0; r < 4; ++r) {
      for (int k = 0; k < 4; ++k) o << (r || k ? ", " : "") << num(c.T_camera_arm.matrix()(r, k));
    }
    o << "],\n";
  }
  o << "  \"warnings\": [";
  for (std::size_t i = 0; i < s.warnings.size(); ++i) o << (i ? ", " : "") << "\"" << esc(s.warnings[i]) << "\"";
  o << "],\n  \"captures\": [\n";
  for (std::size_t i = 0; i < s.captures.size(); ++i) {
    const CaptureFindings& f = s.captures[i];
    int matched = 0;
    for (const Residual& r : s.residuals) matched += r.capture == static_cast<int>(i);
    o << "    {\"label\": \"" << esc(f.label) << "\", \"reflectors\": [";
    for (std::size_t k = 0; k < f.reflectors.size(); ++k) {
      const auto& r = f.reflectors[k];
      o << (k ? ", " : "") << "{\"xyz\": [" << num(r.centroid.x()) << ", " << num(r.centroid.y()) << ", "
        << num(r.centroid.z()) << "], \"points\": " << r.n_points << "}";
    }
    o << "], \"camera_blobs\": [";
    for (std::size_t k = 0; k < f.blobs.size(); ++k) {
      o << (k ? ", " : "") << "{\"px\": [" << num(f.blobs[k].centroid.x()) << ", " << num(f.blobs[k].centroid.y())
        << "], \"area\": " << num(f.blobs[k].area_px) << "}";
    }
    o << "], \"laser_blobs\": " << f.laser_blobs.size() << ", \"matched\": " << matched << "}"
      << (i + 1 < s.captures.size() ? "," : "") << "\n";
  }
  o << "  ],\n  \"residuals\": [\n";
  for (std::size_t i = 0; i < s.residuals.size(); ++i) {
    const Residual& r = s.residuals[i];
    o << "    {\"capture\": " << r.capture << ", \"reflector\": " << r.reflector << ", \"blob\": " << r.blob
      << ", \"observed_px\": [" << num(r.observed_px.x()) << ", " << num(r.observed_px.y())
      << "], \"predicted_px\": [" << num(r.predicted_px.x()) << ", " << num(r.predicted_px.y())
      << "], \"error_px\": " << num(r.error_px()) << ", \"heldout_px\": "
      << (r.heldout_px >= 0 ? num(r.heldout_px) : "null") << "}" << (i + 1 < s.residuals.size() ? "," : "")
      << "\n";
  }
  o << "  ]\n}\n";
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

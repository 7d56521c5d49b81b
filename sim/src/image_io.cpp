// The only OpenCV in the simulator: JPEG encoding and image files.
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/sim/camera_render.hpp"

namespace lasercam::sim {
namespace {
cv::Mat to_bgr(const RgbImage& img) {
  cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}
}  // namespace

Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& img, int quality) {
  std::vector<std::uint8_t> out;
  try {
    if (!cv::imencode(".jpg", to_bgr(img), out, {cv::IMWRITE_JPEG_QUALITY, quality})) {
      return fail("JPEG encoding failed");
    }
  } catch (const cv::Exception& e) {
    return fail("JPEG encoding failed: ", e.what());
  }
  return out;
}

Result<void> save_image(const std::string& path, const RgbImage& img) {
  try {
    if (!cv::imwrite(path, to_bgr(img))) return fail(path, ": cannot write the image");
  } catch (const cv::Exception& e) {
    return fail(path, ": ", e.what());
  }
  return ok();
}

Result<void> save_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) return fail(path, ": cannot write");
  return ok();
}

}  // namespace lasercam::sim

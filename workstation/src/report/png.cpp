// The report stage's only OpenCV translation unit for image files.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/ws/render.hpp"

namespace lasercam::ws {

Result<void> write_png(const RgbImage& image, const std::string& path) {
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * 3) {
    return fail(path, ": image has no pixels");
  }
  const cv::Mat rgb(image.height, image.width, CV_8UC3,
                    const_cast<std::uint8_t*>(image.data.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  try {
    if (!cv::imwrite(path, bgr)) return fail(path, ": cannot write PNG");
  } catch (const cv::Exception& e) {
    return fail(path, ": cannot write PNG: ", e.what());
  }
  return ok();
}

}  // namespace lasercam::ws

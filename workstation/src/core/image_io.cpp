// Image files and encoded buffers (lasercam/ws/image_io.hpp): the workstation's one
// translation unit for OpenCV's imgcodecs.
#include "lasercam/ws/image_io.hpp"

#include <filesystem>
#include <fstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace lasercam::ws {
namespace {

// An 8-bit, 3-channel B G R matrix (what imdecode and imread give) as RGB.
RgbImage rgb_of_bgr(const cv::Mat& bgr) {
  RgbImage out(bgr.cols, bgr.rows);
  cv::Mat rgb(bgr.rows, bgr.cols, CV_8UC3, out.data.data());
  cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
  return out;
}

// An image file as OpenCV reads it with `flags`; errors name the file.
Result<cv::Mat> read_mat(const std::string& path, int flags) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return fail(path, ": no such file");
  cv::Mat m = cv::imread(path, flags);
  if (m.empty()) return fail(path, ": not a readable image");
  return m;
}

}  // namespace

Result<RgbImage> decode_rgb(const std::vector<std::uint8_t>& encoded) {
  if (encoded.empty()) return fail("empty image buffer");
  cv::Mat m;
  try {
    m = cv::imdecode(cv::Mat(1, static_cast<int>(encoded.size()), CV_8U,
                             const_cast<std::uint8_t*>(encoded.data())),
                     cv::IMREAD_COLOR);
  } catch (const cv::Exception& e) {
    return fail("cannot decode image (", e.err, ")");
  }
  if (m.empty()) return fail("cannot decode image (not a JPEG or PNG, or truncated)");
  return rgb_of_bgr(m);
}

Result<RgbImage> read_rgb(const std::string& path) {
  auto m = read_mat(path, cv::IMREAD_COLOR);
  if (!m) return fail(m.error().message);
  return rgb_of_bgr(*m);
}

Result<GreyImage> read_grey(const std::string& path) {
  auto r = read_mat(path, cv::IMREAD_GRAYSCALE);
  if (!r) return fail(r.error().message);
  const cv::Mat& m = *r;
  GreyImage out(m.cols, m.rows);
  cv::Mat view(m.rows, m.cols, CV_8UC1, out.data.data());
  m.copyTo(view);
  return out;
}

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

Result<void> write_files(const std::string& dir, const OutputFiles& files) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(dir, ": cannot create report directory (", ec.message(), ")");
  // A name with a folder (img/map.png) gets its folder.
  const auto folder = [&](const std::string& name) -> Result<void> {
    const std::filesystem::path parent = std::filesystem::path(dir) / std::filesystem::path(name).parent_path();
    std::filesystem::create_directories(parent, ec);
    if (ec) return fail(parent.string(), ": cannot create (", ec.message(), ")");
    return ok();
  };
  for (const auto& [name, image] : files.images) {
    if (auto f = folder(name); !f) return f;
    if (auto w = write_png(image, dir + "/" + name); !w) return w;
  }
  for (const auto& [name, text] : files.texts) {
    if (auto f = folder(name); !f) return f;
    const std::string path = dir + "/" + name;
    std::ofstream out(path, std::ios::binary);
    out << text;
    if (!out) return fail(path, ": cannot write");
  }
  return ok();
}

}  // namespace lasercam::ws

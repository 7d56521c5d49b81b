// Image files and encoded image buffers, the I/O edge of lasercam/ws/image.hpp's types: the
// only place where JPEG and PNG bytes become RgbImage or GreyImage values and back (OpenCV's
// imgcodecs, its B G R order converted here). Errors say why and name the file.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/ws/image.hpp"

namespace lasercam::ws {

// A JPEG or PNG byte buffer (a CAMERA_IMAGE's data) decoded into RGB; errors say why.
Result<RgbImage> decode_rgb(const std::vector<std::uint8_t>& encoded);
// An image file (JPEG, PNG) as RGB; errors name the file.
Result<RgbImage> read_rgb(const std::string& path);

// An image file as grey, decoded as grey (OpenCV's IMREAD_GRAYSCALE); errors name the file.
Result<GreyImage> read_grey(const std::string& path);

// A PNG file of the image; errors name the file.
Result<void> write_png(const RgbImage& image, const std::string& path);

// The files of an output directory (a report's), each by its name in the directory (a name
// may have a folder: img/map.png): PNG images, then other files (text, or bytes as they are).
struct OutputFiles {
  std::vector<std::pair<std::string, RgbImage>> images;
  std::vector<std::pair<std::string, std::string>> texts;
};
// Creates dir (and its parents, and the folders in the files' names) and writes the files in
// order; the first failure stops it, its error naming the directory or the file.
Result<void> write_files(const std::string& dir, const OutputFiles& files);

}  // namespace lasercam::ws

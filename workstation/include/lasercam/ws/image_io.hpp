// Image files and encoded image buffers, the I/O edge of lasercam/ws/image.hpp's types: the
// only place where JPEG and PNG bytes become RgbImage or GreyImage values and back (OpenCV's
// imgcodecs, its B G R order converted here). Errors say why and name the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/ws/image.hpp"

namespace lasercam::ws {

// A JPEG or PNG byte buffer (a CAMERA_IMAGE's data) decoded into RGB; errors say why.
Result<RgbImage> decode_rgb(const std::vector<std::uint8_t>& encoded);
// An image file (JPEG, PNG) as RGB; errors name the file.
Result<RgbImage> read_rgb(const std::string& path);

// A PNG file of the image; errors name the file.
Result<void> write_png(const RgbImage& image, const std::string& path);

}  // namespace lasercam::ws

// The workstation's one image type: 8-bit RGB, rows top to bottom, 3 bytes per pixel, R G B,
// shared by the stages: camera captures (calibration, colour), renders (report). A grey
// image (one byte per pixel) is the calibration's virtual image of a sweep. Files and
// encoded buffers become these values, and these values files, only at the I/O edge
// (lasercam/ws/image_io.hpp); OpenCV's B G R order stays inside the .cpp files that use it.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

// A non-owning view of an 8-bit RGB image, rows top to bottom, 3 bytes per pixel.
struct RgbImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  std::size_t stride = 0;  // bytes per row; 0 means 3 * width

  [[nodiscard]] std::size_t row_bytes() const {
    return stride != 0 ? stride : static_cast<std::size_t>(width) * 3;
  }
  [[nodiscard]] const std::uint8_t* pixel(int x, int y) const {
    return data + static_cast<std::size_t>(y) * row_bytes() + static_cast<std::size_t>(x) * 3;
  }
  [[nodiscard]] bool empty() const { return data == nullptr || width <= 0 || height <= 0; }
};

// An owning RGB image (decoded captures, renders, tests).
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // width * height * 3

  RgbImage() = default;
  RgbImage(int w, int h) : width(w), height(h), data(static_cast<std::size_t>(w) * h * 3, 0) {}
  [[nodiscard]] bool empty() const { return data.empty(); }
  [[nodiscard]] RgbImageView view() const { return {data.data(), width, height, 0}; }
  [[nodiscard]] std::uint8_t* at(int x, int y) {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  }
  [[nodiscard]] const std::uint8_t* at(int x, int y) const {
    return data.data() + (static_cast<std::size_t>(y) * width + x) * 3;
  }
  void set(int x, int y, Rgb c) {
    std::uint8_t* p = data.data() + (static_cast<std::size_t>(y) * width + x) * 3;
    p[0] = c.r;
    p[1] = c.g;
    p[2] = c.b;
  }
};

// An owning 8-bit grey image, rows top to bottom, one byte per pixel.
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> data;  // width * height

  GreyImage() = default;
  GreyImage(int w, int h) : width(w), height(h), data(static_cast<std::size_t>(w) * h, 0) {}
  [[nodiscard]] bool empty() const { return data.empty(); }
};

}  // namespace lasercam::ws

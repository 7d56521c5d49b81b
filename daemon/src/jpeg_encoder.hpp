// YUYV (packed 4:2:2) to JPEG with libjpeg-turbo's TurboJPEG API. The packed frame is split
// into Y, U and V planes (4:2:2 keeps every chroma sample, so nothing is resampled) and
// compressed with tjCompressFromYUVPlanes; the planes and the output buffer (tjBufSize, worst
// case) are allocated once in create(), so encode() allocates nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "lasercam/result.hpp"

namespace lasercamd {

class JpegEncoder {
 public:
  // For frames of exactly width x height (width even); quality 1..100.
  static lasercam::Result<JpegEncoder> create(int width, int height, int quality);

  JpegEncoder(JpegEncoder&&) noexcept;
  JpegEncoder& operator=(JpegEncoder&&) noexcept;
  ~JpegEncoder();

  // Encodes one YUYV frame whose rows are `stride_bytes` apart (0: 2 * width). The result is
  // valid until the next encode() or the encoder's destruction.
  lasercam::Result<std::span<const std::uint8_t>> encode_yuyv(std::span<const std::uint8_t> yuyv,
                                                              int stride_bytes = 0);

  [[nodiscard]] int width() const { return width_; }
  [[nodiscard]] int height() const { return height_; }
  [[nodiscard]] int quality() const { return quality_; }
  void set_quality(int quality);

 private:
  struct Handle;
  JpegEncoder() = default;

  std::unique_ptr<Handle> handle_;
  std::vector<std::uint8_t> y_;
  std::vector<std::uint8_t> u_;
  std::vector<std::uint8_t> v_;
  int width_ = 0;
  int height_ = 0;
  int quality_ = 90;
};

// What a JPEG holds, for checks (tests, the VM test): its header, and optionally its luma
// decoded into `luma` (width * height bytes), so a round trip can be compared.
struct JpegInfo {
  int width = 0;
  int height = 0;
  bool subsampling_422 = false;
};
lasercam::Result<JpegInfo> decode_jpeg(std::span<const std::uint8_t> jpeg,
                                       std::vector<std::uint8_t>* luma = nullptr);

}  // namespace lasercamd

#include "jpeg_encoder.hpp"

#include <turbojpeg.h>

#include <algorithm>
#include <string>

namespace lasercamd {

namespace {

std::string tj_message(tjhandle handle) {
  const char* text = tjGetErrorStr2(handle);
  return text != nullptr ? text : "unknown TurboJPEG error";
}

struct TjDestroy {
  void operator()(void* handle) const {
    if (handle != nullptr) tjDestroy(handle);
  }
};
using TjHandle = std::unique_ptr<void, TjDestroy>;

}  // namespace

struct JpegEncoder::Handle {
  TjHandle compressor;
  unsigned char* out = nullptr;  // tjAlloc'd, tjBufSize bytes
  unsigned long capacity = 0;
  unsigned long size = 0;
  ~Handle() {
    if (out != nullptr) tjFree(out);
  }
};

JpegEncoder::JpegEncoder(JpegEncoder&&) noexcept = default;
JpegEncoder& JpegEncoder::operator=(JpegEncoder&&) noexcept = default;
JpegEncoder::~JpegEncoder() = default;

lasercam::Result<JpegEncoder> JpegEncoder::create(int width, int height, int quality) {
  if (width <= 0 || height <= 0 || width % 2 != 0) {
    return lasercam::fail("jpeg encoder: YUYV size ", std::to_string(width), "x",
                          std::to_string(height), " invalid (width must be even and positive)");
  }
  if (quality < 1 || quality > 100) {
    return lasercam::fail("jpeg encoder: quality ", std::to_string(quality),
                          " outside 1..100");
  }
  JpegEncoder enc;
  enc.handle_ = std::make_unique<Handle>();
  enc.handle_->compressor.reset(tjInitCompress());
  if (!enc.handle_->compressor) {
    return lasercam::fail("jpeg encoder: tjInitCompress: ", tj_message(nullptr));
  }
  const unsigned long capacity = tjBufSize(width, height, TJSAMP_422);
  if (capacity == static_cast<unsigned long>(-1)) {
    return lasercam::fail("jpeg encoder: tjBufSize: ", tj_message(nullptr));
  }
  enc.handle_->out = tjAlloc(static_cast<int>(capacity));
  if (enc.handle_->out == nullptr) {
    return lasercam::fail("jpeg encoder: tjAlloc of ", std::to_string(capacity), " bytes failed");
  }
  enc.handle_->capacity = capacity;
  const auto luma = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  enc.y_.resize(luma);
  enc.u_.resize(luma / 2);
  enc.v_.resize(luma / 2);
  enc.width_ = width;
  enc.height_ = height;
  enc.quality_ = quality;
  return enc;
}

void JpegEncoder::set_quality(int quality) { quality_ = std::clamp(quality, 1, 100); }

lasercam::Result<std::span<const std::uint8_t>> JpegEncoder::encode_yuyv(
    std::span<const std::uint8_t> yuyv, int stride_bytes) {
  const int stride = stride_bytes > 0 ? stride_bytes : 2 * width_;
  if (stride < 2 * width_) {
    return lasercam::fail("jpeg encoder: row stride ", std::to_string(stride),
                          " shorter than a ", std::to_string(width_), "-pixel YUYV row");
  }
  const std::size_t needed = static_cast<std::size_t>(stride) * (height_ - 1) + 2 * width_;
  if (yuyv.size() < needed) {
    return lasercam::fail("jpeg encoder: YUYV frame of ", std::to_string(yuyv.size()),
                          " bytes, a ", std::to_string(width_), "x", std::to_string(height_),
                          " frame needs ", std::to_string(needed));
  }
  // Packed Y0 U Y1 V per pixel pair -> planes (4:2:2: one U and one V per pair, per row).
  const int half = width_ / 2;
  for (int row = 0; row < height_; ++row) {
    const std::uint8_t* src = yuyv.data() + static_cast<std::size_t>(row) * stride;
    std::uint8_t* y = y_.data() + static_cast<std::size_t>(row) * width_;
    std::uint8_t* u = u_.data() + static_cast<std::size_t>(row) * half;
    std::uint8_t* v = v_.data() + static_cast<std::size_t>(row) * half;
    for (int i = 0; i < half; ++i) {
      y[2 * i] = src[4 * i];
      u[i] = src[4 * i + 1];
      y[2 * i + 1] = src[4 * i + 2];
      v[i] = src[4 * i + 3];
    }
  }
  const unsigned char* planes[3] = {y_.data(), u_.data(), v_.data()};
  const int strides[3] = {width_, half, half};
  Handle& h = *handle_;
  h.size = h.capacity;
  unsigned char* out = h.out;
  if (tjCompressFromYUVPlanes(h.compressor.get(), planes, width_, strides, height_, TJSAMP_422,
                              &out, &h.size, quality_, TJFLAG_NOREALLOC) != 0) {
    return lasercam::fail("jpeg encoder: tjCompressFromYUVPlanes: ",
                          tj_message(h.compressor.get()));
  }
  return std::span<const std::uint8_t>(h.out, h.size);
}

lasercam::Result<JpegInfo> decode_jpeg(std::span<const std::uint8_t> jpeg,
                                       std::vector<std::uint8_t>* luma) {
  TjHandle handle(tjInitDecompress());
  if (!handle) return lasercam::fail("jpeg decode: tjInitDecompress: ", tj_message(nullptr));
  int width = 0;
  int height = 0;
  int subsamp = 0;
  int colorspace = 0;
  // TurboJPEG 2.x takes a non-const source pointer but does not write through it.
  auto* src = const_cast<unsigned char*>(jpeg.data());
  const auto size = static_cast<unsigned long>(jpeg.size());
  if (tjDecompressHeader3(handle.get(), src, size, &width, &height, &subsamp, &colorspace) != 0) {
    return lasercam::fail("jpeg decode: tjDecompressHeader3: ", tj_message(handle.get()));
  }
  JpegInfo info{width, height, subsamp == TJSAMP_422};
  if (luma != nullptr) {
    luma->resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
    if (tjDecompress2(handle.get(), src, size, luma->data(), width, width, height, TJPF_GRAY,
                      0) != 0) {
      return lasercam::fail("jpeg decode: tjDecompress2: ", tj_message(handle.get()));
    }
  }
  return info;
}

}  // namespace lasercamd

#include "lasercam/camera_socket.hpp"

#include <algorithm>
#include <cstring>
#include <string>

namespace lasercam::camsock {
namespace {

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint16_t get_u16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
std::uint64_t get_u64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}

}  // namespace

std::array<std::uint8_t, kHeaderBytes> encode_header(const FrameHeader& h) {
  std::array<std::uint8_t, kHeaderBytes> out{};
  std::copy(kMagic.begin(), kMagic.end(), out.begin());
  put_u16(&out[4], kVersion);
  put_u16(&out[6], static_cast<std::uint16_t>(kHeaderBytes));
  put_u32(&out[8], h.sequence);
  put_u32(&out[12], h.width);
  put_u32(&out[16], h.height);
  put_u32(&out[20], h.fourcc);
  put_u64(&out[24], static_cast<std::uint64_t>(h.exposure_start_mono_us));
  put_u32(&out[32], static_cast<std::uint32_t>(h.exposure_us));
  put_u32(&out[36], h.flags);
  put_u32(&out[40], h.payload_bytes);
  put_u32(&out[44], 0);
  return out;
}

std::vector<std::uint8_t> encode_frame(FrameHeader h, std::span<const std::uint8_t> payload) {
  h.payload_bytes = static_cast<std::uint32_t>(payload.size());
  const auto head = encode_header(h);
  std::vector<std::uint8_t> out(head.size() + payload.size());
  std::memcpy(out.data(), head.data(), head.size());
  if (!payload.empty()) std::memcpy(out.data() + head.size(), payload.data(), payload.size());
  return out;
}

Result<FrameHeader> decode_header(std::span<const std::uint8_t> bytes) {
  if (bytes.size() < kHeaderBytes) {
    return fail("camera socket header: ", std::to_string(bytes.size()), " bytes, need ",
                std::to_string(kHeaderBytes));
  }
  const std::uint8_t* p = bytes.data();
  if (!std::equal(kMagic.begin(), kMagic.end(), p)) {
    return fail("camera socket header: bad magic (expected \"LCAM\")");
  }
  const std::uint16_t version = get_u16(p + 4);
  if (version != kVersion) {
    return fail("camera socket header: version ", std::to_string(version), ", this reader knows ",
                std::to_string(kVersion));
  }
  const std::uint16_t size = get_u16(p + 6);
  if (size != kHeaderBytes) {
    return fail("camera socket header: header size ", std::to_string(size), ", expected ",
                std::to_string(kHeaderBytes));
  }
  FrameHeader h;
  h.sequence = get_u32(p + 8);
  h.width = get_u32(p + 12);
  h.height = get_u32(p + 16);
  h.fourcc = get_u32(p + 20);
  h.exposure_start_mono_us = static_cast<std::int64_t>(get_u64(p + 24));
  h.exposure_us = static_cast<std::int32_t>(get_u32(p + 32));
  h.flags = get_u32(p + 36);
  h.payload_bytes = get_u32(p + 40);
  if (h.width == 0 || h.height == 0 || h.width > kMaxDimension || h.height > kMaxDimension) {
    return fail("camera socket header: image size ", std::to_string(h.width), "x",
                std::to_string(h.height), " out of range");
  }
  if (h.payload_bytes > kMaxPayloadBytes) {
    return fail("camera socket header: payload of ", std::to_string(h.payload_bytes),
                " bytes exceeds ", std::to_string(kMaxPayloadBytes));
  }
  if (h.exposure_us < 0) {
    return fail("camera socket header: negative exposure ", std::to_string(h.exposure_us));
  }
  return h;
}

void FrameReader::feed(std::span<const std::uint8_t> bytes) {
  if (start_ > 0 && start_ >= buffer_.size() / 2) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(start_));
    start_ = 0;
  }
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

Result<std::optional<Frame>> FrameReader::next() {
  if (error_) return tl::unexpected(*error_);
  const std::size_t avail = buffer_.size() - start_;
  if (avail < kHeaderBytes) return std::optional<Frame>{};
  const std::span<const std::uint8_t> view(buffer_.data() + start_, avail);
  auto header = decode_header(view);
  if (!header) {
    error_ = header.error();
    return tl::unexpected(*error_);
  }
  if (avail < kHeaderBytes + header->payload_bytes) return std::optional<Frame>{};
  Frame f;
  f.header = *header;
  const auto* payload = buffer_.data() + start_ + kHeaderBytes;
  f.payload.assign(payload, payload + header->payload_bytes);
  start_ += kHeaderBytes + header->payload_bytes;
  if (start_ == buffer_.size()) {
    buffer_.clear();
    start_ = 0;
  }
  return std::optional<Frame>(std::move(f));
}

void FrameReader::reset() {
  buffer_.clear();
  start_ = 0;
  error_.reset();
}

}  // namespace lasercam::camsock

// The simulator's camera on a Unix stream socket: a tiny framing, pure (no I/O here).
//
// The server (lasercam-sim) accepts clients on a Unix stream socket and writes, for every
// frame, a fixed 48-byte little-endian header followed by `payload_bytes` of payload (a JPEG
// for FOURCC 'MJPG'). Sim and daemon run on one machine and share CLOCK_MONOTONIC, so the
// exposure start is sent as CLOCK_MONOTONIC microseconds. docs/camera-socket.md is the spec.
//
//   offset size  field
//   0      4     magic "LCAM"
//   4      2     version (1)
//   6      2     header size (48)
//   8      4     sequence (frame counter of the source, +1 per frame rendered; gaps = drops)
//   12     4     width  (pixels)
//   16     4     height (pixels)
//   20     4     FOURCC ('M','J','P','G' = 0x47504A4D)
//   24     8     exposure start, CLOCK_MONOTONIC microseconds (signed)
//   32     4     exposure duration, microseconds (signed, >= 0)
//   36     4     flags (0; reserved)
//   40     4     payload bytes (<= kMaxPayloadBytes)
//   44     4     reserved (0)
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "lasercam/result.hpp"

namespace lasercam::camsock {

inline constexpr std::array<std::uint8_t, 4> kMagic = {'L', 'C', 'A', 'M'};
inline constexpr std::uint16_t kVersion = 1;
inline constexpr std::size_t kHeaderBytes = 48;
inline constexpr std::uint32_t kMaxPayloadBytes = 16u << 20;  // 16 MiB
inline constexpr std::uint32_t kMaxDimension = 16384;
inline constexpr std::uint32_t kFourccMjpg = 0x47504A4Du;  // 'M','J','P','G'

struct FrameHeader {
  std::uint32_t sequence = 0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;
  std::uint32_t fourcc = kFourccMjpg;
  std::int64_t exposure_start_mono_us = 0;
  std::int32_t exposure_us = 0;
  std::uint32_t flags = 0;
  std::uint32_t payload_bytes = 0;
};

// The 48 header bytes.
[[nodiscard]] std::array<std::uint8_t, kHeaderBytes> encode_header(const FrameHeader& h);
// Header then payload, ready to write (payload_bytes is taken from the payload).
[[nodiscard]] std::vector<std::uint8_t> encode_frame(FrameHeader h,
                                                     std::span<const std::uint8_t> payload);
// Decodes the first kHeaderBytes of `bytes`. Errors: too short, bad magic, unknown version,
// bad header size, zero or oversized dimensions, oversized payload, negative exposure.
[[nodiscard]] Result<FrameHeader> decode_header(std::span<const std::uint8_t> bytes);

struct Frame {
  FrameHeader header;
  std::vector<std::uint8_t> payload;
};

// Incremental reader for a non-blocking socket: feed whatever read() returned, then call
// next() until it returns nullopt. A bad header is an error that sticks (the stream cannot be
// trusted after it): the caller closes the connection and reconnects.
class FrameReader {
 public:
  void feed(std::span<const std::uint8_t> bytes);
  [[nodiscard]] Result<std::optional<Frame>> next();
  // Bytes buffered and not yet returned as a frame.
  [[nodiscard]] std::size_t buffered() const { return buffer_.size() - start_; }
  void reset();

 private:
  std::vector<std::uint8_t> buffer_;
  std::size_t start_ = 0;
  std::optional<Error> error_;
};

}  // namespace lasercam::camsock

// A camera the daemon polls: the V4L2 backend (/dev/videoN) or the simulator's socket
// backend (unix:PATH), chosen by the configured device string. Non-blocking: the daemon's
// poll loop waits on fd() and calls read() when it is readable. No exception leaves here.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "lasercam/result.hpp"

namespace lasercamd {

struct CameraSettings {
  std::string device;          // "/dev/video0" or "unix:/run/lasercam-sim/camera.sock"
  int width = 640;             // requested; the backend reports what it got
  int height = 480;
  int fps = 10;
  int buffers = 4;             // V4L2 mmap buffers (at least 4)
  int jpeg_quality = 90;       // for YUYV frames encoded by the daemon
};

struct CameraFrame {
  std::span<const std::uint8_t> data;  // valid until the next read() or close()
  std::uint32_t fourcc = 0;            // V4L2 FOURCC of data ('MJPG' or 'YUYV')
  int width = 0;
  int height = 0;
  std::int64_t exposure_start_mono_us = 0;  // CLOCK_MONOTONIC microseconds
  std::int32_t exposure_us = 0;
  std::uint32_t sequence = 0;               // the source's frame counter
};

class CameraSource {
 public:
  virtual ~CameraSource() = default;
  // Opens and starts streaming. Errors name the device and the failing step.
  virtual lasercam::Result<void> open() = 0;
  // The fd to poll for POLLIN (-1 when closed).
  [[nodiscard]] virtual int fd() const = 0;
  // Reads what is ready: a frame, nothing yet (nullopt), or an error (the caller closes and
  // reopens with backoff).
  virtual lasercam::Result<std::optional<CameraFrame>> read() = 0;
  virtual void close() = 0;
  [[nodiscard]] virtual std::string describe() const = 0;  // for logs and status
};

// FOURCC helper: fourcc('M','J','P','G').
constexpr std::uint32_t fourcc(char a, char b, char c, char d) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(a)) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b)) << 8) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(c)) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(d)) << 24);
}

}  // namespace lasercamd

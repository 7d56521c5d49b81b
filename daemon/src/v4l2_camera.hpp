// The V4L2 camera backend (/dev/videoN): raw ioctls on linux/videodev2.h, no libv4l2.
//   open(): open O_CLOEXEC|O_NONBLOCK, VIDIOC_QUERYCAP (a video capture device with
//   streaming I/O), VIDIOC_S_FMT asking MJPEG and falling back to YUYV (the driver may also
//   change the size: the backend uses what it chose and says so in notes()), VIDIOC_S_PARM
//   for the frame rate, VIDIOC_REQBUFS (mmap, at least 4), mmap, VIDIOC_QBUF all,
//   VIDIOC_STREAMON.
//   read(): VIDIOC_DQBUF (non-blocking; nothing ready -> nullopt) after re-queueing the
//   buffer handed out by the previous read(); no allocation. The buffer's CLOCK_MONOTONIC
//   timestamp (V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC) becomes exposure_start_mono_us: as is when
//   the driver stamps the start of exposure (TSTAMP_SRC_SOE, e.g. uvcvideo), less one frame
//   period when it stamps the end of the frame (TSTAMP_SRC_EOF); a driver with other
//   timestamps gets the dequeue time.
//   close(): VIDIOC_STREAMOFF, munmap, VIDIOC_REQBUFS(0), close.
// Every error is "<device>: <ioctl or step>: <strerror> (-errno)" and leaves the camera as it
// was (open() cleans up after itself); after a read() error the caller closes and reopens.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "camera_source.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercamd {

// What open() negotiated with the driver.
struct V4l2Format {
  std::uint32_t fourcc = 0;  // 'MJPG' or 'YUYV'
  int width = 0;
  int height = 0;
  std::uint32_t bytes_per_line = 0;
  std::uint32_t size_image = 0;
  int buffers = 0;                 // mmap buffers the driver granted
  double fps = 0.0;                // from the timeperframe the driver reports (0 if unknown)
  bool monotonic_timestamps = false;  // V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC seen
  bool timestamp_start_of_exposure = false;  // V4L2_BUF_FLAG_TSTAMP_SRC_SOE seen
};

class V4l2Camera final : public CameraSource {
 public:
  static constexpr int kMaxBuffers = 16;
  static constexpr int kMinBuffers = 4;

  explicit V4l2Camera(CameraSettings settings);
  ~V4l2Camera() override;
  V4l2Camera(const V4l2Camera&) = delete;
  V4l2Camera& operator=(const V4l2Camera&) = delete;

  lasercam::Result<void> open() override;
  [[nodiscard]] int fd() const override { return fd_.get(); }
  lasercam::Result<std::optional<CameraFrame>> read() override;
  void close() override;
  [[nodiscard]] std::string describe() const override;

  // What the driver chose (valid after open()).
  [[nodiscard]] const V4l2Format& format() const { return format_; }
  // How the driver's choice differs from what was asked ("" when it gave what was asked),
  // e.g. "asked MJPG 1000x700, driver chose YUYV 1280x720".
  [[nodiscard]] const std::string& notes() const { return notes_; }
  [[nodiscard]] const std::string& driver() const { return driver_; }
  [[nodiscard]] const std::string& card() const { return card_; }
  // Buffers currently mmapped (0 after close(): nothing leaked).
  [[nodiscard]] int mapped_buffers() const;
  [[nodiscard]] bool streaming() const { return streaming_; }
  // Frames handed out since open().
  [[nodiscard]] std::uint64_t frames() const { return frames_; }

 private:
  struct Buffer {
    void* start = nullptr;
    std::size_t length = 0;
  };

  lasercam::Result<void> query_capabilities();
  lasercam::Result<void> negotiate_format();
  void negotiate_frame_rate();
  lasercam::Result<void> map_buffers();
  lasercam::Result<void> queue_buffer(std::uint32_t index);
  void release_buffers();

  CameraSettings settings_;
  lasercam::UniqueFd fd_;
  std::array<Buffer, kMaxBuffers> buffers_{};
  int buffer_count_ = 0;        // granted by REQBUFS (0 = none requested)
  int held_buffer_ = -1;        // dequeued by the last read(), re-queued by the next
  bool streaming_ = false;
  std::uint32_t capabilities_ = 0;
  V4l2Format format_;
  std::string notes_;
  std::string driver_;
  std::string card_;
  std::uint64_t frames_ = 0;
  std::int64_t eof_correction_us_ = 0;  // subtracted from end-of-frame timestamps
};

// "YUYV" from a FOURCC.
[[nodiscard]] std::string fourcc_name(std::uint32_t fourcc);

}  // namespace lasercamd

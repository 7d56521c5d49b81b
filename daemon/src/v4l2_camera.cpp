#include "v4l2_camera.hpp"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <sys/ioctl.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <utility>

#include "lasercam/clock.hpp"

namespace lasercamd {

namespace {

// ioctl, retried when a signal interrupts it.
int xioctl(int fd, unsigned long request, void* arg) {
  int r = 0;
  do {
    r = ::ioctl(fd, request, arg);
  } while (r < 0 && errno == EINTR);
  return r;
}

// "<device>: <step>: <strerror> (-errno)", the shape of every error here.
tl::unexpected<lasercam::Error> errno_error(const std::string& device, const char* step,
                                            int err) {
  return lasercam::fail(device, ": ", step, ": ", std::strerror(err), " (-",
                        std::to_string(err), ")");
}

std::string size_name(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string c_string(const std::uint8_t* text, std::size_t capacity) {
  const auto* begin = reinterpret_cast<const char*>(text);
  return std::string(begin, strnlen(begin, capacity));
}

std::string hex(std::uint32_t value) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string out = "0x";
  for (int shift = 28; shift >= 0; shift -= 4) out.push_back(kDigits[(value >> shift) & 0xf]);
  return out;
}

constexpr std::uint32_t kMjpeg = V4L2_PIX_FMT_MJPEG;
constexpr std::uint32_t kYuyv = V4L2_PIX_FMT_YUYV;

}  // namespace

std::string fourcc_name(std::uint32_t code) {
  std::string out;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((code >> (8 * i)) & 0xff);
    out.push_back(c >= 32 && c < 127 ? c : '?');
  }
  return out;
}

V4l2Camera::V4l2Camera(CameraSettings settings) : settings_(std::move(settings)) {}

V4l2Camera::~V4l2Camera() { close(); }

int V4l2Camera::mapped_buffers() const {
  return static_cast<int>(std::count_if(buffers_.begin(), buffers_.end(),
                                        [](const Buffer& b) { return b.start != nullptr; }));
}

lasercam::Result<void> V4l2Camera::open() {
  close();
  format_ = V4l2Format{};
  notes_.clear();
  frames_ = 0;
  const std::string& dev = settings_.device;
  const int fd = ::open(dev.c_str(), O_RDWR | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return errno_error(dev, "open", errno);
  fd_.reset(fd);

  auto result = query_capabilities()
                    .and_then([&] { return negotiate_format(); })
                    .and_then([&] {
                      negotiate_frame_rate();
                      return map_buffers();
                    })
                    .and_then([&]() -> lasercam::Result<void> {
                      for (int i = 0; i < buffer_count_; ++i) {
                        if (auto q = queue_buffer(static_cast<std::uint32_t>(i)); !q) return q;
                      }
                      int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
                      if (xioctl(fd_.get(), VIDIOC_STREAMON, &type) < 0) {
                        return errno_error(dev, "VIDIOC_STREAMON", errno);
                      }
                      streaming_ = true;
                      return lasercam::ok();
                    });
  if (!result) close();
  return result;
}

lasercam::Result<void> V4l2Camera::query_capabilities() {
  const std::string& dev = settings_.device;
  v4l2_capability cap{};
  if (xioctl(fd_.get(), VIDIOC_QUERYCAP, &cap) < 0) {
    return errno_error(dev, "VIDIOC_QUERYCAP", errno);
  }
  driver_ = c_string(cap.driver, sizeof cap.driver);
  card_ = c_string(cap.card, sizeof cap.card);
  // The capabilities of this node (device_caps) rather than of the whole physical device.
  capabilities_ =
      (cap.capabilities & V4L2_CAP_DEVICE_CAPS) != 0 ? cap.device_caps : cap.capabilities;
  if ((capabilities_ & V4L2_CAP_VIDEO_CAPTURE) == 0) {
    return lasercam::fail(dev, ": VIDIOC_QUERYCAP: not a video capture device (driver '",
                          driver_, "', card '", card_, "', device caps ", hex(capabilities_),
                          ((capabilities_ & V4L2_CAP_VIDEO_CAPTURE_MPLANE) != 0
                               ? ": multi-planar capture only, not supported"
                               : ""),
                          ") (-", std::to_string(ENODEV), ")");
  }
  if ((capabilities_ & V4L2_CAP_STREAMING) == 0) {
    return lasercam::fail(dev, ": VIDIOC_QUERYCAP: no streaming (mmap) I/O (driver '", driver_,
                          "', device caps ", hex(capabilities_), ") (-",
                          std::to_string(ENODEV), ")");
  }
  return lasercam::ok();
}

lasercam::Result<void> V4l2Camera::negotiate_format() {
  const std::string& dev = settings_.device;
  v4l2_format fmt{};
  auto try_format = [&](std::uint32_t pixelformat) -> lasercam::Result<void> {
    fmt = v4l2_format{};
    fmt.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    fmt.fmt.pix.width = static_cast<std::uint32_t>(settings_.width);
    fmt.fmt.pix.height = static_cast<std::uint32_t>(settings_.height);
    fmt.fmt.pix.pixelformat = pixelformat;
    fmt.fmt.pix.field = V4L2_FIELD_NONE;
    if (xioctl(fd_.get(), VIDIOC_S_FMT, &fmt) < 0) {
      return errno_error(dev, "VIDIOC_S_FMT", errno);
    }
    return lasercam::ok();
  };
  // Prefer MJPEG (passed through); a driver without it answers with a format of its own.
  if (auto r = try_format(kMjpeg); !r) return r;
  if (fmt.fmt.pix.pixelformat != kMjpeg) {
    if (auto r = try_format(kYuyv); !r) return r;
  }
  const std::uint32_t got = fmt.fmt.pix.pixelformat;
  if (got != kMjpeg && got != kYuyv) {
    return lasercam::fail(dev, ": VIDIOC_S_FMT: driver offers neither MJPG nor YUYV (chose ",
                          fourcc_name(got), ") (-", std::to_string(EINVAL), ")");
  }
  format_.fourcc = got;
  format_.width = static_cast<int>(fmt.fmt.pix.width);
  format_.height = static_cast<int>(fmt.fmt.pix.height);
  format_.bytes_per_line = fmt.fmt.pix.bytesperline;
  format_.size_image = fmt.fmt.pix.sizeimage;
  if (format_.width <= 0 || format_.height <= 0) {
    return lasercam::fail(dev, ": VIDIOC_S_FMT: driver chose an empty size ",
                          size_name(format_.width, format_.height), " (-",
                          std::to_string(EINVAL), ")");
  }
  if (got == kYuyv && format_.bytes_per_line < static_cast<std::uint32_t>(2 * format_.width)) {
    format_.bytes_per_line = static_cast<std::uint32_t>(2 * format_.width);
  }
  if (got != kMjpeg || format_.width != settings_.width || format_.height != settings_.height) {
    notes_ = "asked MJPG " + size_name(settings_.width, settings_.height) + ", driver chose " +
             fourcc_name(got) + " " + size_name(format_.width, format_.height);
  }
  return lasercam::ok();
}

void V4l2Camera::negotiate_frame_rate() {
  // Not fatal: a driver without VIDIOC_S_PARM streams at its own rate.
  v4l2_streamparm parm{};
  parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  if (xioctl(fd_.get(), VIDIOC_G_PARM, &parm) < 0) return;
  if (settings_.fps > 0 && (parm.parm.capture.capability & V4L2_CAP_TIMEPERFRAME) != 0) {
    parm.parm.capture.timeperframe.numerator = 1;
    parm.parm.capture.timeperframe.denominator = static_cast<std::uint32_t>(settings_.fps);
    if (xioctl(fd_.get(), VIDIOC_S_PARM, &parm) < 0) return;
  }
  const auto& tpf = parm.parm.capture.timeperframe;
  if (tpf.numerator != 0) {
    format_.fps = static_cast<double>(tpf.denominator) / static_cast<double>(tpf.numerator);
  }
  if (settings_.fps > 0 && format_.fps > 0 &&
      std::abs(format_.fps - settings_.fps) > 0.01 * settings_.fps) {
    if (!notes_.empty()) notes_ += "; ";
    notes_ += "asked " + std::to_string(settings_.fps) + " fps, driver chose " +
              std::to_string(format_.fps).substr(0, 6) + " fps";
  }
}

lasercam::Result<void> V4l2Camera::map_buffers() {
  const std::string& dev = settings_.device;
  v4l2_requestbuffers req{};
  req.count = static_cast<std::uint32_t>(std::clamp(settings_.buffers, kMinBuffers, kMaxBuffers));
  req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  req.memory = V4L2_MEMORY_MMAP;
  if (xioctl(fd_.get(), VIDIOC_REQBUFS, &req) < 0) {
    return errno_error(dev, "VIDIOC_REQBUFS", errno);
  }
  buffer_count_ = static_cast<int>(std::min<std::uint32_t>(req.count, kMaxBuffers));
  if (req.count < static_cast<std::uint32_t>(kMinBuffers) || req.count > kMaxBuffers) {
    return lasercam::fail(dev, ": VIDIOC_REQBUFS: driver granted ", std::to_string(req.count),
                          " mmap buffers, need ", std::to_string(kMinBuffers), " to ",
                          std::to_string(kMaxBuffers), " (-", std::to_string(ENOMEM), ")");
  }
  format_.buffers = buffer_count_;
  for (int i = 0; i < buffer_count_; ++i) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    buf.index = static_cast<std::uint32_t>(i);
    if (xioctl(fd_.get(), VIDIOC_QUERYBUF, &buf) < 0) {
      return errno_error(dev, "VIDIOC_QUERYBUF", errno);
    }
    void* start = ::mmap(nullptr, buf.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_.get(),
                         static_cast<off_t>(buf.m.offset));
    if (start == MAP_FAILED) return errno_error(dev, "mmap", errno);
    buffers_[static_cast<std::size_t>(i)] = Buffer{start, buf.length};
    if (i == 0) {
      format_.monotonic_timestamps = (buf.flags & V4L2_BUF_FLAG_TIMESTAMP_MASK) ==
                                     V4L2_BUF_FLAG_TIMESTAMP_MONOTONIC;
      format_.timestamp_start_of_exposure =
          (buf.flags & V4L2_BUF_FLAG_TSTAMP_SRC_MASK) == V4L2_BUF_FLAG_TSTAMP_SRC_SOE;
    }
  }
  // An end-of-frame timestamp is turned into the frame's start by one frame period (the
  // readout time of a sensor streaming at that rate); start-of-exposure ones are used as is.
  eof_correction_us_ = 0;
  if (format_.monotonic_timestamps && !format_.timestamp_start_of_exposure && format_.fps > 0) {
    eof_correction_us_ = static_cast<std::int64_t>(std::lround(1e6 / format_.fps));
  }
  if (!format_.monotonic_timestamps) {
    if (!notes_.empty()) notes_ += "; ";
    notes_ += "driver timestamps are not CLOCK_MONOTONIC: frames stamped at dequeue";
  }
  return lasercam::ok();
}

lasercam::Result<void> V4l2Camera::queue_buffer(std::uint32_t index) {
  v4l2_buffer buf{};
  buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
  buf.memory = V4L2_MEMORY_MMAP;
  buf.index = index;
  if (xioctl(fd_.get(), VIDIOC_QBUF, &buf) < 0) {
    return errno_error(settings_.device, "VIDIOC_QBUF", errno);
  }
  return lasercam::ok();
}

lasercam::Result<std::optional<CameraFrame>> V4l2Camera::read() {
  const std::string& dev = settings_.device;
  if (!fd_.valid() || !streaming_) {
    return lasercam::fail(dev, ": read: not streaming (-", std::to_string(EBADF), ")");
  }
  // The frame handed out last time is no longer in use: give its buffer back to the driver.
  if (held_buffer_ >= 0) {
    const auto index = static_cast<std::uint32_t>(std::exchange(held_buffer_, -1));
    if (auto q = queue_buffer(index); !q) return tl::unexpected(q.error());
  }
  for (;;) {
    v4l2_buffer buf{};
    buf.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    buf.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_.get(), VIDIOC_DQBUF, &buf) < 0) {
      const int err = errno;
      if (err == EAGAIN) return std::optional<CameraFrame>{};
      return errno_error(dev, "VIDIOC_DQBUF", err);
    }
    if (buf.index >= static_cast<std::uint32_t>(buffer_count_)) {
      return lasercam::fail(dev, ": VIDIOC_DQBUF: buffer index ", std::to_string(buf.index),
                            " out of range (-", std::to_string(EINVAL), ")");
    }
    if ((buf.flags & V4L2_BUF_FLAG_ERROR) != 0) {
      // The driver says this frame is damaged: give the buffer back, try the next one.
      if (auto q = queue_buffer(buf.index); !q) return tl::unexpected(q.error());
      continue;
    }
    const Buffer& mapped = buffers_[buf.index];
    std::size_t used = buf.bytesused != 0 ? buf.bytesused : format_.size_image;
    used = std::min(used, mapped.length);
    CameraFrame frame;
    frame.data = std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(mapped.start),
                                               used);
    frame.fourcc = format_.fourcc;
    frame.width = format_.width;
    frame.height = format_.height;
    frame.exposure_start_mono_us =
        format_.monotonic_timestamps
            ? static_cast<std::int64_t>(buf.timestamp.tv_sec) * 1000000 +
                  buf.timestamp.tv_usec - eof_correction_us_
            : lasercam::monotonic_us();
    frame.sequence = buf.sequence;
    held_buffer_ = static_cast<int>(buf.index);
    ++frames_;
    return std::optional<CameraFrame>(frame);
  }
}

void V4l2Camera::release_buffers() {
  for (Buffer& b : buffers_) {
    if (b.start != nullptr) ::munmap(b.start, b.length);
    b = Buffer{};
  }
  if (buffer_count_ > 0 && fd_.valid()) {
    // Frees the driver's buffers now rather than at close (errors here change nothing).
    v4l2_requestbuffers req{};
    req.count = 0;
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_.get(), VIDIOC_REQBUFS, &req);
  }
  buffer_count_ = 0;
}

void V4l2Camera::close() {
  if (fd_.valid() && streaming_) {
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_.get(), VIDIOC_STREAMOFF, &type);
  }
  streaming_ = false;
  held_buffer_ = -1;
  release_buffers();
  fd_.reset();
}

std::string V4l2Camera::describe() const {
  std::string out = "V4L2 " + settings_.device;
  if (!fd_.valid()) return out + " (closed)";
  out += " [" + driver_ + ": " + card_ + "] " + fourcc_name(format_.fourcc) + " " +
         size_name(format_.width, format_.height);
  if (format_.fps > 0) out += " @" + std::to_string(format_.fps).substr(0, 5) + " fps";
  out += ", " + std::to_string(format_.buffers) + " mmap buffers, timestamps ";
  out += format_.monotonic_timestamps
             ? (format_.timestamp_start_of_exposure
                    ? "monotonic (start of exposure)"
                    : "monotonic (end of frame, less " + std::to_string(eof_correction_us_) +
                          " us)")
             : "at dequeue";
  if (!notes_.empty()) out += " (" + notes_ + ")";
  return out;
}

}  // namespace lasercamd

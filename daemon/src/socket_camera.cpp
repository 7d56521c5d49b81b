#include "socket_camera.hpp"

#include <fcntl.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "v4l2_camera.hpp"

namespace lasercamd {

SocketCamera::SocketCamera(CameraSettings settings, std::string path)
    : settings_(std::move(settings)), path_(std::move(path)) {}

lasercam::Result<void> SocketCamera::open() {
  close();
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.size() >= sizeof(addr.sun_path)) return lasercam::fail("unix:", path_, ": path too long");
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  lasercam::UniqueFd fd(::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0));
  if (!fd) return lasercam::fail("unix:", path_, ": socket: ", std::strerror(errno));
  if (::connect(fd.get(), reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    return lasercam::fail("unix:", path_, ": connect: ", std::strerror(errno));
  }
  const int flags = ::fcntl(fd.get(), F_GETFL);
  ::fcntl(fd.get(), F_SETFL, flags | O_NONBLOCK);
  fd_ = std::move(fd);
  reader_.reset();
  return lasercam::ok();
}

lasercam::Result<std::optional<CameraFrame>> SocketCamera::read() {
  if (!fd_) return lasercam::fail("unix:", path_, ": not connected");
  // Drain the socket, keep only the newest complete frame.
  for (;;) {
    const ssize_t n = ::read(fd_.get(), buf_.data(), buf_.size());
    if (n > 0) {
      reader_.feed({buf_.data(), static_cast<std::size_t>(n)});
      continue;
    }
    if (n == 0) return lasercam::fail("unix:", path_, ": the simulator closed the camera socket");
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    return lasercam::fail("unix:", path_, ": read: ", std::strerror(errno));
  }
  std::optional<lasercam::camsock::Frame> newest;
  for (;;) {
    auto next = reader_.next();
    if (!next) return tl::unexpected(next.error().context("unix:" + path_));
    if (!*next) break;
    newest = std::move(**next);
  }
  if (!newest) return std::optional<CameraFrame>{};
  current_ = std::move(newest);
  CameraFrame f;
  f.data = current_->payload;
  f.fourcc = current_->header.fourcc;
  f.width = static_cast<int>(current_->header.width);
  f.height = static_cast<int>(current_->header.height);
  f.exposure_start_mono_us = current_->header.exposure_start_mono_us;
  f.exposure_us = current_->header.exposure_us;
  f.sequence = current_->header.sequence;
  return std::optional<CameraFrame>{f};
}

void SocketCamera::close() {
  fd_.reset();
  reader_.reset();
}

lasercam::Result<std::unique_ptr<CameraSource>> make_camera(const CameraSettings& settings) {
  const std::string& d = settings.device;
  if (d.rfind("unix:", 0) == 0 && d.size() > 5) {
    return std::unique_ptr<CameraSource>(std::make_unique<SocketCamera>(settings, d.substr(5)));
  }
  if (d.rfind("/dev/", 0) == 0) {
    return std::unique_ptr<CameraSource>(std::make_unique<V4l2Camera>(settings));
  }
  return lasercam::fail("camera device '", d, "': expected /dev/videoN or unix:PATH");
}

}  // namespace lasercamd

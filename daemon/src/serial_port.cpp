#include "serial_port.hpp"

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace lasercamd {
namespace {

speed_t speed_of(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 500000:
      return B500000;
    default:
      return B0;
  }
}

std::string errno_text(const char* what) {
  return std::string(what) + ": " + std::strerror(errno);
}

}  // namespace

bool SerialPort::supported_baud(int baud) { return speed_of(baud) != B0; }

lasercam::Result<SerialPort> SerialPort::open(const std::string& path, int baud) {
  if (!supported_baud(baud)) return lasercam::fail(path, ": unsupported baud rate ", std::to_string(baud));
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return lasercam::fail(path, ": ", errno_text("open"));
  SerialPort port;
  port.fd_.reset(fd);
  port.path_ = path;
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return lasercam::fail(path, ": ", errno_text("tcgetattr"));
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS);
  tio.c_cflag = (tio.c_cflag & ~static_cast<tcflag_t>(CSIZE)) | CS8;
  tio.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) return lasercam::fail(path, ": ", errno_text("tcsetattr"));
  if (auto r = port.set_baud(baud); !r) return tl::unexpected(r.error());
  ::tcflush(fd, TCIOFLUSH);
  return port;
}

lasercam::Result<void> SerialPort::set_baud(int baud) {
  const speed_t s = speed_of(baud);
  if (s == B0) return lasercam::fail(path_, ": unsupported baud rate ", std::to_string(baud));
  termios tio{};
  if (::tcgetattr(fd_.get(), &tio) != 0) return lasercam::fail(path_, ": ", errno_text("tcgetattr"));
  ::cfsetispeed(&tio, s);
  ::cfsetospeed(&tio, s);
  if (::tcsetattr(fd_.get(), TCSADRAIN, &tio) != 0) {
    return lasercam::fail(path_, ": ", errno_text("tcsetattr (baud)"));
  }
  baud_ = baud;
  return lasercam::ok();
}

lasercam::Result<std::size_t> SerialPort::read(std::span<std::uint8_t> buf) {
  for (;;) {
    const ssize_t n = ::read(fd_.get(), buf.data(), buf.size());
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) return std::size_t{0};
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return std::size_t{0};
    return lasercam::fail(path_, ": ", errno_text("read"));
  }
}

lasercam::Result<void> SerialPort::write(std::span<const std::uint8_t> bytes, int timeout_ms) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd_.get(), bytes.data(), bytes.size());
    if (n > 0) {
      bytes = bytes.subspan(static_cast<std::size_t>(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd p{fd_.get(), POLLOUT, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r <= 0) return lasercam::fail(path_, ": write timed out");
      if (p.revents & (POLLERR | POLLHUP | POLLNVAL)) return lasercam::fail(path_, ": hangup on write");
      continue;
    }
    return lasercam::fail(path_, ": ", errno_text("write"));
  }
  return lasercam::ok();
}

void SerialPort::flush() {
  if (fd_.valid()) ::tcflush(fd_.get(), TCIOFLUSH);
}

}  // namespace lasercamd

#include "lasercam/sim/pty.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>

namespace lasercam::sim {
namespace {
std::string errno_text() { return std::strerror(errno); }

int speed_to_baud(speed_t s) {
  switch (s) {
    case B1200: return 1200;
    case B2400: return 2400;
    case B4800: return 4800;
    case B9600: return 9600;
    case B19200: return 19200;
    case B38400: return 38400;
    case B57600: return 57600;
    case B115200: return 115200;
    case B230400: return 230400;
    case B460800: return 460800;
    case B500000: return 500000;
    case B576000: return 576000;
    case B921600: return 921600;
    default: return 0;
  }
}
}  // namespace

Result<void> PtyPort::open(const std::string& link) {
  close();
  struct stat st {};
  if (::lstat(link.c_str(), &st) == 0) {
    if (!S_ISLNK(st.st_mode)) return fail(link, ": exists and is not a symlink; refusing to replace it");
    ::unlink(link.c_str());
  }
  UniqueFd m(::posix_openpt(O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!m) return fail("posix_openpt: ", errno_text());
  if (::grantpt(m.get()) != 0 || ::unlockpt(m.get()) != 0) return fail("grantpt/unlockpt: ", errno_text());
  char name[128] = {};
  if (::ptsname_r(m.get(), name, sizeof name) != 0) return fail("ptsname: ", errno_text());
  UniqueFd s(::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC));
  if (!s) return fail(name, ": ", errno_text());
  termios t{};
  if (::tcgetattr(s.get(), &t) == 0) {
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, B9600);
    ::cfsetospeed(&t, B9600);
    ::tcsetattr(s.get(), TCSANOW, &t);
  }
  if (::symlink(name, link.c_str()) != 0) return fail(link, ": cannot link the pty: ", errno_text());
  master_ = std::move(m);
  slave_ = std::move(s);
  link_ = link;
  slave_name_ = name;
  return ok();
}

void PtyPort::close() {
  if (!link_.empty()) {
    struct stat st {};
    if (::lstat(link_.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
      char target[256] = {};
      const ssize_t n = ::readlink(link_.c_str(), target, sizeof target - 1);
      if (n > 0 && slave_name_ == std::string(target, static_cast<std::size_t>(n))) {
        ::unlink(link_.c_str());
      }
    }
    link_.clear();
  }
  slave_.reset();
  master_.reset();
}

int PtyPort::host_baud() const {
  if (!master_) return 0;
  termios t{};
  if (::tcgetattr(master_.get(), &t) != 0) return 0;
  return speed_to_baud(::cfgetospeed(&t));
}

std::size_t PtyPort::read(std::span<std::uint8_t> buf) {
  if (!master_) return 0;
  const ssize_t n = ::read(master_.get(), buf.data(), buf.size());
  return n > 0 ? static_cast<std::size_t>(n) : 0;
}

std::size_t PtyPort::write(std::span<const std::uint8_t> bytes) {
  if (!master_ || bytes.empty()) return 0;
  const ssize_t n = ::write(master_.get(), bytes.data(), bytes.size());
  return n > 0 ? static_cast<std::size_t>(n) : 0;
}

}  // namespace lasercam::sim

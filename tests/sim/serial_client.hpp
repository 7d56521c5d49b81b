// A minimal serial client for the tests: opens a pty slave like a real client opens a tty,
// sets raw mode and a baud rate, writes, and reads with a deadline.
#pragma once

#include <fcntl.h>
#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace simtest {

inline speed_t to_speed(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 500000: return B500000;
    default: return B9600;
  }
}

inline double mono() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

class SerialClient {
 public:
  explicit SerialClient(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
    if (fd_ >= 0) set_baud(9600);
  }
  ~SerialClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  SerialClient(const SerialClient&) = delete;
  SerialClient& operator=(const SerialClient&) = delete;
  [[nodiscard]] bool ok() const { return fd_ >= 0; }

  void set_baud(int baud) {
    termios t{};
    ::tcgetattr(fd_, &t);
    ::cfmakeraw(&t);
    ::cfsetispeed(&t, to_speed(baud));
    ::cfsetospeed(&t, to_speed(baud));
    ::tcsetattr(fd_, TCSANOW, &t);
  }
  void flush_input() { ::tcflush(fd_, TCIFLUSH); }
  void write(std::span<const std::uint8_t> b) { (void)!::write(fd_, b.data(), b.size()); }
  // Reads what arrives within `seconds` (stops early when `enough` returns true).
  template <typename Enough>
  void read_for(double seconds, std::vector<std::uint8_t>& out, Enough&& enough) {
    const double end = mono() + seconds;
    while (mono() < end) {
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, 2);
      std::uint8_t buf[4096];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n > 0) {
        out.insert(out.end(), buf, buf + n);
        if (enough(out)) return;
      }
    }
  }
  // Reads for `seconds`, calling on_chunk(time, bytes) for each read.
  template <typename OnChunk>
  void stream(double seconds, OnChunk&& on_chunk) {
    const double end = mono() + seconds;
    while (mono() < end) {
      pollfd p{fd_, POLLIN, 0};
      ::poll(&p, 1, 2);
      std::uint8_t buf[4096];
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n > 0) on_chunk(mono(), std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
    }
  }

 private:
  int fd_ = -1;
};

}  // namespace simtest

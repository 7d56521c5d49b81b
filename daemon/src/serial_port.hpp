// A serial port over POSIX termios: raw 8N1, no flow control, O_CLOEXEC, non-blocking, at the
// standard rates 9600, 19200, 38400 and 500000. Move-only (owns its fd). Read with poll on fd().
// Works on pseudo-terminals too (the simulator), where every rate is accepted unpaced.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "lasercam/result.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercamd {

class SerialPort {
 public:
  SerialPort() = default;
  static lasercam::Result<SerialPort> open(const std::string& path, int baud);

  [[nodiscard]] int fd() const { return fd_.get(); }
  [[nodiscard]] bool is_open() const { return fd_.valid(); }
  [[nodiscard]] int baud() const { return baud_; }
  [[nodiscard]] const std::string& path() const { return path_; }

  // Changes the line rate (drains output first).
  lasercam::Result<void> set_baud(int baud);
  // Reads what is available into buf: the byte count, or an error on a read error (the caller
  // closes and reopens). 0 is nothing ready, or the end of the device: a tty in raw mode with
  // VMIN = 0 reads 0 rather than EAGAIN when empty, as a pty whose other side is gone and a tty
  // that hung up do, so only a caller that poll() told the port is readable can tell them
  // apart (SerialDevice::read_port).
  lasercam::Result<std::size_t> read(std::span<std::uint8_t> buf);
  // Writes everything (waits up to timeout_ms for the line when the kernel buffer is full).
  lasercam::Result<void> write(std::span<const std::uint8_t> bytes, int timeout_ms = 200);
  // Drops unread input and unsent output.
  void flush();
  void close() { fd_.reset(); }

  // True for the rates this port supports.
  static bool supported_baud(int baud);

 private:
  lasercam::UniqueFd fd_;
  int baud_ = 0;
  std::string path_;
};

}  // namespace lasercamd

// A pseudo-terminal standing in for a serial device: the master is the device's side, the
// slave is linked (symlink) at the path clients open. Raw mode; the simulator keeps a slave
// fd open so the master never sees a hang-up between clients.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "lasercam/result.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercam::sim {

class PtyPort {
 public:
  PtyPort() = default;
  PtyPort(const PtyPort&) = delete;
  PtyPort& operator=(const PtyPort&) = delete;
  ~PtyPort() { close(); }

  // Opens a pty and links its slave at `link` (an existing symlink there is replaced; any
  // other file is an error).
  Result<void> open(const std::string& link);
  // Closes both sides and removes the link.
  void close();
  [[nodiscard]] bool is_open() const { return master_.valid(); }
  [[nodiscard]] int fd() const { return master_.get(); }
  [[nodiscard]] const std::string& slave_name() const { return slave_name_; }
  // The baud rate the client set on its side (0 when it is not a standard rate).
  [[nodiscard]] int host_baud() const;
  // Non-blocking read; returns bytes read (0 when none).
  std::size_t read(std::span<std::uint8_t> buf);
  // Non-blocking write; returns bytes written (what does not fit is lost, as on a UART whose
  // host does not read).
  std::size_t write(std::span<const std::uint8_t> bytes);

 private:
  UniqueFd master_;
  UniqueFd slave_;
  std::string link_;
  std::string slave_name_;
};

}  // namespace lasercam::sim

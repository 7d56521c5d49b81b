// A serial device of the table: a port (serial_port.hpp) that comes and goes, and the protocol
// spoken on it (the SICK's or the PowerCube's driver behind SerialProtocol). The device owns
// the port, the reopen back-off and the read holds; the protocol owns everything the bytes
// mean. One class for both devices: what differs is only the protocol.
//
// Read holds: a frame that is still arriving (a pty, a UART's FIFO or a USB adapter delivers a
// few bytes at a time) is not read piece by piece. The protocol says when the frame can first
// be complete (its missing bytes' transmission time at the port's baud; between SICK
// telegrams, the next one's end on the mirror's grid) and whether its arrival is a
// measurement (FrameDue): then the port is left unpolled until shortly before that (a margin
// for the kernel's timer slack and our own latency), so that its end is still seen on time;
// otherwise until a little after it, and the frame is read whole in one wake-up.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "device.hpp"
#include "link.hpp"
#include "serial_port.hpp"

namespace lasercamd {

// The wire time of `bytes` at `baud` (10 bits a byte: start, 8 data, stop).
[[nodiscard]] inline std::int64_t wire_us(std::size_t bytes, int baud) {
  return baud > 0 ? static_cast<std::int64_t>(bytes) * 10'000'000 / baud : 0;
}

// When the frame being received (or the next one) can first be complete, and how to read it:
// exact: its last bytes as they come (a hold until shortly before end_us, then every piece),
//        when its arrival time is a measurement;
// else:  whole, once it surely is (a hold until a little after end_us): one wake-up.
struct FrameDue {
  std::int64_t end_us = 0;  // 0: unknown (read every piece)
  bool exact = true;
};

// One protocol's driver as a SerialDevice drives it.
class SerialProtocol {
 public:
  virtual ~SerialProtocol() = default;
  virtual void start(std::int64_t now_us, int port_baud) = 0;  // the port was (re)opened
  virtual void stop() = 0;                                     // the port is gone
  virtual void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us) = 0;
  virtual void tick(std::int64_t now_us) = 0;
  [[nodiscard]] virtual std::int64_t next_due_us() const = 0;  // kNever: only bytes move it on
  // From when tick() is welcome at a wake-up the daemon has anyway (Device::welcome_us).
  [[nodiscard]] virtual std::int64_t next_welcome_us() const { return next_due_us(); }
  // The frame in progress or expected next, `now_us` the time of the last read.
  [[nodiscard]] virtual FrameDue next_frame(std::int64_t now_us, int port_baud) const = 0;
  virtual void shutdown() = 0;  // stop a stream, halt a move
  [[nodiscard]] virtual std::string_view role() const = 0;
  [[nodiscard]] virtual DeviceState state() const = 0;
  // The driver's own last error ("" while none): logged and reported once each time it changes.
  [[nodiscard]] virtual const std::string& last_error() const = 0;
  virtual void fill_status(lasercam::status_t& status, bool port_open, std::int64_t reconnects) const = 0;
};

class SerialDevice final : public Device, public Link {
 public:
  // An empty path: the device is configured off and never opens.
  SerialDevice(std::string name, std::string path, int baud, Backoff backoff);
  // The protocol is built with this device as its Link.
  void set_protocol(std::unique_ptr<SerialProtocol> protocol) { protocol_ = std::move(protocol); }

  void on_readable(std::int64_t now_us) override;
  [[nodiscard]] std::string_view role() const override { return protocol_->role(); }
  [[nodiscard]] DeviceState state() const override { return protocol_->state(); }
  void fill_status(lasercam::status_t& status) override;
  void shutdown() override;

  // Link
  void write(std::span<const std::uint8_t> bytes) override;
  void set_baud(int baud) override;

  // Until when the port is left unpolled (0: not held); tests and logs.
  [[nodiscard]] std::int64_t hold_until_us() const { return hold_until_us_; }

 protected:
  lasercam::Result<void> open_device(std::int64_t now_us) override;
  void opened(std::int64_t now_us) override;
  void close_device() override;
  [[nodiscard]] bool can_open() const override { return !path_.empty(); }
  [[nodiscard]] std::string describe() const override { return path_; }
  [[nodiscard]] int fd_to_poll(std::int64_t now_us) const override {
    return hold_until_us_ > now_us ? -1 : port_.fd();
  }
  [[nodiscard]] std::int64_t due_us() const override;
  [[nodiscard]] std::int64_t welcome_us() const override;
  void tick(std::int64_t now_us) override;

 private:
  // A failed write or baud change inside the protocol's call: the port is lost.
  void check_failed(std::int64_t now_us);
  void update_hold(std::int64_t now_us);
  // Reads what the port has and hands it to the protocol; `polled`: poll() said it is readable.
  void read_port(std::int64_t now_us, bool polled);

  std::string path_;
  int baud_;
  SerialPort port_;
  std::unique_ptr<SerialProtocol> protocol_;
  bool failed_ = false;
  std::string failure_;
  std::string last_driver_error_;
  std::int64_t hold_until_us_ = 0;
  std::array<std::uint8_t, 4096> buf_{};
};

}  // namespace lasercamd

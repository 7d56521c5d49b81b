#include "serial_device.hpp"

#include <algorithm>

#include "lasercam/clock.hpp"

namespace lasercamd {
namespace {

// The kernel's timer slack (50 us for a normal thread) and our own latency.
constexpr std::int64_t kHoldMarginUs = 500;

// Until when to leave a port unread whose next frame is `due`: 0 (read every piece) when that
// is too soon to be worth a wake-up saved.
std::int64_t hold_until(const FrameDue& due, std::int64_t now_us, int baud) {
  if (due.end_us <= 0) return 0;
  if (due.exact) return due.end_us - now_us > 2 * kHoldMarginUs ? due.end_us - kHoldMarginUs : 0;
  // Whole: after its end, two byte times and the margin later (bytes a writer paces late).
  const std::int64_t t = due.end_us + 2 * wire_us(1, baud) + kHoldMarginUs;
  return t > now_us ? t : 0;
}

}  // namespace

SerialDevice::SerialDevice(std::string name, std::string path, int baud, Backoff backoff)
    : Device(std::move(name), backoff), path_(std::move(path)), baud_(baud) {}

lasercam::Result<void> SerialDevice::open_device(std::int64_t /*now_us*/) {
  auto p = SerialPort::open(path_, baud_);
  if (!p) return lasercam::fail(p.error().message);
  port_ = std::move(*p);
  failed_ = false;
  hold_until_us_ = 0;
  return {};
}

void SerialDevice::opened(std::int64_t now_us) {
  protocol_->start(now_us, baud_);
  check_failed(now_us);
}

void SerialDevice::close_device() {
  port_.close();
  hold_until_us_ = 0;
  protocol_->stop();
}

void SerialDevice::check_failed(std::int64_t now_us) {
  if (failed_ && is_open()) lost(failure_, now_us);
}

void SerialDevice::update_hold(std::int64_t now_us) {
  hold_until_us_ = 0;
  if (!is_open() || port_.baud() <= 0) return;
  hold_until_us_ = hold_until(protocol_->next_frame(now_us, port_.baud()), now_us, port_.baud());
}

void SerialDevice::on_readable(std::int64_t now_us) { read_port(now_us, true); }

void SerialDevice::read_port(std::int64_t now_us, bool polled) {
  for (int guard = 0; guard < 64 && is_open(); ++guard) {
    auto n = port_.read(buf_);
    if (!n) {
      lost(n.error().message, now_us);
      return;
    }
    if (*n == 0) {
      // Readable by poll() yet nothing to read: a pty whose other side is gone, a tty that hung
      // up. Unpolled (a held frame's end), nothing yet: the port is polled for it.
      if (guard == 0 && polled) {
        lost(port_.path() + ": end of file (device gone)", now_us);
        return;
      }
      if (guard == 0) return;
      break;
    }
    now_us = lasercam::monotonic_us();  // as close to the read as possible
    protocol_->on_bytes({buf_.data(), *n}, now_us);
    check_failed(now_us);
    if (*n < buf_.size()) break;
  }
  update_hold(lasercam::monotonic_us());
}

std::int64_t SerialDevice::due_us() const {
  const std::int64_t due = protocol_->next_due_us();
  return hold_until_us_ > 0 ? std::min(due, hold_until_us_) : due;
}

std::int64_t SerialDevice::welcome_us() const {
  const std::int64_t w = protocol_->next_welcome_us();
  return hold_until_us_ > 0 ? std::min(w, hold_until_us_) : w;
}

void SerialDevice::tick(std::int64_t now_us) {
  if (hold_until_us_ > 0 && now_us >= hold_until_us_) {
    // The frame held for is due: read it now rather than poll the port once more to find it.
    hold_until_us_ = 0;
    read_port(now_us, false);
    if (!is_open()) return;
    now_us = lasercam::monotonic_us();
  }
  if (now_us >= protocol_->next_welcome_us()) {
    protocol_->tick(now_us);
    check_failed(now_us);
    // A request just sent (a position poll): its reply cannot be complete before its bytes.
    if (hold_until_us_ == 0) update_hold(now_us);
  }
}

void SerialDevice::fill_status(lasercam::status_t& status) {
  protocol_->fill_status(status, port_.is_open(), reconnects());
  if (const std::string& e = protocol_->last_error(); !e.empty() && e != last_driver_error_) {
    last_driver_error_ = e;
    const std::string message = std::string(role()) + ": " + e;
    log::warning(message);
    report_error(message);
  }
}

void SerialDevice::shutdown() {
  if (is_open()) protocol_->shutdown();
}

void SerialDevice::write(std::span<const std::uint8_t> bytes) {
  if (!port_.is_open() || failed_) return;
  if (auto r = port_.write(bytes); !r) {
    failed_ = true;
    failure_ = r.error().message;
  }
}

void SerialDevice::set_baud(int baud) {
  if (!port_.is_open() || failed_) return;
  if (baud == port_.baud()) return;
  if (auto r = port_.set_baud(baud); !r) {
    failed_ = true;
    failure_ = r.error().message;
  }
}

}  // namespace lasercamd

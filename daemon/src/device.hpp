// One entry of lasercamd's device table (as gpsd's `struct gps_type_t`): whatever the device,
// the poll loop only asks it for an fd to wait on and the time it next has something to do,
// and calls it back when that fd is readable or that time has come. Opening, the reopen
// back-off and the bookkeeping of a lost device are done here, once, for every device:
//   closed: next_deadline_us() is the next open attempt; a failed attempt doubles the wait
//           (reopen_min_s ... reopen_max_s), a success resets it;
//   open:   poll_fd() and next_deadline_us() are the device's own (kNever: only its fd can
//           move it on); lost() closes it and schedules a reopen after the shortest wait.
// Times are CLOCK_MONOTONIC microseconds. No exception leaves a device.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "lasercam/result.hpp"
#include "lasercam/status_t.hpp"
#include "log.hpp"

namespace lasercamd {

inline constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();

// Reopen attempts: min, doubling to max after each failure, min again after a success.
class Backoff {
 public:
  Backoff(std::int64_t min_us, std::int64_t max_us) : min_us_(min_us), max_us_(std::max(min_us, max_us)), next_us_(min_us) {}
  // The wait before the next attempt after a failure (and doubles the one after).
  std::int64_t failed() {
    const std::int64_t w = next_us_;
    next_us_ = std::min(next_us_ * 2, max_us_);
    return w;
  }
  void succeeded() { next_us_ = min_us_; }
  [[nodiscard]] std::int64_t min_us() const { return min_us_; }

 private:
  std::int64_t min_us_, max_us_, next_us_;
};

// What the status summary shows of a device: `code` changes whenever `name` does, so that the
// loop can compare states every turn without building strings.
struct DeviceState {
  std::uint32_t code = 0;
  std::string_view name;
};

class Device {
 public:
  Device(std::string name, Backoff backoff) : name_(std::move(name)), backoff_(backoff) {}
  virtual ~Device() = default;
  Device(const Device&) = delete;
  Device& operator=(const Device&) = delete;

  [[nodiscard]] const std::string& name() const { return name_; }
  [[nodiscard]] bool is_open() const { return open_; }
  [[nodiscard]] std::int64_t reconnects() const { return reconnects_; }

  // The loop's side.
  [[nodiscard]] int poll_fd(std::int64_t now_us) const { return open_ ? fd_to_poll(now_us) : -1; }
  [[nodiscard]] std::int64_t next_deadline_us() const {
    if (open_) return due_us();
    return can_open() ? next_open_us_ : kNever;
  }
  // From when on_tick() has something it may do at a wake-up the loop has anyway (never after
  // next_deadline_us()): work with a window, such as a tilt poll, rides on other wake-ups.
  [[nodiscard]] std::int64_t next_welcome_us() const {
    if (open_) return std::min(welcome_us(), due_us());
    return next_deadline_us();
  }
  void on_tick(std::int64_t now_us) {
    if (open_) {
      tick(now_us);
    } else if (can_open() && now_us >= next_open_us_) {
      try_open(now_us);
    }
  }
  virtual void on_readable(std::int64_t now_us) = 0;
  // Read error, EOF, hangup, a failed write: close, reopen after the shortest wait.
  void lost(const std::string& why, std::int64_t now_us) {
    if (!open_) return;
    log::warning(name_, ": ", why, "; closing, reopening");
    close_device();
    open_ = false;
    ++reconnects_;
    report_error(why);
    next_open_us_ = now_us + backoff_.min_us();
  }

  // The status message's side.
  [[nodiscard]] virtual std::string_view role() const = 0;  // "sick", "tilt", "camera"
  [[nodiscard]] virtual DeviceState state() const = 0;
  virtual void fill_status(lasercam::status_t& status) = 0;
  // Stop: leave the device quiet (stop a stream, halt a move) while the port is still open.
  virtual void shutdown() {}
  // The daemon's "last error" (the status message's last_error): lost devices and their
  // drivers' errors are written there as they happen.
  void set_error_sink(std::string* sink) { error_sink_ = sink; }

 protected:
  // Opens the device (an error names it and the failing step); opened() then starts its driver.
  virtual lasercam::Result<void> open_device(std::int64_t now_us) = 0;
  virtual void opened(std::int64_t /*now_us*/) {}
  virtual void close_device() = 0;
  // False for a device that is configured off (it never opens).
  [[nodiscard]] virtual bool can_open() const { return true; }
  [[nodiscard]] virtual std::string describe() const = 0;
  // While open: the fd to wait on for POLLIN (-1: none until due_us()), and when tick() next
  // has something to do.
  [[nodiscard]] virtual int fd_to_poll(std::int64_t now_us) const = 0;
  [[nodiscard]] virtual std::int64_t due_us() const = 0;
  [[nodiscard]] virtual std::int64_t welcome_us() const { return due_us(); }
  virtual void tick(std::int64_t now_us) = 0;
  void report_error(const std::string& why) {
    if (error_sink_) *error_sink_ = why;
  }

 private:
  void try_open(std::int64_t now_us) {
    if (auto r = open_device(now_us); !r) {
      if (r.error().message != last_open_error_) {
        log::warning(name_, ": ", r.error().message, " (retrying)");
        last_open_error_ = r.error().message;
      }
      next_open_us_ = now_us + backoff_.failed();
      return;
    }
    open_ = true;
    backoff_.succeeded();
    last_open_error_.clear();
    log::info(name_, ": opened ", describe());
    opened(now_us);
  }

  std::string name_;
  Backoff backoff_;
  bool open_ = false;
  std::int64_t next_open_us_ = 0;
  std::int64_t reconnects_ = 0;
  std::string last_open_error_;
  std::string* error_sink_ = nullptr;
};

}  // namespace lasercamd

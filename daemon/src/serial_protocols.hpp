// The two protocols of lasercamd's serial devices: the SICK LMS 2xx (sick_driver.hpp) and the
// PowerCube tilt unit (powercube_driver.hpp), each adapting its driver to SerialProtocol and
// handing what it decodes to the sweep controller, stamped with the time its bytes were read.
#pragma once

#include "powercube_driver.hpp"
#include "serial_device.hpp"
#include "sick_driver.hpp"
#include "sweep_controller.hpp"

namespace lasercamd {

// What both adapters share: the driver, fed the bytes and the time, and the time of the call
// in progress (the listeners' callbacks carry none).
template <typename Driver>
class DriverProtocol : public SerialProtocol {
 public:
  void stop() override { driver_.stop(); }
  void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us) override {
    now_us_ = now_us;
    driver_.on_bytes(bytes, now_us);
  }
  void tick(std::int64_t now_us) override {
    now_us_ = now_us;
    driver_.tick(now_us);
  }
  [[nodiscard]] std::int64_t next_due_us() const override { return driver_.next_due_us(); }
  [[nodiscard]] const std::string& last_error() const override { return driver_.last_error(); }
  [[nodiscard]] const Driver& driver() const { return driver_; }

 protected:
  template <typename Config, typename Listener>
  DriverProtocol(const Config& config, Link& link, Listener& listener, SweepController& sweeps)
      : driver_(config, link, listener), sweeps_(sweeps) {}

  Driver driver_;
  SweepController& sweeps_;
  std::int64_t now_us_ = 0;
};

class SickProtocol final : public DriverProtocol<SickDriver>, private SickListener {
 public:
  SickProtocol(const SickDriverConfig& config, Link& link, SweepController& sweeps)
      : DriverProtocol(config, link, static_cast<SickListener&>(*this), sweeps) {}

  void start(std::int64_t now_us, int port_baud) override { driver_.start(now_us, port_baud); }
  // A telegram being received: its end is a measurement (the scan's time). Between telegrams:
  // the next one's end on the grid, seen exactly or read whole (SickDriver::next_telegram_exact).
  [[nodiscard]] FrameDue next_frame(std::int64_t now_us, int port_baud) const override {
    if (const std::size_t missing = driver_.bytes_missing(); missing > 0) {
      return {now_us + wire_us(missing, port_baud), true};
    }
    return {driver_.next_telegram_end_us(), driver_.next_telegram_exact()};
  }
  void shutdown() override { driver_.send_stop_stream(); }
  [[nodiscard]] std::string_view role() const override { return "sick"; }
  [[nodiscard]] DeviceState state() const override {
    return {static_cast<std::uint32_t>(driver_.state()), SickDriver::state_name(driver_.state())};
  }
  void fill_status(lasercam::status_t& s, bool port_open, std::int64_t reconnects) const override;

 private:
  void on_scan(const lasercam::sick::Scan& scan, const ScanTiming& timing) override {
    sweeps_.on_scan(scan, timing, now_us_);
  }
};

// Also the sweep controller's TiltCommand: it moves the arm through this driver.
class PowerCubeProtocol final : public DriverProtocol<PowerCubeDriver>, public TiltCommand,
                                private TiltListener {
 public:
  PowerCubeProtocol(const PowerCubeDriverConfig& config, Link& link, SweepController& sweeps)
      : DriverProtocol(config, link, static_cast<TiltListener&>(*this), sweeps) {}

  void start(std::int64_t now_us, int /*port_baud*/) override { driver_.start(now_us); }
  [[nodiscard]] std::int64_t next_welcome_us() const override { return driver_.next_welcome_us(); }
  // A position poll's reply is read whole: its reading is stamped at the midpoint of request
  // and reply, so a reply read up to a few byte times late moves the stamp by half that
  // (0.3-0.5 ms at 38400 baud), well inside where in the round trip the module samples; the
  // move's model (SweepController::fit_move) uses the request time, which it leaves alone.
  // Every reply's arrival is seen: reading it at a later wake-up, stamped with a typical round
  // trip, was tried and put readings 1-5 ms off whenever the module answered late.
  [[nodiscard]] FrameDue next_frame(std::int64_t now_us, int port_baud) const override {
    const std::size_t missing = driver_.poll_reply_bytes_missing();
    if (missing == 0) return {0, false};
    if (driver_.poll_bytes_to_reply() > missing) {  // nothing of the reply yet
      return {driver_.request_sent_us() + wire_us(driver_.poll_bytes_to_reply(), port_baud), false};
    }
    return {now_us + wire_us(missing, port_baud), false};
  }
  void shutdown() override { driver_.send_halt(); }
  [[nodiscard]] std::string_view role() const override { return "tilt"; }
  [[nodiscard]] DeviceState state() const override {
    // The name also says "recovering" (PowerCubeDriver::state_name).
    return {(static_cast<std::uint32_t>(driver_.state()) << 1) | (driver_.recovering() ? 1u : 0u),
            driver_.state_name()};
  }
  void fill_status(lasercam::status_t& s, bool port_open, std::int64_t reconnects) const override;

  // TiltCommand
  [[nodiscard]] bool tilt_ready() const override { return driver_.ready(); }
  void tilt_move_to(float target_rad) override { driver_.move_to(target_rad); }

 private:
  void on_tilt(const TiltReading& r) override { sweeps_.on_tilt(r, now_us_); }
  void on_tilt_fault() override { sweeps_.on_tilt_fault(now_us_); }
};

}  // namespace lasercamd

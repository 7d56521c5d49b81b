// lasercamd's poll loop over a table of devices (device.hpp), as gpsd's: one thread, one
// ppoll over the devices' fds and a signalfd, whose timeout is the earliest deadline anyone
// has (a device's reply timeout, poll or reopen attempt, a scan's wait for its tilt, a dwell's
// end, the status message, the watchdog when systemd asked for one), and none when nothing is
// scheduled: an idle daemon sleeps. After every wake-up the sweep controller runs, then the
// devices and the status whose deadline has come. Nothing blocks; no exception leaves it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <poll.h>

#include "daemon_config.hpp"
#include "device.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/rig_message.hpp"
#include "lasercam/status_t.hpp"
#include "publisher.hpp"
#include "rate_meter.hpp"
#include "sweep_controller.hpp"

namespace lasercamd {

struct RunOptions {
  bool handle_signals = true;  // SIGINT/SIGTERM stop the loop (signalfd)
  // Tests only (docs/daemon.md "Test hook"): > 0 adds SIGUSR1 to the signalfd, and each
  // SIGUSR1 then blocks the main loop for this long, as a hung loop would (the watchdog is
  // then missed). 0: SIGUSR1 is not handled.
  std::int64_t stall_on_sigusr1_us = 0;
  // Tests: > 0 returns once CLOCK_MONOTONIC passes this time (microseconds).
  std::int64_t run_until_us = 0;
};

class Daemon final : private SweepSink, private TiltCommand {
 public:
  // The loop, the sweep controller and the status, without devices.
  Daemon(const DaemonConfig& config, Publisher& publisher);
  // The SICK, the PowerCube and the camera of the configuration (each "absent" until its
  // device appears, or never opened when configured off).
  void add_configured_devices();
  // One more device in the table (tests add fakes). Its errors become the status's last_error.
  Device& add(std::unique_ptr<Device> device);

  // Runs until a stop signal (or options.run_until_us); returns the exit status.
  int run(const RunOptions& options);

  // Times ppoll returned (each a wake-up, or a turn without sleep when something was due).
  [[nodiscard]] std::int64_t wakeups() const { return wakeups_; }
  [[nodiscard]] const lasercam::status_t& status() const { return status_; }
  [[nodiscard]] std::string summary() const;

 private:
  // SweepSink
  void publish_scan(const lasercam::laser_scan_t& m) override;
  void publish_tilt(const lasercam::tilt_state_t& m) override;
  void publish_sweep(const lasercam::sweep_t& m) override;
  // TiltCommand: the PowerCube's, once it is in the table.
  [[nodiscard]] bool tilt_ready() const override { return tilt_ && tilt_->tilt_ready(); }
  void tilt_move_to(float target_rad) override {
    if (tilt_) tilt_->tilt_move_to(target_rad);
  }

  // Everything whose deadline has come, and the sweep controller.
  void run_due(std::int64_t now_us);
  [[nodiscard]] std::int64_t next_deadline_us() const;
  // True when a device's state changed since the last call (the summary is then logged).
  bool state_changed();
  void publish_status(std::int64_t now_us);
  void shutdown();

  const DaemonConfig& cfg_;
  Publisher& pub_;
  lasercam::DaemonClock clock_;
  SweepController sweeps_;
  TiltCommand* tilt_ = nullptr;
  std::vector<std::unique_ptr<Device>> devices_;
  std::vector<std::uint32_t> last_codes_;
  std::vector<pollfd> fds_;
  std::int64_t wakeups_ = 0;
  std::int64_t started_us_ = 0;
  std::int64_t next_status_us_ = 0;
  std::int64_t last_status_us_ = 0;
  RateMeter scan_rate_, tilt_rate_;  // by the messages' stamps (rate_meter.hpp)
  std::string last_error_;
  lasercam::status_t status_;
  lasercam::rig_t rig_;
};

// Builds the publisher and the configured daemon and runs it; returns the exit status.
int run_daemon(const DaemonConfig& config, const RunOptions& options = {});

}  // namespace lasercamd

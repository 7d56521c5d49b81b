// lasercamd's poll loop: the serial ports, the camera, a timerfd (5 ms tick) and a signalfd,
// one thread, nothing blocks. Devices are opened when they appear and reopened with backoff
// when they go; the drivers, the sweep controller and the publisher do the rest.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

#include "daemon_config.hpp"

namespace lasercamd {

struct RunOptions {
  bool handle_signals = true;            // SIGINT/SIGTERM stop the loop (signalfd)
  std::atomic<bool>* stop_flag = nullptr;  // tests: set to stop
  // Tests only (docs/daemon.md "Test hook"): > 0 adds SIGUSR1 to the signalfd, and each
  // SIGUSR1 then blocks the main loop for this long, as a hung loop would (the watchdog is
  // then missed). 0: SIGUSR1 is not handled.
  std::int64_t stall_on_sigusr1_us = 0;
};

// Runs until a stop signal; returns the exit status (0 on a clean stop).
int run_daemon(const DaemonConfig& config, const RunOptions& options = {});

}  // namespace lasercamd

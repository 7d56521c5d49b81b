// The sd_notify protocol, written here (no libsystemd): datagrams such as "READY=1" or
// "WATCHDOG=1" sent to the AF_UNIX socket named by $NOTIFY_SOCKET (a path, or "@name" for
// the abstract namespace). A no-op when the variable is unset (not run by systemd).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "lasercam/unique_fd.hpp"

namespace lasercamd {

class Notifier {
 public:
  // Reads NOTIFY_SOCKET and WATCHDOG_USEC (and WATCHDOG_PID, which must be ours) once.
  Notifier();
  [[nodiscard]] bool enabled() const { return fd_.valid(); }
  // Sends one datagram; false if it could not be sent (or notification is off).
  bool send(std::string_view state) const;
  // The interval at which WATCHDOG=1 must be sent (half the configured timeout), 0 if none.
  [[nodiscard]] std::int64_t watchdog_interval_us() const { return watchdog_us_ / 2; }

 private:
  lasercam::UniqueFd fd_;
  std::string path_;  // as in NOTIFY_SOCKET; abstract when it starts with '@'
  std::int64_t watchdog_us_ = 0;
};

}  // namespace lasercamd

// libFuzzer target: lasercamd's configuration (daemon_config.cpp through the common TOML
// reader, lasercam::config) on arbitrary text, as `lasercamd --check-config` reads a file.
// Invariants: an error names the source and says what is wrong (line >= 0); a configuration
// accepted is within the ranges daemon/lasercamd.example.toml documents, and the rig's values
// reach the drivers and the sweep controller.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "daemon_config.hpp"

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto cfg = lasercamd::parse_config(text, "fuzz.toml");
  if (!cfg) {
    const auto& e = cfg.error();
    check(e.file == "fuzz.toml" && e.line >= 0 && e.column >= 0 && !e.message.empty());
    check(!e.to_string().empty());
    return 0;
  }
  const lasercamd::DaemonConfig& c = *cfg;
  check(c.sick.baud == 9600 || c.sick.baud == 19200 || c.sick.baud == 38400 ||
        c.sick.baud == 500000);
  check(c.powercube_baud == 9600 || c.powercube_baud == 38400);
  check(c.powercube.module_id >= 1 && c.powercube.module_id <= 31);
  check(!c.sick.password.empty() && c.sick.password.size() <= 8);
  check(c.sick.reply_timeout_us > 0 && c.powercube.reply_timeout_us > 0);
  check(c.status_period_s > 0.05 && c.status_period_s <= 60);
  check(c.reopen_min_s > 0 && c.reopen_min_s <= c.reopen_max_s && c.reopen_max_s <= 60);
  check(c.sweep.dwell_us >= 0 && c.sweep.image_timeout_us >= c.sweep.dwell_us);
  check(c.sick.fov_deg == c.rig.fov_deg && c.sick.resolution_cdeg == c.rig.resolution_cdeg);
  check(c.rig.tilt_min_rad < c.rig.tilt_max_rad);
  check(c.sweep.camera_enabled == !c.camera.device.empty());
  check(c.sweep.request_tx_us > 0);
  return 0;
}

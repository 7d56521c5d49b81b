#include "daemon_config.hpp"

#include <cmath>

namespace lasercamd {
namespace {

// Seconds to microseconds for a value the caller has range-checked: a value that failed its
// check (the error is already recorded) must not reach the cast, where inf or nan would be
// undefined behaviour (found by fuzz_daemon_config).
std::int64_t to_us(double seconds) {
  return std::isfinite(seconds) && std::abs(seconds) < 1e6 ? static_cast<std::int64_t>(seconds * 1e6) : 0;
}

using lasercam::config::Table;

bool valid_baud(std::int64_t b) { return b == 9600 || b == 19200 || b == 38400 || b == 500000; }

DaemonConfig parse(Table& root) {
  DaemonConfig c;
  if (auto t = root.optional_table("lcm")) {
    c.lcm_url = t->string("url", c.lcm_url);
  }
  if (auto t = root.optional_table("daemon")) {
    c.log_level = t->string("log_level", c.log_level);
    t->check(c.log_level == "error" || c.log_level == "warning" || c.log_level == "notice" ||
                 c.log_level == "info" || c.log_level == "debug",
             "log_level", "must be error, warning, notice, info or debug");
    c.status_period_s = t->number("status_period_s", c.status_period_s);
    t->check(c.status_period_s > 0.05 && c.status_period_s <= 60, "status_period_s", "must be in (0.05, 60]");
    c.reopen_min_s = t->number("reopen_min_s", c.reopen_min_s);
    c.reopen_max_s = t->number("reopen_max_s", c.reopen_max_s);
    t->check(c.reopen_min_s > 0 && c.reopen_max_s >= c.reopen_min_s && c.reopen_max_s <= 60,
             "reopen_max_s", "need 0 < reopen_min_s <= reopen_max_s <= 60");
  }
  {
    Table t = root.table("sick");
    c.sick_device = t.string("device", c.sick_device);
    const auto baud = t.integer("baud", c.sick.baud);
    t.check(valid_baud(baud), "baud", "must be 9600, 19200, 38400 or 500000");
    c.sick.baud = static_cast<int>(baud);
    c.sick.latency_us = t.integer("latency_us", c.sick.latency_us);
    t.check(c.sick.latency_us >= 0 && c.sick.latency_us < 1'000'000, "latency_us", "must be in [0, 1e6)");
    c.sick.password = t.string("password", c.sick.password);
    t.check(!c.sick.password.empty() && c.sick.password.size() <= 8, "password", "must be 1 to 8 characters");
    c.sick.stall_periods = static_cast<int>(t.integer("stall_periods", c.sick.stall_periods));
    t.check(c.sick.stall_periods >= 2 && c.sick.stall_periods <= 1000, "stall_periods", "must be in [2, 1000]");
    c.sick.realtime_index = t.boolean("realtime_index", c.sick.realtime_index);
    c.sick.grid_timing = t.boolean("grid_timing", c.sick.grid_timing);
    const double rt = t.number("reply_timeout_s", c.sick.reply_timeout_us / 1e6);
    t.check(rt > 0.01 && rt <= 10, "reply_timeout_s", "must be in (0.01, 10]");
    c.sick.reply_timeout_us = to_us(rt);
  }
  {
    Table t = root.table("powercube");
    c.powercube_device = t.string("device", c.powercube_device);
    const auto baud = t.integer("baud", c.powercube_baud);
    t.check(baud == 9600 || baud == 38400, "baud", "must be 9600 or 38400");
    c.powercube_baud = static_cast<int>(baud);
    const auto id = t.integer("module_id", c.powercube.module_id);
    t.check(id >= 1 && id <= 31, "module_id", "must be 1..31");
    c.powercube.module_id = static_cast<std::uint8_t>(id);
    c.powercube.poll_hz = t.number("poll_hz", c.powercube.poll_hz);
    t.check(c.powercube.poll_hz >= 50 && c.powercube.poll_hz <= 200, "poll_hz", "must be in [50, 200]");
    const double v = t.number("ramp_velocity_deg_s", lasercam::rad_to_deg(c.powercube.ramp_velocity_rad_s));
    t.check(v > 0 && v <= 180, "ramp_velocity_deg_s", "must be in (0, 180]");
    c.powercube.ramp_velocity_rad_s = lasercam::deg_to_rad(v);
    const double a = t.number("ramp_acceleration_deg_s2", lasercam::rad_to_deg(c.powercube.ramp_acceleration_rad_s2));
    t.check(a > 0 && a <= 720, "ramp_acceleration_deg_s2", "must be in (0, 720]");
    c.powercube.ramp_acceleration_rad_s2 = lasercam::deg_to_rad(a);
    const double rt = t.number("reply_timeout_s", c.powercube.reply_timeout_us / 1e6);
    t.check(rt > 0.005 && rt <= 5, "reply_timeout_s", "must be in (0.005, 5]");
    c.powercube.reply_timeout_us = to_us(rt);
    const double ht = t.number("home_timeout_s", c.powercube.home_timeout_us / 1e6);
    t.check(ht >= 1 && ht <= 600, "home_timeout_s", "must be in [1, 600]");
    c.powercube.home_timeout_us = to_us(ht);
  }
  if (auto t = root.optional_table("camera")) {
    c.camera.device = t->string("device", c.camera.device);
    t->check(c.camera.device.empty() || c.camera.device.rfind("/dev/", 0) == 0 ||
                 (c.camera.device.rfind("unix:", 0) == 0 && c.camera.device.size() > 5),
             "device", "must be \"\" (none), /dev/videoN or unix:PATH");
    c.camera.width = static_cast<int>(t->integer("width", c.camera.width));
    c.camera.height = static_cast<int>(t->integer("height", c.camera.height));
    t->check(c.camera.width > 0 && c.camera.width <= 8192 && c.camera.width % 2 == 0, "width", "must be even, 2..8192");
    t->check(c.camera.height > 0 && c.camera.height <= 8192, "height", "must be 1..8192");
    c.camera.fps = static_cast<int>(t->integer("fps", c.camera.fps));
    t->check(c.camera.fps >= 1 && c.camera.fps <= 120, "fps", "must be 1..120");
    c.camera.buffers = static_cast<int>(t->integer("buffers", c.camera.buffers));
    t->check(c.camera.buffers >= 4 && c.camera.buffers <= 16, "buffers", "must be 4..16");
    c.camera.jpeg_quality = static_cast<int>(t->integer("jpeg_quality", c.camera.jpeg_quality));
    t->check(c.camera.jpeg_quality >= 1 && c.camera.jpeg_quality <= 100, "jpeg_quality", "must be 1..100");
  }
  if (auto t = root.optional_table("sweep")) {
    const double dwell = t->number("dwell_s", c.sweep.dwell_us / 1e6);
    t->check(dwell >= 0 && dwell <= 60, "dwell_s", "must be in [0, 60]");
    c.sweep.dwell_us = to_us(dwell);
    const double it = t->number("image_timeout_s", c.sweep.image_timeout_us / 1e6);
    t->check(it >= dwell && it <= 60, "image_timeout_s", "must be in [dwell_s, 60]");
    c.sweep.image_timeout_us = to_us(it);
    const double guard = t->number("image_guard_s", c.sweep.image_guard_us / 1e6);
    t->check(guard >= 0 && guard < it, "image_guard_s", "must be in [0, image_timeout_s)");
    c.sweep.image_guard_us = to_us(guard);
    const std::string start = t->string("start_at", "min");
    t->check(start == "min" || start == "max", "start_at", "must be \"min\" or \"max\"");
    c.sweep.start_at_min = start == "min";
    const double tol = t->number("arrive_tolerance_deg", lasercam::rad_to_deg(c.sweep.arrive_tolerance_rad));
    t->check(tol > 0 && tol <= 5, "arrive_tolerance_deg", "must be in (0, 5]");
    c.sweep.arrive_tolerance_rad = static_cast<float>(lasercam::deg_to_rad(tol));
  }
  if (auto t = root.optional_table("rig")) {
    c.rig = lasercam::parse_rig(*t);
  }
  // The rig sets the scanner's variant and mode and the nodding limits.
  c.sick.fov_deg = c.rig.fov_deg;
  c.sick.resolution_cdeg = c.rig.resolution_cdeg;
  c.sick.measuring_mode = static_cast<std::uint8_t>(c.rig.measuring_mode);
  c.sick.units_mm = c.rig.units_mm;
  c.sweep.tilt_min_rad = static_cast<float>(c.rig.tilt_min_rad);
  c.sweep.tilt_max_rad = static_cast<float>(c.rig.tilt_max_rad);
  c.sweep.measuring_mode = c.sick.measuring_mode;
  c.sweep.camera_enabled = !c.camera.device.empty();
  c.sweep.ramp_velocity_rad_s = c.powercube.ramp_velocity_rad_s;
  c.sweep.ramp_acceleration_rad_s2 = c.powercube.ramp_acceleration_rad_s2;
  // A get-extended request is 7 bytes (10 bits each) on the wire.
  c.sweep.request_tx_us = static_cast<std::int64_t>(std::llround(7 * 10 * 1e6 / c.powercube_baud));
  return c;
}

}  // namespace

lasercam::config::ConfigResult<DaemonConfig> load_config(const std::string& path) {
  return lasercam::config::load<DaemonConfig>(path, parse);
}

lasercam::config::ConfigResult<DaemonConfig> parse_config(std::string_view text,
                                                          const std::string& name) {
  return lasercam::config::load_string<DaemonConfig>(text, name, parse);
}

}  // namespace lasercamd

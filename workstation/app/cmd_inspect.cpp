// `lasercam inspect LOG [--json]`: what a log holds: channels with counts, rates and time
// spans; sequence and time gaps; sweeps with scan counts, tilt ranges and images; the
// daemon's last status; the rig; damage found on the way.
//
// Exit codes: 0 the log is intact (missing lasercam channels are reported, not failed);
// 4 the log is damaged (what could be read is summarised); 3 it cannot be read or holds no
// event; 2 a bad command line.
#include <cstdio>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/session.hpp"

namespace lasercam::app {
namespace {

struct Options {
  std::string log;
  bool json = false;
} opts;

void status_fields(ws::JsonWriter& j, const lasercam::status_t& s) {
  j.field("sick_state", s.sick_state).field("tilt_state", s.tilt_state).field("camera_state", s.camera_state);
  j.field("sick_baud", s.sick_baud).field("uptime_s", s.uptime_s);
  j.field("scans_published", s.scans_published).field("crc_errors", s.crc_errors);
  j.field("resyncs", s.resyncs).field("naks", s.naks).field("sick_reinits", s.sick_reinits);
  j.field("sick_reconnects", s.sick_reconnects).field("tilt_readings", s.tilt_readings);
  j.field("tilt_errors", s.tilt_errors).field("tilt_recoveries", s.tilt_recoveries);
  j.field("tilt_reconnects", s.tilt_reconnects).field("tilt_timeouts", s.tilt_timeouts);
  j.field("frames_captured", s.frames_captured).field("frames_published", s.frames_published);
  j.field("frame_drops", s.frame_drops).field("camera_reconnects", s.camera_reconnects);
  j.field("sweeps", s.sweeps).field("eeprom_writes", s.eeprom_writes);
  j.field("scan_rate_hz", s.scan_rate_hz).field("tilt_rate_hz", s.tilt_rate_hz);
  j.field("telegram_latency_us", s.telegram_latency_us).field("last_error", s.last_error);
}

void print_json(const ws::Log& log, const ws::LogSummary& r) {
  ws::JsonWriter j(std::cout);
  j.begin_object();
  j.field("log", log.path).field("bytes", log.size_bytes).field("events", log.events);
  j.field("damaged", log.damaged());
  j.key("channels").begin_object();
  for (const auto& [name, s] : log.channels) {
    j.key(name).begin_object();
    j.field("count", s.count).field("bytes", s.bytes).field("undecodable", s.undecodable);
    j.field("rate_hz", ws::channel_rate_hz(s));
    j.field("first_s", r.seconds(s.first_timestamp)).field("last_s", r.seconds(s.last_timestamp));
    j.end_object();
  }
  j.end_object();
  j.key("missing_channels").begin_array();
  for (const auto& m : r.missing_channels) j.value(m);
  j.end_array();
  j.key("sequence_gaps").begin_object();
  for (const auto& [name, g] : r.sequence) {
    j.key(name).begin_object();
    j.field("gaps", g.gaps).field("missing", g.missing).field("resets", g.resets);
    j.key("first_missing").begin_array();
    for (const auto& [a, b] : g.first) {
      j.begin_array().value(a).value(b).end_array();
    }
    j.end_array();
    j.end_object();
  }
  j.end_object();
  j.key("time_gaps").begin_object();
  for (const auto& [name, g] : r.time) {
    j.key(name).begin_object();
    j.field("median_interval_s", g.median_s).field("gaps_over_3x_median", g.count);
    j.field("longest_s", g.longest_s).field("longest_at_s", g.longest_at ? r.seconds(g.longest_at) : 0.0);
    j.end_object();
  }
  j.end_object();
  j.field("scans_outside_sweeps", r.scans_outside_sweeps);
  j.key("sweeps").begin_array();
  for (const auto& w : r.sweeps) {
    j.begin_object();
    j.field("id", w.id).field("scans", w.scans);
    if (w.scans) j.field("tilt_min_rad", w.tilt_lo).field("tilt_max_rad", w.tilt_hi);
    j.field("image", w.image).field("closed", w.closed.has_value());
    if (w.closed) {
      j.field("start_s", r.seconds(w.closed->start_utime)).field("end_s", r.seconds(w.closed->end_utime));
      j.field("start_tilt_rad", w.closed->start_tilt_rad).field("end_tilt_rad", w.closed->end_tilt_rad);
      j.field("nscans_reported", w.closed->nscans);
    } else if (w.scans) {
      j.field("start_s", r.seconds(w.first_scan_utime)).field("end_s", r.seconds(w.last_scan_utime));
    }
    j.end_object();
  }
  j.end_array();
  if (!log.statuses.empty()) {
    j.key("status").begin_object();
    j.field("at_s", r.seconds(log.statuses.back().utime));
    status_fields(j, log.statuses.back());
    j.end_object();
  } else {
    j.key("status").null();
  }
  if (!log.rigs.empty()) {
    const auto& g = log.rigs.back();
    j.key("rig").begin_object();
    j.field("laser_model", g.laser_model).field("fov_deg", g.fov_deg).field("resolution_cdeg", g.resolution_cdeg);
    j.key("T_arm_laser").begin_array();
    for (double v : g.T_arm_laser) j.value(v);
    j.end_array();
    j.key("tilt_axis").begin_array().value(g.tilt_axis[0]).value(g.tilt_axis[1]).value(g.tilt_axis[2]).end_array();
    j.field("tilt_min_rad", g.tilt_min_rad).field("tilt_max_rad", g.tilt_max_rad);
    j.end_object();
  } else {
    j.key("rig").null();
  }
  j.key("problems").begin_array();
  for (const auto& p : log.problems) {
    j.begin_object();
    j.field("kind", p.kind_name()).field("offset", p.offset).field("bytes", p.bytes);
    j.field("events_lost", p.events_lost).field("channel", p.channel).field("message", p.message);
    j.end_object();
  }
  j.end_array();
  j.end_object();
}

void print_text(const ws::Log& log, const ws::LogSummary& r) {
  std::printf("%s: %llu bytes, %llu events%s\n", log.path.c_str(),
              static_cast<unsigned long long>(log.size_bytes), static_cast<unsigned long long>(log.events),
              log.damaged() ? " (DAMAGED)" : "");
  std::printf("\nchannels:\n");
  for (const auto& [name, s] : log.channels) {
    std::printf("  %-18s %8llu msgs %9.2f Hz  %8.2f .. %8.2f s  %10llu bytes", name.c_str(),
                static_cast<unsigned long long>(s.count), ws::channel_rate_hz(s), r.seconds(s.first_timestamp),
                r.seconds(s.last_timestamp), static_cast<unsigned long long>(s.bytes));
    if (s.undecodable) std::printf("  %llu undecodable", static_cast<unsigned long long>(s.undecodable));
    std::printf("\n");
  }
  for (const auto& m : r.missing_channels) std::printf("  %-18s MISSING\n", m.c_str());
  std::printf("\nsequence gaps:\n");
  for (const auto& [name, g] : r.sequence) {
    std::printf("  %-18s ", name.c_str());
    if (g.gaps == 0 && g.resets == 0) {
      std::printf("none\n");
      continue;
    }
    std::printf("%llu gaps, %llu missing", static_cast<unsigned long long>(g.gaps),
                static_cast<unsigned long long>(g.missing));
    for (const auto& [a, b] : g.first) std::printf(" [%lld..%lld]", static_cast<long long>(a), static_cast<long long>(b));
    if (g.resets) std::printf(", %llu resets", static_cast<unsigned long long>(g.resets));
    std::printf("\n");
  }
  std::printf("\ntime gaps (intervals over 3x the median):\n");
  for (const auto& [name, g] : r.time) {
    std::printf("  %-18s median %.2f ms, %llu gaps, longest %.2f ms at %.2f s\n", name.c_str(), 1e3 * g.median_s,
                static_cast<unsigned long long>(g.count), 1e3 * g.longest_s, g.longest_at ? r.seconds(g.longest_at) : 0.0);
  }
  std::printf("\nsweeps (%zu; %llu scans outside sweeps):\n", r.sweeps.size(),
              static_cast<unsigned long long>(r.scans_outside_sweeps));
  std::printf("  %4s %6s %20s %9s %9s %6s %7s\n", "id", "scans", "tilt (rad)", "start s", "end s", "image", "closed");
  for (const auto& w : r.sweeps) {
    char tilt[48] = "-";
    if (w.scans) std::snprintf(tilt, sizeof(tilt), "%.3f..%.3f", w.tilt_lo, w.tilt_hi);
    std::printf("  %4d %6llu %20s %9.2f %9.2f %6s %7s\n", w.id, static_cast<unsigned long long>(w.scans), tilt,
                r.seconds(w.start_utime()), r.seconds(w.end_utime()), w.image ? "yes" : "no",
                w.closed ? "yes" : "no");
  }
  std::printf("\ndaemon status:");
  if (log.statuses.empty()) {
    std::printf(" none in the log\n");
  } else {
    const auto& s = log.statuses.back();
    std::printf(" (last, at %.2f s, uptime %lld s)\n", r.seconds(s.utime), static_cast<long long>(s.uptime_s));
    std::printf("  sick %s (%d baud), tilt %s, camera %s\n", s.sick_state.c_str(), s.sick_baud,
                s.tilt_state.c_str(), s.camera_state.c_str());
    std::printf("  scans %lld, crc_errors %lld, resyncs %lld, naks %lld, reinits %lld, reconnects %lld\n",
                static_cast<long long>(s.scans_published), static_cast<long long>(s.crc_errors),
                static_cast<long long>(s.resyncs), static_cast<long long>(s.naks),
                static_cast<long long>(s.sick_reinits), static_cast<long long>(s.sick_reconnects));
    std::printf("  tilt readings %lld, errors %lld, recoveries %lld, reconnects %lld, timeouts %lld\n",
                static_cast<long long>(s.tilt_readings), static_cast<long long>(s.tilt_errors),
                static_cast<long long>(s.tilt_recoveries), static_cast<long long>(s.tilt_reconnects),
                static_cast<long long>(s.tilt_timeouts));
    std::printf("  frames captured %lld, published %lld, drops %lld, camera reconnects %lld\n",
                static_cast<long long>(s.frames_captured), static_cast<long long>(s.frames_published),
                static_cast<long long>(s.frame_drops), static_cast<long long>(s.camera_reconnects));
    std::printf("  sweeps %lld, eeprom writes %lld, scan rate %.2f Hz, tilt rate %.2f Hz, latency %d us\n",
                static_cast<long long>(s.sweeps), static_cast<long long>(s.eeprom_writes), s.scan_rate_hz,
                s.tilt_rate_hz, s.telegram_latency_us);
    if (!s.last_error.empty()) std::printf("  last error: %s\n", s.last_error.c_str());
  }
  if (!log.rigs.empty()) {
    const auto& g = log.rigs.back();
    std::printf("\nrig: %s, %d deg at %.2f deg, laser at (%.3f, %.3f, %.3f) m in the arm frame, tilt axis (%.3f, %.3f, %.3f)\n",
                g.laser_model.c_str(), g.fov_deg, g.resolution_cdeg / 100.0, g.T_arm_laser[3], g.T_arm_laser[7],
                g.T_arm_laser[11], g.tilt_axis[0], g.tilt_axis[1], g.tilt_axis[2]);
  }
  if (!log.problems.empty()) {
    std::printf("\nproblems (%zu):\n", log.problems.size());
    for (const auto& p : log.problems) std::printf("  %s\n", ws::describe(p).c_str());
  }
}

int run(const GlobalOptions& g) {
  ws::LogReadOptions lo;
  lo.keep_image_data = false;
  Progress reading("reading " + opts.log, 100, g);
  lo.progress = [&](std::uint64_t done, std::uint64_t total) {
    reading.update(total ? static_cast<std::size_t>(100 * done / total) : 100);
  };
  auto log = ws::read_log(opts.log, lo);
  reading.finish();
  if (!log) throw CommandError(exit_code::kBadInput, log.error().message);
  const ws::LogSummary r = ws::summarise_log(*log);
  if (opts.json) print_json(*log, r);
  else if (!g.quiet) print_text(*log, r);
  if (log->damaged()) {
    if (!opts.json)
      std::cerr << "lasercam inspect: " << opts.log << ": damaged (" << log->problems.size() << " problems)\n";
    return exit_code::kPartial;
  }
  return exit_code::kOk;
}

const Registration reg{{
    "inspect",
    "Summarise an LCM log: channels, rates, gaps, sweeps, daemon status, damage",
    [](CLI::App& c) {
      c.add_option("LOG", opts.log, "lcm-logger file")->required();
      c.add_flag("--json", opts.json, "print the summary as JSON");
      c.footer("Exit status: 0 intact log; 4 damaged log (what was readable is summarised); 3 "
               "unreadable or no event; 2 usage.");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

// `lasercam inspect LOG [--json]`: what a log holds: channels with counts, rates and time
// spans; sequence and time gaps; sweeps with scan counts, tilt ranges and images; the
// daemon's last status; the rig; damage found on the way.
//
// Exit codes: 0 the log is intact (missing lasercam channels are reported, not failed);
// 4 the log is damaged (what could be read is summarised); 3 it cannot be read or holds no
// event; 2 a bad command line.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "commands.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/log.hpp"

namespace lasercam::app {
namespace {

struct Options {
  std::string log;
  bool json = false;
} opts;

struct SeqGaps {
  std::uint64_t gaps = 0;     // places where numbers jump
  std::uint64_t missing = 0;  // numbers absent
  std::uint64_t resets = 0;   // numbers going back (a daemon restart)
  std::vector<std::pair<std::int64_t, std::int64_t>> first;  // first few missing ranges
};

SeqGaps seq_gaps(const std::vector<std::int64_t>& seq) {
  SeqGaps g;
  for (std::size_t i = 1; i < seq.size(); ++i) {
    const std::int64_t d = seq[i] - seq[i - 1];
    if (d > 1) {
      ++g.gaps;
      g.missing += static_cast<std::uint64_t>(d - 1);
      if (g.first.size() < 5) g.first.emplace_back(seq[i - 1] + 1, seq[i] - 1);
    } else if (d <= 0) {
      ++g.resets;
    }
  }
  return g;
}

struct TimeGaps {
  double median_s = 0.0;
  std::uint64_t count = 0;  // intervals longer than 3x the median
  double longest_s = 0.0;
  std::int64_t longest_at = 0;  // utime where the longest gap starts
};

TimeGaps time_gaps(std::vector<std::int64_t> t) {
  TimeGaps g;
  if (t.size() < 3) return g;
  std::sort(t.begin(), t.end());
  std::vector<double> d;
  d.reserve(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i) d.push_back(1e-6 * static_cast<double>(t[i] - t[i - 1]));
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
  g.median_s = sorted[sorted.size() / 2];
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (d[i] > 3.0 * g.median_s && d[i] > 1e-3) ++g.count;
    if (d[i] > g.longest_s) {
      g.longest_s = d[i];
      g.longest_at = t[i];
    }
  }
  return g;
}

struct SweepInfo {
  int id = 0;
  std::uint64_t scans = 0;
  double tilt_lo = 1e9, tilt_hi = -1e9;  // of the scans' mid tilts
  std::int64_t first = 0, last = 0;
  const lasercam::sweep_t* msg = nullptr;
  bool image = false;
};

template <typename T, typename F>
std::vector<std::int64_t> field_of(const std::vector<T>& v, F f) {
  std::vector<std::int64_t> out;
  out.reserve(v.size());
  for (const auto& m : v) out.push_back(f(m));
  return out;
}

struct Report {
  const ws::Log& log;
  std::int64_t t0 = 0;  // first event timestamp
  std::map<std::string, SeqGaps> seq;
  std::map<std::string, TimeGaps> time;
  std::vector<SweepInfo> sweeps;
  std::uint64_t scans_outside = 0;
  std::vector<std::string> missing;

  explicit Report(const ws::Log& l) : log(l) {
    t0 = INT64_MAX;
    for (const auto& [name, s] : log.channels) t0 = std::min(t0, s.first_timestamp);
    seq["LASER_SCAN"] = seq_gaps(field_of(log.scans, [](const auto& m) { return m.seq; }));
    seq["TILT_STATE"] = seq_gaps(field_of(log.tilts, [](const auto& m) { return m.seq; }));
    seq["CAMERA_IMAGE"] = seq_gaps(field_of(log.images, [](const auto& m) { return m.seq; }));
    time["LASER_SCAN"] = time_gaps(field_of(log.scans, [](const auto& m) { return m.utime; }));
    time["TILT_STATE"] = time_gaps(field_of(log.tilts, [](const auto& m) { return m.utime; }));
    std::map<int, SweepInfo> by_id;
    for (const auto& s : log.scans) {
      if (s.sweep_id < 0) {
        ++scans_outside;
        continue;
      }
      SweepInfo& w = by_id[s.sweep_id];
      w.id = s.sweep_id;
      if (w.scans == 0) w.first = s.utime;
      ++w.scans;
      w.last = s.utime;
      w.tilt_lo = std::min<double>(w.tilt_lo, s.tilt_mid_rad);
      w.tilt_hi = std::max<double>(w.tilt_hi, s.tilt_mid_rad);
    }
    for (const auto& m : log.sweeps) {
      SweepInfo& w = by_id[m.sweep_id];
      w.id = m.sweep_id;
      w.msg = &m;
    }
    for (const auto& im : log.images) {
      if (by_id.contains(im.sweep_id)) by_id[im.sweep_id].image = true;
    }
    for (auto& [id, w] : by_id) sweeps.push_back(w);
    for (const char* ch : {ws::channel::kLaserScan, ws::channel::kTiltState, ws::channel::kCameraImage,
                           ws::channel::kSweep, ws::channel::kStatus, ws::channel::kRig}) {
      if (!log.channels.contains(ch)) missing.emplace_back(ch);
    }
  }
  [[nodiscard]] double rel(std::int64_t utime) const { return 1e-6 * static_cast<double>(utime - t0); }
};

double rate_hz(const ws::ChannelStats& s) {
  const double span = 1e-6 * static_cast<double>(s.last_timestamp - s.first_timestamp);
  return s.count > 1 && span > 0 ? static_cast<double>(s.count - 1) / span : 0.0;
}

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

void print_json(const Report& r) {
  const ws::Log& log = r.log;
  ws::JsonWriter j(std::cout);
  j.begin_object();
  j.field("log", log.path).field("bytes", log.size_bytes).field("events", log.events);
  j.field("damaged", log.damaged());
  j.key("channels").begin_object();
  for (const auto& [name, s] : log.channels) {
    j.key(name).begin_object();
    j.field("count", s.count).field("bytes", s.bytes).field("undecodable", s.undecodable);
    j.field("rate_hz", rate_hz(s));
    j.field("first_s", r.rel(s.first_timestamp)).field("last_s", r.rel(s.last_timestamp));
    j.end_object();
  }
  j.end_object();
  j.key("missing_channels").begin_array();
  for (const auto& m : r.missing) j.value(m);
  j.end_array();
  j.key("sequence_gaps").begin_object();
  for (const auto& [name, g] : r.seq) {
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
    j.field("longest_s", g.longest_s).field("longest_at_s", g.longest_at ? r.rel(g.longest_at) : 0.0);
    j.end_object();
  }
  j.end_object();
  j.field("scans_outside_sweeps", r.scans_outside);
  j.key("sweeps").begin_array();
  for (const auto& w : r.sweeps) {
    j.begin_object();
    j.field("id", w.id).field("scans", w.scans);
    if (w.scans) j.field("tilt_min_rad", w.tilt_lo).field("tilt_max_rad", w.tilt_hi);
    j.field("image", w.image).field("closed", w.msg != nullptr);
    if (w.msg) {
      j.field("start_s", r.rel(w.msg->start_utime)).field("end_s", r.rel(w.msg->end_utime));
      j.field("start_tilt_rad", w.msg->start_tilt_rad).field("end_tilt_rad", w.msg->end_tilt_rad);
      j.field("nscans_reported", w.msg->nscans);
    } else if (w.scans) {
      j.field("start_s", r.rel(w.first)).field("end_s", r.rel(w.last));
    }
    j.end_object();
  }
  j.end_array();
  if (!log.statuses.empty()) {
    j.key("status").begin_object();
    j.field("at_s", r.rel(log.statuses.back().utime));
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

void print_text(const Report& r) {
  const ws::Log& log = r.log;
  std::printf("%s: %llu bytes, %llu events%s\n", log.path.c_str(),
              static_cast<unsigned long long>(log.size_bytes), static_cast<unsigned long long>(log.events),
              log.damaged() ? " (DAMAGED)" : "");
  std::printf("\nchannels:\n");
  for (const auto& [name, s] : log.channels) {
    std::printf("  %-18s %8llu msgs %9.2f Hz  %8.2f .. %8.2f s  %10llu bytes", name.c_str(),
                static_cast<unsigned long long>(s.count), rate_hz(s), r.rel(s.first_timestamp),
                r.rel(s.last_timestamp), static_cast<unsigned long long>(s.bytes));
    if (s.undecodable) std::printf("  %llu undecodable", static_cast<unsigned long long>(s.undecodable));
    std::printf("\n");
  }
  for (const auto& m : r.missing) std::printf("  %-18s MISSING\n", m.c_str());
  std::printf("\nsequence gaps:\n");
  for (const auto& [name, g] : r.seq) {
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
                static_cast<unsigned long long>(g.count), 1e3 * g.longest_s, g.longest_at ? r.rel(g.longest_at) : 0.0);
  }
  std::printf("\nsweeps (%zu; %llu scans outside sweeps):\n", r.sweeps.size(),
              static_cast<unsigned long long>(r.scans_outside));
  std::printf("  %4s %6s %20s %9s %9s %6s %7s\n", "id", "scans", "tilt (rad)", "start s", "end s", "image", "closed");
  for (const auto& w : r.sweeps) {
    char tilt[48] = "-";
    if (w.scans) std::snprintf(tilt, sizeof(tilt), "%.3f..%.3f", w.tilt_lo, w.tilt_hi);
    const double start = w.msg ? r.rel(w.msg->start_utime) : r.rel(w.first);
    const double end = w.msg ? r.rel(w.msg->end_utime) : r.rel(w.last);
    std::printf("  %4d %6llu %20s %9.2f %9.2f %6s %7s\n", w.id, static_cast<unsigned long long>(w.scans), tilt,
                start, end, w.image ? "yes" : "no", w.msg ? "yes" : "no");
  }
  std::printf("\ndaemon status:");
  if (log.statuses.empty()) {
    std::printf(" none in the log\n");
  } else {
    const auto& s = log.statuses.back();
    std::printf(" (last, at %.2f s, uptime %lld s)\n", r.rel(s.utime), static_cast<long long>(s.uptime_s));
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
  const Report r(*log);
  if (opts.json) print_json(r);
  else if (!g.quiet) print_text(r);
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

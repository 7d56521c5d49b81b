// lasercam watch: rates, states, progress and warnings from the messages (ws/watch.hpp).
#include "lasercam/ws/watch.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "lasercam/channels.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/odometry_t.hpp"

namespace lasercam::ws::watch {
namespace {

constexpr double kUs = 1e-6;
constexpr std::size_t kClosedKept = 8;   // SWEEP messages kept (the sweep period)
constexpr double kMovingRadPerS = 0.01;  // slower: the arm waits at a limit
constexpr double kMaxWindowS = 60.0;

// The daemon's channels: always listed, expected once the watcher has run a while.
const std::vector<std::string>& daemon_channels() {
  static const std::vector<std::string> names{channel::kLaserScan,   channel::kTiltState,
                                              channel::kCameraImage, channel::kSweep,
                                              channel::kStatus,      channel::kRig};
  return names;
}

bool per_sweep(const std::string& name) {
  return name == channel::kSweep || name == channel::kCameraImage;
}

template <typename Msg>
bool decode(std::span<const std::uint8_t> data, Msg& m) {
  return m.decode(data.data(), 0, static_cast<int>(data.size())) == static_cast<int>(data.size());
}

std::string fourcc(std::int32_t f) {
  std::string s;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((f >> (8 * i)) & 0xff);
    s += (c >= 32 && c < 127) ? c : '?';
  }
  return s;
}

std::string fixed(double v, int decimals) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

}  // namespace

std::span<const FaultCounter> fault_counters() {
  static constexpr FaultCounter kCounters[] = {
      {"sick crc_errors", "sick", "crc", &lasercam::status_t::crc_errors},
      {"sick resyncs", "sick", "resync", &lasercam::status_t::resyncs},
      {"sick naks", "sick", "nak", &lasercam::status_t::naks},
      {"sick reinits", "sick", "reinit", &lasercam::status_t::sick_reinits},
      {"sick reconnects", "sick", "reconnect", &lasercam::status_t::sick_reconnects},
      {"tilt errors", "tilt", "error", &lasercam::status_t::tilt_errors},
      {"tilt recoveries", "tilt", "recovery", &lasercam::status_t::tilt_recoveries},
      {"tilt reconnects", "tilt", "reconnect", &lasercam::status_t::tilt_reconnects},
      {"tilt timeouts", "tilt", "timeout", &lasercam::status_t::tilt_timeouts},
      {"camera frame_drops", "camera", "drop", &lasercam::status_t::frame_drops},
      {"camera reconnects", "camera", "reconnect", &lasercam::status_t::camera_reconnects},
  };
  return kCounters;
}

Level device_level(const std::string& device, const std::string& state) {
  if (device == "sick") {
    if (state == "streaming") return Level::kGood;
    if (state == "absent" || state == "?") return Level::kError;
    return Level::kWarn;
  }
  if (device == "tilt") {
    if (state == "nodding") return Level::kGood;
    if (state == "absent" || state == "recovering" || state == "?") return Level::kError;
    return Level::kWarn;
  }
  if (state == "streaming") return Level::kGood;
  if (state == "none") return Level::kDim;  // no camera configured
  return Level::kError;                     // absent, stalled
}

Monitor::Monitor(Config config) : cfg_(std::move(config)) {
  for (const auto& n : daemon_channels()) channels_[n];
  for (const auto& [n, hz] : cfg_.expected_hz)
    channels_[n];  // listed (and lost) before any message
}

void Monitor::sequence(Channel& c, std::int64_t seq) {
  // A jump backwards is a restart of the publisher, not a gap.
  if (c.last_seq >= 0 && seq > c.last_seq + 1)
    c.gaps += static_cast<std::uint64_t>(seq - c.last_seq - 1);
  c.last_seq = seq;
}

void Monitor::on_message(std::string_view name, std::span<const std::uint8_t> data,
                         std::int64_t now_us) {
  if (start_us_ < 0) start_us_ = now_us;
  ++messages_;
  auto it = channels_.find(name);  // no string made per message once the channel is known
  if (it == channels_.end()) it = channels_.emplace(std::string(name), Channel{}).first;
  Channel& c = it->second;
  if (c.count == 0) c.first_us = now_us;
  ++c.count;
  c.bytes += data.size();
  c.last_us = now_us;
  c.times.push_back(now_us);

  bool ok = true;
  if (name == channel::kLaserScan) {
    lasercam::laser_scan_t m;
    if ((ok = decode(data, m))) {
      sequence(c, m.seq);
      if (m.sweep_id != scan_sweep_) {
        scan_sweep_ = m.sweep_id;
        scan_sweep_count_ = 0;
        scan_sweep_first_us_ = now_us;
      }
      ++scan_sweep_count_;
      interlace_ = m.interlace;
      scans_.push_back(std::move(m));
    }
  } else if (name == channel::kTiltState) {
    lasercam::tilt_state_t m;
    if ((ok = decode(data, m))) {
      sequence(c, m.seq);
      tilts_.push_back(m);
    }
  } else if (name == channel::kCameraImage) {
    lasercam::image_t m;
    if ((ok = decode(data, m))) {
      sequence(c, m.seq);
      image_us_ = now_us;
      image_note_ = std::to_string(m.width) + "x" + std::to_string(m.height) + " " +
                    fourcc(m.pixelformat) + " " + fixed(m.size / 1024.0, 0) + " kB, seq " +
                    std::to_string(m.seq) + ", sweep " + std::to_string(m.sweep_id) + ", tilt " +
                    fixed(m.tilt_rad * 180.0 / M_PI, 1) + " deg";
    }
  } else if (name == channel::kSweep) {
    lasercam::sweep_t m;
    if ((ok = decode(data, m))) {
      closed_.push_back(m);
      if (closed_.size() > kClosedKept) closed_.pop_front();
      pending_ = m;
    }
  } else if (name == channel::kStatus) {
    lasercam::status_t m;
    if ((ok = decode(data, m))) {
      // A daemon restart (uptime going back) starts the counters' history afresh.
      if (!statuses_.empty() && m.uptime_s < statuses_.back().second.uptime_s) statuses_.clear();
      statuses_.emplace_back(now_us, std::move(m));
    }
  } else if (name == channel::kRig) {
    lasercam::rig_t m;
    if ((ok = decode(data, m))) {
      auto rig = rig_from_message(m);
      if (rig) {
        rig_ = *rig;
        rig_msg_ = m;
      } else {
        ok = false;
      }
    }
  } else if (name == channel::kOdometry) {
    lasercam::odometry_t m;
    if ((ok = decode(data, m))) sequence(c, m.seq);
  }
  if (!ok) ++c.undecodable;
}

void Monitor::prune(std::int64_t now_us) {
  for (auto& [name, c] : channels_) {
    const auto from = now_us - static_cast<std::int64_t>(kMaxWindowS / kUs);
    while (!c.times.empty() && c.times.front() < from) c.times.pop_front();
  }
  const auto keep_us = static_cast<std::int64_t>(cfg_.history_s / kUs);
  if (!scans_.empty()) {
    const auto from = scans_.back().utime - keep_us;
    while (!scans_.empty() && scans_.front().utime < from) scans_.pop_front();
  }
  if (!tilts_.empty()) {
    const auto from = tilts_.back().utime - keep_us;
    while (!tilts_.empty() && tilts_.front().utime < from) tilts_.pop_front();
  }
  const auto status_from = now_us - static_cast<std::int64_t>((cfg_.counter_window_s + 2.0) / kUs);
  while (statuses_.size() > 1 && statuses_[1].first < status_from) statuses_.pop_front();
}

void Monitor::update(std::int64_t now_us) {
  if (start_us_ < 0) start_us_ = now_us;
  prune(now_us);
  if (!pending_) return;
  const lasercam::sweep_t msg = *pending_;
  pending_.reset();
  // A sweep that cannot be drawn leaves the last drawn one on screen, with the reason.
  auto not_drawn = [&](std::string why) {
    top_.problem = "sweep " + std::to_string(msg.sweep_id) + " not drawn: " + std::move(why);
  };
  if (!rig_) return not_drawn("no LASERCAM_RIG yet");
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<const lasercam::laser_scan_t*> scans;
  for (const auto& s : scans_)
    if (s.sweep_id == msg.sweep_id) scans.push_back(&s);
  // Readings a second either side of the move: the scans' beams need tilts around them.
  std::vector<lasercam::tilt_state_t> readings;
  for (const auto& t : tilts_)
    if (t.utime >= msg.start_utime - 1'000'000 && t.utime <= msg.end_utime + 1'000'000)
      readings.push_back(t);
  if (scans.empty()) return not_drawn("no LASER_SCAN of it received");
  if (readings.size() < 2) return not_drawn("no TILT_STATE during it");
  SweepOptions opt;
  opt.keep_image_data = false;
  auto sweep = assemble_sweep(msg.sweep_id, scans, &msg, nullptr, TiltTrack(readings), *rig_, opt);
  if (!sweep) return not_drawn(sweep.error().message);
  TopView top;
  top.sweep_id = msg.sweep_id;
  top.xyz_base = in_base_frame(*sweep, std::move(sweep->cloud)).xyz;
  top.points = top.xyz_base.size();
  top.assemble_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  top_ = std::move(top);
}

std::optional<double> Monitor::sweep_period_s() const {
  if (closed_.size() < 2) return std::nullopt;
  std::vector<double> d;
  for (std::size_t i = 1; i < closed_.size(); ++i)
    d.push_back((closed_[i].end_utime - closed_[i - 1].end_utime) * kUs);
  std::nth_element(d.begin(), d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2), d.end());
  const double p = d[d.size() / 2];
  return p > 0.0 ? std::optional<double>(p) : std::nullopt;
}

std::optional<double> Monitor::expected(const std::string& name, std::string& note) const {
  note.clear();
  if (auto it = cfg_.expected_hz.find(name); it != cfg_.expected_hz.end()) return it->second;
  if (name == channel::kLaserScan) {
    int interlace = interlace_;
    if (interlace <= 0 && rig_msg_)
      interlace = rig_msg_->resolution_cdeg == 25 ? 4 : rig_msg_->resolution_cdeg == 50 ? 2 : 1;
    if (interlace <= 0) {
      note = "(rig?)";
      return std::nullopt;
    }
    return 75.0 / interlace;
  }
  if (name == channel::kTiltState) return cfg_.tilt_hz;
  if (name == channel::kStatus || name == channel::kRig) return cfg_.status_hz;
  if (name == channel::kCameraImage) {
    if (!statuses_.empty() && statuses_.back().second.camera_state == "none") {
      note = "no camera";
      return std::nullopt;
    }
    note = "1/sweep";
    if (auto p = sweep_period_s()) return 1.0 / *p;
    return std::nullopt;
  }
  if (name == channel::kSweep) {
    note = "per sweep";
    return std::nullopt;
  }
  return std::nullopt;
}

double Monitor::window_s(const std::string& name) const {
  double w = cfg_.rate_window_s;
  if (per_sweep(name)) {
    const auto p = sweep_period_s();
    w = std::max(w, p ? 4.0 * *p : 20.0);
  } else {
    std::string note;
    if (auto e = expected(name, note); e && *e > 0.0) w = std::max(w, 5.0 / *e);
  }
  return std::min(w, kMaxWindowS);
}

double Monitor::lost_after_s(const std::string& name) const {
  if (per_sweep(name)) {
    const auto p = sweep_period_s();
    return std::max(cfg_.lost_after_s, p ? 2.0 * *p : 20.0);
  }
  std::string note;
  if (auto e = expected(name, note); e && *e > 0.0) return std::max(cfg_.lost_after_s, 2.5 / *e);
  return cfg_.lost_after_s;
}

Snapshot Monitor::snapshot(std::int64_t now_us) const {
  Snapshot s;
  s.messages = messages_;
  const double running_s = start_us_ < 0 ? 0.0 : (now_us - start_us_) * kUs;
  const auto& daemon = daemon_channels();

  // Device states first: a channel is not expected from a device the daemon has not got.
  if (!statuses_.empty()) {
    s.status = statuses_.back().second;
    s.status_age_s = (now_us - statuses_.back().first) * kUs;
    for (const auto& c : fault_counters()) {
      const auto& first = statuses_.front().second;
      s.counter_growth[c.key] = (s.status.value().*c.field) - (first.*c.field);
    }
  }

  std::vector<std::string> order = daemon;
  for (const auto& [name, c] : channels_)
    if (std::find(daemon.begin(), daemon.end(), name) == daemon.end()) order.push_back(name);
  for (const auto& name : order) {
    const Channel& c = channels_.at(name);
    ChannelRow r;
    r.name = name;
    r.count = c.count;
    r.bytes = c.bytes;
    r.gaps = c.gaps;
    r.undecodable = c.undecodable;
    r.expected_hz = expected(name, r.expected_note);
    // The daemon's channels are always expected (the camera's unless it has none); others
    // when --expect gives them a rate.
    const bool is_daemon = std::find(daemon.begin(), daemon.end(), name) != daemon.end();
    const bool is_expected =
        (is_daemon && r.expected_note != "no camera") || r.expected_hz.has_value();
    // The rate over the window, from the intervals between the messages in it; when the
    // channel has been silent for more than two of its intervals, up to now (so it decays).
    const double w = window_s(name);
    const auto from = now_us - static_cast<std::int64_t>(w / kUs);
    const auto first = std::lower_bound(c.times.begin(), c.times.end(), from);
    const auto n = static_cast<double>(c.times.end() - first);
    if (n >= 2) {
      const double span = (c.times.back() - *first) * kUs;
      const double quiet = (now_us - c.times.back()) * kUs;
      r.rate_hz = span > 0 ? (n - 1) / span : 0.0;
      if (span > 0 && quiet > 2.0 * span / (n - 1)) r.rate_hz = (n - 1) / (span + quiet);
    }
    r.age_s = c.count ? (now_us - c.last_us) * kUs : running_s;
    const double lost = lost_after_s(name);
    if (is_expected && r.age_s > lost && running_s > lost) {
      r.level = Level::kError;
      s.warnings.push_back(
          {Level::kError, c.count ? "LOST " + name + ": no message for " + fixed(r.age_s, 1) + " s"
                                  : "LOST " + name + ": no message since watch started " +
                                        fixed(running_s, 0) + " s ago"});
    } else if (r.expected_hz && c.count >= 2 && (now_us - c.first_us) * kUs > w &&
               r.rate_hz < cfg_.low_rate_fraction * *r.expected_hz) {
      r.level = Level::kWarn;
      s.warnings.push_back({Level::kWarn, "LOW " + name + ": " + fixed(r.rate_hz, 1) + " Hz < " +
                                              fixed(100.0 * cfg_.low_rate_fraction, 0) + " % of " +
                                              fixed(*r.expected_hz, 1) + " Hz"});
    } else if (c.count) {
      r.level = Level::kGood;
    }
    if (c.undecodable)
      s.warnings.push_back(
          {Level::kWarn, name + ": " + std::to_string(c.undecodable) + " messages did not decode"});
    if (c.gaps)
      s.warnings.push_back({Level::kWarn, name + ": " + std::to_string(c.gaps) +
                                              " messages missing (sequence gaps)"});
    s.channels.push_back(std::move(r));
  }

  if (s.status) {
    const auto& st = *s.status;
    const std::pair<const char*, const std::string*> devices[] = {
        {"sick", &st.sick_state}, {"tilt", &st.tilt_state}, {"camera", &st.camera_state}};
    for (const auto& [dev, state] : devices) {
      const Level l = device_level(dev, *state);
      if (l == Level::kError || l == Level::kWarn)
        s.warnings.push_back(
            {l, std::string(l == Level::kError ? "DEVICE " : "device ") + dev + " " + *state});
    }
    for (const auto& [name, growth] : s.counter_growth)
      if (growth > 0)
        s.warnings.push_back({Level::kWarn, "counter " + name + " +" + std::to_string(growth) +
                                                " in the last " + fixed(cfg_.counter_window_s, 0) +
                                                " s"});
  }

  // Sweep progress from the last tilt reading.
  SweepProgress& p = s.sweep;
  if (!closed_.empty()) {
    const auto& last = closed_.back();
    p.last_closed = last.sweep_id;
    p.last_duration_s = (last.end_utime - last.start_utime) * kUs;
    p.last_nscans = last.nscans;
    const bool camera = !s.status || s.status->camera_state != "none";
    if (camera && last.image_utime == 0)
      s.warnings.push_back(
          {Level::kWarn, "sweep " + std::to_string(last.sweep_id) + " closed without an image"});
  }
  if (!tilts_.empty() && rig_) {
    const auto& t = tilts_.back();
    p.known = true;
    p.sweep_id = t.sweep_id;
    p.tilt_rad = t.position_rad;
    p.velocity_rad_s = t.velocity_rad_s;
    p.moving = std::abs(t.velocity_rad_s) > kMovingRadPerS && t.sweep_id > p.last_closed;
    const double lo = rig_->tilt_min_rad, hi = rig_->tilt_max_rad;
    if (hi > lo) {
      if (p.moving) {
        const double start = t.velocity_rad_s > 0 ? lo : hi, end = t.velocity_rad_s > 0 ? hi : lo;
        p.fraction = std::clamp((t.position_rad - start) / (end - start), 0.0, 1.0);
      } else {
        p.fraction = t.sweep_id >= 0 && t.sweep_id <= p.last_closed ? 1.0 : 0.0;
      }
    }
    if (scan_sweep_ == t.sweep_id && t.sweep_id >= 0) {
      p.scans = scan_sweep_count_;
      p.elapsed_s = (now_us - scan_sweep_first_us_) * kUs;
    }
  }

  if (image_us_ > 0) {
    s.image_age_s = (now_us - image_us_) * kUs;
    s.image_note = image_note_;
  }

  if (disk_) {
    s.disk = disk_;
    const auto& d = *disk_;
    if (!d.error.empty()) {
      s.warnings.push_back({Level::kWarn, "disk " + d.dir + ": " + d.error});
    } else if (cfg_.disk_floor_mb) {
      const double floor = *cfg_.disk_floor_mb;
      if (d.free_mb < floor)
        s.warnings.push_back({Level::kError, "DISK FULL " + d.dir + ": " + fixed(d.free_mb, 0) +
                                                 " MB free < floor " + fixed(floor, 0) +
                                                 " MB (the logger deletes old logs)"});
      else if (d.free_mb < 2.0 * floor)
        s.warnings.push_back({Level::kWarn, "disk nearly full " + d.dir + ": " +
                                                fixed(d.free_mb, 0) + " MB free < 2 x floor " +
                                                fixed(floor, 0) + " MB"});
    }
    if (d.error.empty() && !d.newest_log.empty() && d.newest_log_age_s > 10.0)
      s.warnings.push_back({Level::kWarn, "logger: " + d.newest_log + " unchanged for " +
                                              fixed(d.newest_log_age_s, 0) + " s"});
  }
  // Errors first.
  std::stable_sort(s.warnings.begin(), s.warnings.end(),
                   [](const Warning& a, const Warning& b) { return a.level > b.level; });
  return s;
}

}  // namespace lasercam::ws::watch

// What a log holds (lasercam/ws/session.hpp, summarise_log): the figures `lasercam inspect`
// prints, from the decoded messages alone.
#include <algorithm>
#include <climits>

#include "lasercam/ws/session.hpp"

namespace lasercam::ws {
namespace {

template <typename T, typename F>
std::vector<std::int64_t> field_of(const std::vector<T>& v, F f) {
  std::vector<std::int64_t> out;
  out.reserve(v.size());
  for (const auto& m : v) out.push_back(f(m));
  return out;
}

}  // namespace

SequenceGaps sequence_gaps(const std::vector<std::int64_t>& seq) {
  SequenceGaps g;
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

TimeGaps time_gaps(std::vector<std::int64_t> t) {
  TimeGaps g;
  if (t.size() < 3) return g;
  std::sort(t.begin(), t.end());
  std::vector<double> d;
  d.reserve(t.size() - 1);
  for (std::size_t i = 1; i < t.size(); ++i)
    d.push_back(1e-6 * static_cast<double>(t[i] - t[i - 1]));
  std::vector<double> sorted = d;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2),
                   sorted.end());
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

double channel_rate_hz(const ChannelStats& s) {
  const double span = 1e-6 * static_cast<double>(s.last_timestamp - s.first_timestamp);
  return s.count > 1 && span > 0 ? static_cast<double>(s.count - 1) / span : 0.0;
}

LogSummary summarise_log(const Log& log) {
  LogSummary r;
  r.t0 = INT64_MAX;
  for (const auto& [name, s] : log.channels) r.t0 = std::min(r.t0, s.first_timestamp);
  r.sequence["LASER_SCAN"] =
      sequence_gaps(field_of(log.scans, [](const auto& m) { return m.seq; }));
  r.sequence["TILT_STATE"] =
      sequence_gaps(field_of(log.tilts, [](const auto& m) { return m.seq; }));
  r.sequence["CAMERA_IMAGE"] =
      sequence_gaps(field_of(log.images, [](const auto& m) { return m.seq; }));
  r.time["LASER_SCAN"] = time_gaps(field_of(log.scans, [](const auto& m) { return m.utime; }));
  r.time["TILT_STATE"] = time_gaps(field_of(log.tilts, [](const auto& m) { return m.utime; }));
  std::map<int, LogSweep> by_id;
  for (const auto& s : log.scans) {
    if (s.sweep_id < 0) {
      ++r.scans_outside_sweeps;
      continue;
    }
    LogSweep& w = by_id[s.sweep_id];
    w.id = s.sweep_id;
    if (w.scans == 0) w.first_scan_utime = s.utime;
    ++w.scans;
    w.last_scan_utime = s.utime;
    w.tilt_lo = std::min<double>(w.tilt_lo, s.tilt_mid_rad);
    w.tilt_hi = std::max<double>(w.tilt_hi, s.tilt_mid_rad);
  }
  for (const auto& m : log.sweeps) {
    LogSweep& w = by_id[m.sweep_id];
    w.id = m.sweep_id;
    w.closed = m;
  }
  for (const auto& im : log.images) {
    if (by_id.contains(im.sweep_id)) by_id[im.sweep_id].image = true;
  }
  for (auto& [id, w] : by_id) r.sweeps.push_back(w);
  for (const char* ch : {channel::kLaserScan, channel::kTiltState, channel::kCameraImage,
                         channel::kSweep, channel::kStatus, channel::kRig}) {
    if (!log.channels.contains(ch)) r.missing_channels.emplace_back(ch);
  }
  return r;
}

}  // namespace lasercam::ws

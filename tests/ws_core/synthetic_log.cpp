#include "synthetic_log.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <random>

#include <unistd.h>
#include <stdexcept>

#include <lcm/lcm-cpp.hpp>

#include "lasercam/rig_message.hpp"
#include "lasercam/transform.hpp"

namespace lasercam::testing {
namespace {

// The room (inside faces) and the panel in front of the +x wall.
const Plane kRoom[] = {
    {Eigen::Vector3d(1, 0, 0), 5.0},  {Eigen::Vector3d(1, 0, 0), -5.0},
    {Eigen::Vector3d(0, 1, 0), 4.0},  {Eigen::Vector3d(0, 1, 0), -4.0},
    {Eigen::Vector3d(0, 0, 1), -1.2}, {Eigen::Vector3d(0, 0, 1), 2.5},
};
constexpr double kPanelX = 2.5;
constexpr double kPanelY0 = -0.6, kPanelY1 = 0.4, kPanelZ0 = -0.4, kPanelZ1 = 0.5;

// Range and whether the panel was hit.
std::pair<double, bool> cast_id(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  double best = std::numeric_limits<double>::infinity();
  for (const Plane& p : kRoom) {
    const double nd = p.n.dot(d);
    if (std::abs(nd) < 1e-12) continue;
    const double s = (p.d - p.n.dot(o)) / nd;
    if (s > 1e-9) best = std::min(best, s);
  }
  bool panel = false;
  if (d.x() > 1e-12) {
    const double s = (kPanelX - o.x()) / d.x();
    const Eigen::Vector3d h = o + s * d;
    if (s > 1e-9 && s < best && h.y() >= kPanelY0 && h.y() <= kPanelY1 && h.z() >= kPanelZ0 &&
        h.z() <= kPanelZ1) {
      best = s;
      panel = true;
    }
  }
  return {best, panel};
}

template <typename T>
std::vector<std::uint8_t> encode(const T& m) {
  std::vector<std::uint8_t> b(static_cast<std::size_t>(m.getEncodedSize()));
  if (m.encode(b.data(), 0, static_cast<int>(b.size())) < 0) throw std::runtime_error("encode");
  return b;
}

}  // namespace

Rig make_rig() {
  Rig r;
  r.T_arm_laser = make_transform_rpy(0.01, -0.02, 0.03, Eigen::Vector3d(0.05, 0.0, 0.1));
  r.tilt_axis = Eigen::Vector3d::UnitY();
  r.fov_deg = 180;
  r.resolution_cdeg = 50;
  r.tilt_min_rad = -0.6;
  r.tilt_max_rad = 0.4;
  return r;
}

double SynthLog::cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) { return cast_id(o, d).first; }

double SynthLog::surface_distance(const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Plane& pl : kRoom) best = std::min(best, std::abs(pl.n.dot(p) - pl.d));
  const double dy = std::max({kPanelY0 - p.y(), 0.0, p.y() - kPanelY1});
  const double dz = std::max({kPanelZ0 - p.z(), 0.0, p.z() - kPanelZ1});
  best = std::min(best, std::sqrt((p.x() - kPanelX) * (p.x() - kPanelX) + dy * dy + dz * dz));
  return best;
}

double SynthLog::tilt_at(double u) const {
  if (u <= knots.front().first) return knots.front().second;
  for (std::size_t i = 0; i + 1 < knots.size(); ++i) {
    const auto [t0, p0] = knots[i];
    const auto [t1, p1] = knots[i + 1];
    if (u <= t1) return t1 > t0 ? p0 + (p1 - p0) * (u - t0) / (t1 - t0) : p1;
  }
  return knots.back().second;
}

SynthLog make_synthetic(const SynthConfig& cfg) {
  SynthLog L;
  L.cfg = cfg;
  const Rig& rig = cfg.rig;
  const ScanGeometry g = scan_geometry(rig.fov_deg, rig.resolution_cdeg).value();
  const double t0 = static_cast<double>(cfg.t0_utime);
  // Limits as the float tilt readings carry them.
  const double lo = static_cast<double>(static_cast<float>(cfg.tilt_lo_rad));
  const double hi = static_cast<double>(static_cast<float>(cfg.tilt_hi_rad));
  const double move_us = std::round(1e6 * (hi - lo) / cfg.tilt_speed_rad_s);
  const double dwell_us = std::round(1e6 * cfg.dwell_s);

  // The motion: dwell at lo, sweep to hi, dwell, sweep to lo, ...
  struct Move {
    double start, end, from, to;
  };
  std::vector<Move> moves;
  L.knots.emplace_back(t0, lo);
  double t = t0 + dwell_us;
  double at = lo;
  for (int k = 0; k < cfg.sweeps; ++k) {
    const double to = at == lo ? hi : lo;
    moves.push_back({t, t + move_us, at, to});
    L.knots.emplace_back(t, at);
    L.knots.emplace_back(t + move_us, to);
    t += move_us + dwell_us;
    at = to;
  }
  const double t_end = t;
  L.knots.emplace_back(t_end, at);
  auto sweep_of = [&](double u) {
    for (std::size_t k = 0; k < moves.size(); ++k) {
      if (u >= moves[k].start && u < moves[k].end) return static_cast<int>(k);
    }
    return -1;
  };

  // The message fields are floats: compute with their rounded values, as the reader will.
  const auto start_f = static_cast<float>(g.start_angle_rad);
  const auto step_f = static_cast<float>(g.step_rad);
  const auto dt_f = static_cast<float>(g.beam_dt_s);
  const auto rev_f = static_cast<float>(g.revolution_s);
  const double period_us = 1e6 * g.scan_period_s();
  std::mt19937_64 rng(cfg.seed);
  std::normal_distribution<double> noise(0.0, cfg.range_noise_m > 0 ? cfg.range_noise_m : 1.0);

  std::int64_t seq = 0;
  for (double u = t0; u + 0.1e6 < t_end; u += period_us, ++seq) {
    lasercam::laser_scan_t s{};
    s.utime = static_cast<std::int64_t>(std::llround(u));
    s.seq = seq;
    s.sweep_id = sweep_of(static_cast<double>(s.utime));
    s.start_angle_rad = start_f;
    s.angle_step_rad = step_f;
    s.beam_dt_s = dt_f;
    s.interlace = static_cast<std::int8_t>(g.interlace);
    s.revolution_s = rev_f;
    s.measuring_mode = 3;
    s.units_mm = 1;
    s.telegram_latency_us = 2000;
    s.nbeams = static_cast<std::int16_t>(g.nbeams);
    s.range_m.resize(static_cast<std::size_t>(g.nbeams));
    s.reflectivity.resize(static_cast<std::size_t>(g.nbeams));
    s.code.resize(static_cast<std::size_t>(g.nbeams));
    std::vector<double> r(static_cast<std::size_t>(g.nbeams));
    std::vector<bool> panel(static_cast<std::size_t>(g.nbeams));
    for (int j = 0; j < g.nbeams; ++j) {
      const double bt = static_cast<double>(s.utime) +
                        1e6 * ((j % g.interlace) * static_cast<double>(rev_f) +
                               (j / g.interlace) * static_cast<double>(dt_f));
      const Isometry T = rig.T_base_arm(L.tilt_at(bt)) * rig.T_arm_laser;
      const double a = static_cast<double>(start_f) + j * static_cast<double>(step_f);
      const Eigen::Vector3d d = T.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
      const auto [range, hit_panel] = cast_id(T.translation(), d);
      r[static_cast<std::size_t>(j)] = range;
      panel[static_cast<std::size_t>(j)] = hit_panel;
    }
    if (cfg.inject_mixed) {
      for (int j = 1; j + 1 < g.nbeams; ++j) {
        const auto uj = static_cast<std::size_t>(j);
        if (panel[uj - 1] != panel[uj] && panel[uj] == panel[uj + 1]) {
          r[uj] = 0.5 * (r[uj - 1] + r[uj]);
          L.mixed.emplace(seq, j);
        }
      }
    }
    for (int j = 0; j < g.nbeams; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      double range = r[uj];
      if (cfg.range_noise_m > 0) range += noise(rng);
      const bool invalid = cfg.invalid_every > 0 && (seq * g.nbeams + j) % static_cast<std::int64_t>(cfg.invalid_every) == 0;
      if (invalid) ++L.invalid_beams;
      s.range_m[uj] = invalid ? 0.0f : static_cast<float>(range);
      s.code[uj] = invalid ? static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_INVALID)
                           : static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_VALID);
      s.reflectivity[uj] = static_cast<std::int8_t>(panel[uj] ? 3 : 0);
    }
    s.tilt_mid_rad = static_cast<float>(L.tilt_at(static_cast<double>(s.utime) + 1e6 * g.mid_time_s()));
    L.scans.push_back(std::move(s));
  }

  // Tilt readings: regular, plus the corners of the motion.
  std::vector<double> times;
  for (double u = t0; u <= t_end; u += 1e6 / cfg.tilt_rate_hz) times.push_back(std::round(u));
  for (const auto& [u, p] : L.knots) times.push_back(std::round(u));
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end()), times.end());
  for (std::size_t i = 0; i < times.size(); ++i) {
    lasercam::tilt_state_t ts{};
    ts.utime = static_cast<std::int64_t>(times[i]);
    ts.seq = static_cast<std::int64_t>(i);
    ts.position_rad = static_cast<float>(L.tilt_at(times[i]));
    ts.velocity_rad_s = 0.0f;
    ts.state = 0x2;
    ts.round_trip_us = 2000;
    ts.sweep_id = sweep_of(times[i]);
    L.tilts.push_back(ts);
  }

  // Images at the limits, SWEEP at each move's end.
  for (std::size_t k = 0; k < moves.size(); ++k) {
    const Move& m = moves[k];
    std::int64_t image_utime = 0;
    if (cfg.images) {
      lasercam::image_t im{};
      im.utime = static_cast<std::int64_t>(m.start - 0.5 * dwell_us);
      im.seq = static_cast<std::int64_t>(k);
      im.exposure_us = 8000;
      im.width = 640;
      im.height = 480;
      im.pixelformat = 0x47504A4D;
      im.sweep_id = static_cast<std::int32_t>(k);
      im.tilt_rad = static_cast<float>(m.from);
      im.data.resize(2000);
      for (std::size_t i = 0; i < im.data.size(); ++i) im.data[i] = static_cast<std::uint8_t>(rng());
      im.data[0] = 0xFF;
      im.data[1] = 0xD8;
      im.size = static_cast<std::int32_t>(im.data.size());
      image_utime = im.utime;
      L.images.push_back(std::move(im));
    }
    lasercam::sweep_t sw{};
    sw.sweep_id = static_cast<std::int32_t>(k);
    sw.start_utime = static_cast<std::int64_t>(m.start);
    sw.end_utime = static_cast<std::int64_t>(m.end);
    sw.start_tilt_rad = static_cast<float>(m.from);
    sw.end_tilt_rad = static_cast<float>(m.to);
    sw.first_scan_seq = -1;
    for (const auto& s : L.scans) {
      if (s.sweep_id != sw.sweep_id) continue;
      if (sw.first_scan_seq < 0) sw.first_scan_seq = s.seq;
      ++sw.nscans;
    }
    sw.image_utime = image_utime;
    L.sweeps.push_back(sw);
  }

  // Rig and status once a second.
  int i = 0;
  for (double u = t0; u <= t_end; u += 1e6, ++i) {
    lasercam::rig_t rm = lasercam::rig_message(rig);
    rm.utime = static_cast<std::int64_t>(u);
    L.rigs.push_back(rm);

    lasercam::status_t st{};
    st.utime = static_cast<std::int64_t>(u);
    st.uptime_s = i;
    st.sick_state = "streaming";
    st.tilt_state = "nodding";
    st.camera_state = "streaming";
    st.sick_baud = 500000;
    st.scans_published = static_cast<std::int64_t>(std::count_if(
        L.scans.begin(), L.scans.end(), [&](const auto& s) { return static_cast<double>(s.utime) <= u; }));
    st.tilt_readings = i * 100;
    st.frames_published = static_cast<std::int64_t>(L.images.size());
    st.scan_rate_hz = 37.5f;
    st.tilt_rate_hz = 100.0f;
    st.telegram_latency_us = 2000;
    st.last_error = "";
    L.statuses.push_back(st);
  }
  return L;
}

EventIndex write_log(const SynthLog& L, const std::string& path, const WriteOptions& w) {
  struct Ev {
    std::int64_t t;
    std::string ch;
    std::vector<std::uint8_t> data;
  };
  std::vector<Ev> evs;
  if (w.scans) {
    for (const auto& m : L.scans) evs.push_back({m.utime + 30000, "LASER_SCAN", encode(m)});
  }
  if (w.tilt) {
    for (const auto& m : L.tilts) {
      if (m.utime >= w.drop_tilt_from && m.utime < w.drop_tilt_to) continue;
      evs.push_back({m.utime + 1000, "TILT_STATE", encode(m)});
    }
  }
  for (const auto& m : L.images) evs.push_back({m.utime + 20000, "CAMERA_IMAGE", encode(m)});
  for (const auto& m : L.sweeps) evs.push_back({m.end_utime + 1000, "SWEEP", encode(m)});
  for (const auto& m : L.statuses) evs.push_back({m.utime, "LASERCAMD_STATUS", encode(m)});
  if (w.rig) {
    for (const auto& m : L.rigs) evs.push_back({m.utime + 1, "LASERCAM_RIG", encode(m)});
  }
  std::stable_sort(evs.begin(), evs.end(), [](const Ev& a, const Ev& b) { return a.t < b.t; });

  lcm::LogFile log(path, "w");
  if (!log.good()) throw std::runtime_error("cannot write " + path);
  EventIndex index;
  std::uint64_t offset = 0;
  for (auto& e : evs) {
    lcm::LogEvent le{};
    le.timestamp = e.t;
    le.channel = e.ch;
    le.datalen = static_cast<std::int32_t>(e.data.size());
    le.data = e.data.data();
    if (log.writeEvent(&le) != 0) throw std::runtime_error("write failed: " + path);
    index.offset.push_back(offset);
    index.channel.push_back(e.ch);
    offset += 28 + e.ch.size() + e.data.size();
  }
  return index;
}

std::string scratch_dir(const std::string& binary_dir, const std::string& name) {
  // One folder per process: ctest runs each test case as its own process, in parallel, and
  // two of them writing the same files raced.
  const auto d = std::filesystem::path(binary_dir) / "test-tmp" / (name + "." + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace lasercam::testing

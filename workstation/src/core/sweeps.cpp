// Sweep assembly (ws/sweeps.hpp): scans + tilt readings + rig -> arm-frame clouds.
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/odometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include <Eigen/Eigenvalues>

namespace lasercam::ws {
namespace {

// The per-beam part of a scan's geometry that does not depend on the range: the beam's
// direction in the arm frame at tilt 0 (T_arm_laser's rotation applied) and its time
// after beam 0. Cached while consecutive scans share the geometry.
struct BeamTable {
  int nbeams = -1;
  float start = 0, step = 0, beam_dt = 0, revolution = 0;
  int interlace = 0;
  std::vector<Eigen::Vector3d> dir;
  std::vector<double> dt_us;
  double mid_us = 0.0;  // middle of the scan's time span

  bool matches(const lasercam::laser_scan_t& s) const {
    return s.nbeams == nbeams && s.start_angle_rad == start && s.angle_step_rad == step &&
           s.beam_dt_s == beam_dt && s.revolution_s == revolution && s.interlace == interlace;
  }

  void build(const lasercam::laser_scan_t& s, const Eigen::Matrix3d& R_arm_laser) {
    nbeams = s.nbeams;
    start = s.start_angle_rad;
    step = s.angle_step_rad;
    beam_dt = s.beam_dt_s;
    revolution = s.revolution_s;
    interlace = s.interlace;
    ScanGeometry g;
    g.nbeams = nbeams;
    g.start_angle_rad = start;
    g.step_rad = step;
    g.interlace = std::max(1, interlace);
    g.revolution_s = revolution;
    g.beam_dt_s = beam_dt;
    dir.resize(static_cast<std::size_t>(nbeams));
    dt_us.resize(static_cast<std::size_t>(nbeams));
    for (int j = 0; j < nbeams; ++j) {
      const double a = g.angle_rad(j);
      dir[static_cast<std::size_t>(j)] = R_arm_laser * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
      dt_us[static_cast<std::size_t>(j)] = 1e6 * g.beam_time_s(j);
    }
    mid_us = 1e6 * g.mid_time_s();
  }
};

// Scan messages are outside input: reject geometry that would make nonsense points.
// Times a real log can hold (microseconds since the epoch, well past any date we will see):
// damaged logs decode to any int64, whose sums with offsets would overflow.
constexpr std::int64_t kMaxPlausibleUtime = std::int64_t{1} << 60;
bool plausible_utime(std::int64_t t) { return t >= 0 && t < kMaxPlausibleUtime; }

bool scan_sane(const lasercam::laser_scan_t& s) {
  return plausible_utime(s.utime) && s.seq >= 0 && s.nbeams > 0 && static_cast<std::size_t>(s.nbeams) == s.range_m.size() &&
         s.code.size() == s.range_m.size() && s.reflectivity.size() == s.range_m.size() &&
         (s.interlace == 1 || s.interlace == 2 || s.interlace == 4) &&
         std::isfinite(s.start_angle_rad) && std::isfinite(s.angle_step_rad) &&
         std::isfinite(s.beam_dt_s) && std::isfinite(s.revolution_s) && s.beam_dt_s >= 0 &&
         s.beam_dt_s < 0.1f && s.revolution_s >= 0 && s.revolution_s < 0.1f &&
         std::abs(s.start_angle_rad) < 10.0f && std::abs(s.angle_step_rad) < 1.0f;
}

// cos and sin of (base + eps) from those of base, for the small eps between a beam's tilt
// and its scan's mid tilt (a few milliradians): a short series instead of sincos per beam.
inline void rotate_small(double c0, double s0, double eps, double& c, double& s) {
  if (std::abs(eps) > 0.1) {
    const double ce = std::cos(eps), se = std::sin(eps);
    c = c0 * ce - s0 * se;
    s = s0 * ce + c0 * se;
    return;
  }
  const double e2 = eps * eps;
  const double ce = 1.0 - e2 * (0.5 - e2 * (1.0 / 24.0));        // error < eps^6/720
  const double se = eps * (1.0 - e2 * (1.0 / 6.0 - e2 * (1.0 / 120.0)));
  c = c0 * ce - s0 * se;
  s = s0 * ce + c0 * se;
}

std::string utime_str(std::int64_t u) { return std::to_string(u); }

}  // namespace

// ---- tilt --------------------------------------------------------------------------------

TiltTrack::TiltTrack(const std::vector<lasercam::tilt_state_t>& readings) {
  std::vector<std::pair<std::int64_t, double>> v;
  v.reserve(readings.size());
  for (const auto& r : readings) {
    if (std::isfinite(r.position_rad) && plausible_utime(r.utime)) v.emplace_back(r.utime, r.position_rad);
  }
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [t, p] : v) {
    if (!t_.empty() && t == t_.back()) continue;  // a repeated stamp adds nothing
    t_.push_back(t);
    p_.push_back(p);
  }
  slope_.resize(t_.size(), 0.0);
  for (std::size_t i = 0; i + 1 < t_.size(); ++i)
    slope_[i] = (p_[i + 1] - p_[i]) / static_cast<double>(t_[i + 1] - t_[i]);
  dir_.resize(t_.size(), 0);
  std::int8_t d = 0;
  for (std::size_t i = 0; i < t_.size(); ++i) {
    const double rad_per_s = slope_[i] * 1e6;
    if (i + 1 < t_.size() && std::abs(rad_per_s) > kMotionRadPerS) d = rad_per_s > 0 ? 1 : -1;
    dir_[i] = d;
  }
}

int TiltTrack::direction(double utime) const {
  if (t_.size() < 2 || utime < static_cast<double>(t_.front())) return 0;
  if (utime >= static_cast<double>(t_.back())) return dir_.back();
  return dir_[segment(utime)];
}

TiltTrack::StillWindow TiltTrack::still_window(double utime, double tol_rad, double max_s) const {
  StillWindow w;
  if (t_.size() < 2) return w;
  const double p0 = at(utime);
  const std::size_t seg = segment(utime);
  w.rate_rad_s = utime < static_cast<double>(t_.front()) || utime > static_cast<double>(t_.back())
                     ? 0.0
                     : std::abs(slope_[seg]) * 1e6;
  // The time (utime units) at which the track, walked from `from` through the readings in
  // `step` order, first leaves p0 +- tol_rad; the track's end when it never does.
  auto leave = [&](double from, std::ptrdiff_t first, std::ptrdiff_t step) {
    double t_prev = from, p_prev = p0;
    for (std::ptrdiff_t i = first; i >= 0 && i < static_cast<std::ptrdiff_t>(t_.size()); i += step) {
      const auto k = static_cast<std::size_t>(i);
      const double t = static_cast<double>(t_[k]), p = p_[k];
      if (std::abs(p - p0) > tol_rad) {
        // The crossing on the segment from (t_prev, p_prev) to (t, p).
        const double edge = p > p0 ? p0 + tol_rad : p0 - tol_rad;
        const double f = std::clamp((edge - p_prev) / (p - p_prev), 0.0, 1.0);
        return t_prev + f * (t - t_prev);
      }
      t_prev = t;
      p_prev = p;
    }
    return t_prev;
  };
  // The last reading at or before utime (-1: none).
  const std::ptrdiff_t before_first =
      std::upper_bound(t_.begin(), t_.end(), utime, [](double u, std::int64_t t) { return u < static_cast<double>(t); }) -
      t_.begin() - 1;
  const double t_before = leave(utime, before_first, -1);
  const double t_after = leave(utime, before_first + 1, +1);
  w.before_s = std::clamp((utime - t_before) * 1e-6, 0.0, max_s);
  w.after_s = std::clamp((t_after - utime) * 1e-6, 0.0, max_s);
  return w;
}

std::size_t TiltTrack::segment(double utime) const {
  if (t_.size() < 2) return 0;
  const auto it = std::upper_bound(t_.begin(), t_.end(), utime,
                                   [](double u, std::int64_t t) { return u < static_cast<double>(t); });
  const auto i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - t_.begin() - 1, 0));
  return std::min(i, t_.size() - 2);
}

double TiltTrack::at(double utime) const {
  if (t_.empty()) return 0.0;
  if (utime <= static_cast<double>(t_.front())) return p_.front();
  if (utime >= static_cast<double>(t_.back())) return p_.back();
  const std::size_t i = segment(utime);
  return p_[i] + slope_[i] * (utime - static_cast<double>(t_[i]));
}

std::size_t TiltTrack::count_between(std::int64_t from, std::int64_t to) const {
  const auto a = std::lower_bound(t_.begin(), t_.end(), from);
  const auto b = std::upper_bound(t_.begin(), t_.end(), to);
  return b > a ? static_cast<std::size_t>(b - a) : 0;
}

double TiltTrack::max_gap_s(std::int64_t from, std::int64_t to) const {
  if (t_.size() < 2) return std::numeric_limits<double>::infinity();
  auto a = std::lower_bound(t_.begin(), t_.end(), from);
  auto b = std::upper_bound(t_.begin(), t_.end(), to);
  if (a != t_.begin()) --a;
  if (b == t_.end()) --b;
  double gap = 0.0;
  for (auto it = a; it < b; ++it) gap = std::max(gap, 1e-6 * static_cast<double>(*(it + 1) - *it));
  // Before the first reading or after the last: uncovered.
  if (from < t_.front()) gap = std::max(gap, 1e-6 * static_cast<double>(t_.front() - from));
  if (to > t_.back()) gap = std::max(gap, 1e-6 * static_cast<double>(to - t_.back()));
  return gap;
}

// ---- mixed pixels ------------------------------------------------------------------------

std::size_t mark_mixed_pixels(const std::vector<float>& R, int rows, int cols,
                              const MixedPixelOptions& opt, std::vector<std::uint8_t>& mixed,
                              int interlace) {
  mixed.assign(R.size(), 0);
  if (!opt.enabled || rows <= 0 || cols <= 0) return 0;
  const auto min_gap = static_cast<float>(opt.min_gap_m);
  const auto rel = static_cast<float>(opt.rel_gap);
  const auto frac = static_cast<float>(opt.jump_fraction);
  std::size_t count = 0;
  // One grid line: n points `stride` apart starting at `base`. Neighbours are taken within
  // one line: along a scan, the beams of one revolution (interlace apart), since the
  // revolutions of an interlaced scan see the scene at different tilts (a zigzag in range
  // on surfaces the tilt sweeps across).
  auto line = [&](std::size_t base, std::ptrdiff_t stride, int n) {
    const float* p = R.data() + base;
    for (int k = 1; k + 1 < n; ++k) {
      const float r = p[k * stride];
      const float a = p[(k - 1) * stride];
      const float b = p[(k + 1) * stride];
      if (r <= 0.0f || a <= 0.0f || b <= 0.0f) continue;
      const float lo = std::min(a, b), hi = std::max(a, b);
      const float gap = std::max({min_gap, rel * r, frac * (hi - lo)});
      if (!(r > lo + gap && r < hi - gap)) continue;  // not between the two neighbours
      // An edge, not a slope: both sides' surfaces are known (two points each), change
      // little next to the jump, and, extended by their slopes, miss the point.
      if (k < 2 || k + 2 >= n) continue;
      const float a2 = p[(k - 2) * stride];
      const float b2 = p[(k + 2) * stride];
      if (a2 <= 0.0f || b2 <= 0.0f) continue;
      if (std::abs(a - a2) + std::abs(b - b2) > 0.5f * (hi - lo)) continue;
      if (std::abs(r - (2.0f * a - a2)) <= gap || std::abs(r - (2.0f * b - b2)) <= gap) continue;
      std::uint8_t& m = mixed[base + static_cast<std::size_t>(k * stride)];
      if (m == 0) {
        m = 1;
        ++count;
      }
    }
  };
  const int il = std::max(1, interlace);
  for (int r = 0; r < rows; ++r) {
    for (int p = 0; p < il && p < cols; ++p)
      line(static_cast<std::size_t>(r) * static_cast<std::size_t>(cols) + static_cast<std::size_t>(p), il,
           (cols - p + il - 1) / il);
  }
  for (int c = 0; c < cols; ++c) line(static_cast<std::size_t>(c), cols, rows);
  return count;
}

// ---- one sweep ---------------------------------------------------------------------------

namespace {

// Limits of a sweep's data, from what a sane log holds.
constexpr std::int64_t kScanSpanUs = 100000;  // a scan's time span, generously
// The SWEEP message's first scan number is taken when it is this few scans before the first
// one kept; rows go by scan number while the numbers span at most 2 x scans + kLostScansSlack.
constexpr std::int64_t kMaxLeadingLostScans = 1000;
constexpr std::uint64_t kLostScansSlack = 1000;
constexpr float kMaxRangeM = 1000.0f;  // a valid beam's range is below this

// Step 1: the sweep's sane scans, by scan number, each number once.
struct UsableScans {
  std::vector<const lasercam::laser_scan_t*> scans;
  std::uint64_t insane = 0;
};
UsableScans usable_scans(const std::vector<const lasercam::laser_scan_t*>& scans_in) {
  UsableScans u;
  u.scans.reserve(scans_in.size());
  for (const auto* s : scans_in) {
    if (scan_sane(*s)) u.scans.push_back(s);
    else ++u.insane;
  }
  std::stable_sort(u.scans.begin(), u.scans.end(), [](const auto* a, const auto* b) { return a->seq < b->seq; });
  u.scans.erase(std::unique(u.scans.begin(), u.scans.end(),
                            [](const auto* a, const auto* b) { return a->seq == b->seq; }),
                u.scans.end());
  return u;
}

// Step 2: the grid's rows, by scan number so that lost scans leave empty rows (unless the
// numbers are too far apart for that), and columns (the most beams of a scan).
struct GridLayout {
  std::int64_t first_seq = 0;
  bool by_seq = false;
  int rows = 0;
  int cols = 0;
  [[nodiscard]] int row_of(const lasercam::laser_scan_t& s, std::size_t k) const {
    return by_seq ? static_cast<int>(s.seq - first_seq) : static_cast<int>(k);
  }
};
GridLayout grid_layout(const std::vector<const lasercam::laser_scan_t*>& scans, const lasercam::sweep_t* sweep_msg) {
  GridLayout g;
  g.first_seq = scans.front()->seq;
  if (sweep_msg && sweep_msg->first_scan_seq >= 0 && sweep_msg->first_scan_seq <= g.first_seq &&
      g.first_seq - sweep_msg->first_scan_seq < kMaxLeadingLostScans)
    g.first_seq = sweep_msg->first_scan_seq;
  // Sorted, so back >= first_seq; a damaged log may hold any seq, so the difference is taken
  // in unsigned arithmetic (exact for any two int64 in order, where signed would overflow).
  const std::uint64_t seq_span = static_cast<std::uint64_t>(scans.back()->seq) -
                                 static_cast<std::uint64_t>(g.first_seq) + 1;
  g.by_seq = seq_span <= 65535 && seq_span <= 2 * scans.size() + kLostScansSlack;
  g.rows = g.by_seq ? static_cast<int>(seq_span) : static_cast<int>(scans.size());
  for (const auto* s : scans) g.cols = std::max<int>(g.cols, s->nbeams);
  return g;
}

// Step 3: the sweep's image and its reference tilt: the arm's angle at the image, else at the
// sweep's start.
void set_reference(Sweep& out, const lasercam::image_t* image, const TiltTrack& tilt, const Rig& rig,
                   std::int64_t t_begin, const SweepOptions& opt) {
  if (image) {
    SweepImage im;
    im.pixelformat = image->pixelformat;
    im.width = image->width;
    im.height = image->height;
    im.utime = image->utime;
    im.seq = image->seq;
    im.tilt_rad = std::isfinite(image->tilt_rad) ? image->tilt_rad
                                                 : tilt.at(static_cast<double>(image->utime));
    if (opt.keep_image_data) im.data = image->data;
    out.reference_tilt_rad = rig.arm_angle(im.tilt_rad, tilt.direction(static_cast<double>(image->utime)));
    out.reference_is_image = true;
    out.image = std::move(im);
  } else {
    out.reference_tilt_rad = rig.arm_angle(out.start_tilt_rad, tilt.direction(static_cast<double>(t_begin)));
  }
}

// Step 4 (pass 1): the range grid, with the beams' codes counted; row_of gets each scan's row.
void fill_range_grid(const std::vector<const lasercam::laser_scan_t*>& scans, const GridLayout& g,
                     std::vector<float>& range, std::vector<int>& row_of, SweepStats& stats) {
  range.assign(static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols), 0.0f);
  row_of.resize(scans.size());
  const auto valid = static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_VALID);
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto& s = *scans[k];
    const int row = g.row_of(s, k);
    row_of[k] = row;
    float* R = range.data() + static_cast<std::size_t>(row) * static_cast<std::size_t>(g.cols);
    stats.beams += static_cast<std::uint64_t>(s.nbeams);
    for (int j = 0; j < s.nbeams; ++j) {
      const float r = s.range_m[static_cast<std::size_t>(j)];
      const std::int8_t code = s.code[static_cast<std::size_t>(j)];
      if (code == valid && std::isfinite(r) && r > 0.0f && r < kMaxRangeM) {
        R[j] = r;
      } else {
        const int idx = code == valid ? 0 : std::clamp<int>(code, 1, 7);
        ++stats.dropped_code[static_cast<std::size_t>(idx)];
      }
    }
  }
}

// Step 6 (pass 3): the points of the grid's kept cells in the arm frame at the reference
// tilt, each beam at its own tilt (or its scan's mid tilt).
void project_points(const std::vector<const lasercam::laser_scan_t*>& scans, const std::vector<int>& row_of,
                    const std::vector<float>& range, const std::vector<std::uint8_t>& mixed, int cols,
                    const TiltTrack& tilt, const Rig& rig, const SweepOptions& opt, Sweep& out) {
  Cloud& cloud = out.cloud;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < range.size(); ++i) kept += (range[i] > 0.0f && mixed[i] == 0) ? 1 : 0;
  // Sized once and written by index (this loop is the hot one: see bench/sweeps).
  cloud.xyz.resize(kept);
  cloud.intensity.resize(kept);
  cloud.row.resize(kept);
  cloud.col.resize(kept);
  cloud.time_s.resize(kept);
  Eigen::Vector3f* out_xyz = cloud.xyz.data();
  float* out_int = cloud.intensity.data();
  std::uint16_t* out_row = cloud.row.data();
  std::uint16_t* out_col = cloud.col.data();
  double* out_t = cloud.time_s.data();
  std::size_t w = 0;

  const Eigen::Matrix3d R_al = rig.T_arm_laser.linear();
  const Eigen::Vector3d t_al = rig.T_arm_laser.translation();
  const Eigen::Vector3d axis = rig.tilt_axis.normalized();
  const auto& tilt_utimes = tilt.times();
  const auto& tilt_rad = tilt.positions();
  const auto& tilt_slope = tilt.slopes();
  const std::size_t n_tilts = tilt_utimes.size();
  const double ext_us = 1e6 * opt.max_tilt_extrapolation_s;
  const double t_first = static_cast<double>(tilt_utimes.front());
  const double t_last = static_cast<double>(tilt_utimes.back());
  double phi_min = std::numeric_limits<double>::infinity(), phi_max = -phi_min;

  BeamTable table;
  thread_local std::vector<double> phi;  // per beam of the current scan; NaN: no tilt
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto& s = *scans[k];
    if (!table.matches(s)) table.build(s, R_al);
    const int n = s.nbeams;
    const auto row = static_cast<std::size_t>(row_of[k]);
    const float* Rr = range.data() + row * static_cast<std::size_t>(cols);
    const std::uint8_t* Mr = mixed.data() + row * static_cast<std::size_t>(cols);
    const auto t0 = static_cast<double>(s.utime);

    // Tilt per beam, walking the readings forward within each interlace phase (whose beams
    // are in time order).
    phi.resize(static_cast<std::size_t>(n));
    const double t_mid = t0 + table.mid_us;
    auto tilt_at = [&](double t, std::size_t& seg) -> double {
      if (t < t_first) return t_first - t <= ext_us ? tilt_rad.front() : std::numeric_limits<double>::quiet_NaN();
      if (t >= t_last) return t - t_last <= ext_us ? tilt_rad.back() : std::numeric_limits<double>::quiet_NaN();
      while (seg + 2 < n_tilts && static_cast<double>(tilt_utimes[seg + 1]) <= t) ++seg;
      return tilt_rad[seg] + tilt_slope[seg] * (t - static_cast<double>(tilt_utimes[seg]));
    };
    const std::size_t seg0 = n_tilts >= 2 ? tilt.segment(t0) : 0;
    std::size_t seg_mid = seg0;
    double phi_mid = tilt_at(t_mid, seg_mid);
    if (opt.per_beam_tilt) {
      const int il = std::max<int>(1, s.interlace);
      for (int p = 0; p < il && p < n; ++p) {
        std::size_t seg = seg0;
        for (int j = p; j < n; j += il) phi[static_cast<std::size_t>(j)] = tilt_at(t0 + table.dt_us[static_cast<std::size_t>(j)], seg);
      }
    } else {
      std::fill(phi.begin(), phi.end(), phi_mid);
    }
    // From the reported tilt to the arm's (one direction for the whole scan).
    if (rig.encoder_offset_rad != 0.0 || rig.backlash_rad != 0.0) {
      const int dir = tilt.direction(t_mid);
      for (double& ph : phi) ph = rig.arm_angle(ph, dir);
      phi_mid = rig.arm_angle(phi_mid, dir);
    }
    const double d_mid = std::isfinite(phi_mid) ? phi_mid - out.reference_tilt_rad : 0.0;
    const double c_mid = std::cos(d_mid), s_mid = std::sin(d_mid);
    const double t_rel = t0 - static_cast<double>(out.time_origin_utime);

    for (int j = 0; j < n; ++j) {
      const float r = Rr[j];
      if (r <= 0.0f || Mr[j] != 0) continue;
      const double ph = phi[static_cast<std::size_t>(j)];
      if (!std::isfinite(ph)) {
        ++out.stats.dropped_no_tilt;
        continue;
      }
      phi_min = std::min(phi_min, ph);
      phi_max = std::max(phi_max, ph);
      // The rotation about the tilt axis by the beam's tilt less the reference, which
      // Rig::T_base_arm gives too, written out here: the cos and sin from the scan's mid tilt
      // by a short series (rotate_small) rather than an angle-axis matrix per beam.
      double c, sn;
      rotate_small(c_mid, s_mid, ph - out.reference_tilt_rad - d_mid, c, sn);
      // Rodrigues: v' = v cos + (k x v) sin + k (k.v)(1 - cos).
      const Eigen::Vector3d v = static_cast<double>(r) * table.dir[static_cast<std::size_t>(j)] + t_al;
      const Eigen::Vector3d kv = axis.cross(v);
      const double kd = axis.dot(v) * (1.0 - c);
      out_xyz[w] = Eigen::Vector3f(static_cast<float>(v.x() * c + kv.x() * sn + axis.x() * kd),
                                   static_cast<float>(v.y() * c + kv.y() * sn + axis.y() * kd),
                                   static_cast<float>(v.z() * c + kv.z() * sn + axis.z() * kd));
      out_int[w] = static_cast<float>(s.reflectivity[static_cast<std::size_t>(j)]);
      out_row[w] = static_cast<std::uint16_t>(row);
      out_col[w] = static_cast<std::uint16_t>(j);
      out_t[w] = 1e-6 * (t_rel + table.dt_us[static_cast<std::size_t>(j)]);
      ++w;
    }
  }
  if (w != kept) {  // beams dropped for want of tilt
    cloud.xyz.resize(w);
    cloud.intensity.resize(w);
    cloud.row.resize(w);
    cloud.col.resize(w);
    cloud.time_s.resize(w);
  }
  out.stats.points = cloud.size();
  out.stats.tilt_min_rad = std::isfinite(phi_min) ? phi_min : out.start_tilt_rad;
  out.stats.tilt_max_rad = std::isfinite(phi_max) ? phi_max : out.start_tilt_rad;
}

}  // namespace

// 1. the sane scans; 2. the grid's layout; 3. the sweep's times, tilts, image and reference
// tilt (failing when no tilt reading covers it); 4. the range grid (pass 1); 5. the
// mixed-pixel filter (pass 2); 6. the points (pass 3).
Result<Sweep> assemble_sweep(int id, const std::vector<const lasercam::laser_scan_t*>& scans_in,
                             const lasercam::sweep_t* sweep_msg, const lasercam::image_t* image,
                             const TiltTrack& tilt, const Rig& rig, const SweepOptions& opt) {
  const std::string name = "sweep " + std::to_string(id);
  // 1. Scans.
  const UsableScans usable = usable_scans(scans_in);
  const std::vector<const lasercam::laser_scan_t*>& scans = usable.scans;
  if (scans.empty()) return fail(name, ": no usable LASER_SCAN message");
  // 2. Grid.
  const GridLayout grid = grid_layout(scans, sweep_msg);
  if (grid.rows > 65535) return fail(name, ": ", std::to_string(grid.rows), " scans: more than a grid holds");

  // 3. Times, tilts and the reference.
  Sweep out;
  out.id = id;
  out.rig = rig;
  out.time_origin_utime = scans.front()->utime;
  out.closed = sweep_msg != nullptr;
  out.start_utime = sweep_msg ? sweep_msg->start_utime : scans.front()->utime;
  out.end_utime = sweep_msg ? sweep_msg->end_utime : scans.back()->utime;
  out.stats.scans = scans.size();
  out.stats.bad_scans = usable.insane;
  out.stats.missing_scans = grid.by_seq ? static_cast<std::uint64_t>(grid.rows) - scans.size() : 0;
  // Tilt readings must cover the sweep.
  const std::int64_t t_begin = scans.front()->utime;
  const std::int64_t t_end = scans.back()->utime + kScanSpanUs;
  const auto margin = static_cast<std::int64_t>(1e6 * opt.max_tilt_extrapolation_s);
  if (tilt.empty() || tilt.count_between(t_begin - margin, t_end + margin) == 0) {
    return fail(name, ": no TILT_STATE readings between utime ", utime_str(t_begin), " and ",
                utime_str(t_end), " (", std::to_string(scans.size()), " scans)");
  }
  out.stats.max_tilt_gap_s = tilt.max_gap_s(t_begin, scans.back()->utime);
  out.start_tilt_rad = sweep_msg && std::isfinite(sweep_msg->start_tilt_rad)
                           ? sweep_msg->start_tilt_rad
                           : tilt.at(static_cast<double>(t_begin));
  out.end_tilt_rad = sweep_msg && std::isfinite(sweep_msg->end_tilt_rad)
                         ? sweep_msg->end_tilt_rad
                         : tilt.at(static_cast<double>(scans.back()->utime));
  set_reference(out, image, tilt, rig, t_begin, opt);

  // 4.-5. The range grid and the mixed-pixel filter. Scratch grids reused across calls on a
  // thread: fresh pages for every sweep would cost more (page faults) than the arithmetic.
  thread_local std::vector<float> range;
  thread_local std::vector<std::uint8_t> mixed;
  std::vector<int> row_of;
  fill_range_grid(scans, grid, range, row_of, out.stats);
  out.stats.mixed_removed = mark_mixed_pixels(range, grid.rows, grid.cols, opt.mixed, mixed, scans.front()->interlace);

  // 6. Points.
  out.cloud.grid_rows = grid.rows;
  out.cloud.grid_cols = grid.cols;
  project_points(scans, row_of, range, mixed, grid.cols, tilt, rig, opt, out);
  return out;
}

// ---- every sweep of a log ----------------------------------------------------------------

Result<SweepSet> assemble_sweeps(const Log& log, const SweepOptions& opt) {
  SweepSet set;
  if (opt.rig) {
    set.rig = *opt.rig;
    set.rig_source = "command line";
  } else if (!log.rigs.empty()) {
    auto rig = rig_from_message(log.rigs.back());
    if (!rig) return tl::unexpected(rig.error().context(log.path));
    set.rig = *rig;
    set.rig_source = "log (LASERCAM_RIG)";
    for (const auto& m : log.rigs) {
      if (auto other = rig_from_message(m);
          other && (!other->T_arm_laser.isApprox(set.rig.T_arm_laser, 1e-9) ||
                    !other->tilt_axis.isApprox(set.rig.tilt_axis, 1e-9))) {
        set.problems.push_back("LASERCAM_RIG changes during the log; the last one is used");
        break;
      }
    }
  } else {
    return fail(log.path, ": no rig: the log has no LASERCAM_RIG message and none was given (--rig)");
  }
  if (log.scans.empty()) return fail(log.path, ": no LASER_SCAN messages");
  if (log.tilts.empty()) return fail(log.path, ": no TILT_STATE messages");

  std::map<int, std::vector<const lasercam::laser_scan_t*>> by_sweep;
  for (const auto& s : log.scans) {
    if (s.sweep_id >= 0) by_sweep[s.sweep_id].push_back(&s);
  }
  if (by_sweep.empty())
    return fail(log.path, ": no LASER_SCAN message belongs to a sweep (all sweep_id -1): the arm never swept");
  std::map<int, const lasercam::sweep_t*> closing;
  for (const auto& m : log.sweeps) closing[m.sweep_id] = &m;
  for (const auto& [id, m] : closing) {
    if (!by_sweep.contains(id))
      set.problems.push_back("sweep " + std::to_string(id) + ": SWEEP message but no LASER_SCAN of it in the log");
  }

  const TiltTrack tilt(log.tilts);
  std::size_t done = 0;
  for (const auto& [id, scans] : by_sweep) {
    if (opt.progress) opt.progress(done++, by_sweep.size());
    const auto it = closing.find(id);
    const lasercam::sweep_t* msg = it == closing.end() ? nullptr : it->second;
    // The sweep's image: the one the SWEEP message names, else any with its sweep id.
    const lasercam::image_t* image = nullptr;
    for (const auto& im : log.images) {
      if (im.sweep_id != id) continue;
      if (!image || (msg && im.utime == msg->image_utime)) image = &im;
    }
    auto sweep = assemble_sweep(id, scans, msg, image, tilt, set.rig, opt);
    if (!sweep) {
      set.problems.push_back(sweep.error().message + "; skipped");
      continue;
    }
    if (!msg) {
      // The log's last sweep is normally cut by the end of the recording; an earlier one
      // without its SWEEP message means lost messages.
      const bool last = id == by_sweep.rbegin()->first;
      (last ? set.notes : set.problems)
          .push_back("sweep " + std::to_string(id) + ": no SWEEP message closes it (" +
                     (last ? "the log ends during it" : "lost") + "); assembled from its scans");
    }
    if (sweep->stats.max_tilt_gap_s > 0.25)
      set.problems.push_back("sweep " + std::to_string(id) + ": tilt readings " +
                             std::to_string(sweep->stats.max_tilt_gap_s) + " s apart; tilt interpolated across the gap");
    set.sweeps.push_back(std::move(*sweep));
  }
  if (opt.progress) opt.progress(by_sweep.size(), by_sweep.size());
  if (set.sweeps.empty()) {
    std::string why;
    for (const auto& p : set.problems) why += "\n  " + p;
    return fail(log.path, ": no sweep could be assembled:", why);
  }
  return set;
}

Cloud in_base_frame(const Sweep& sweep, Cloud cloud) {
  const Eigen::Matrix4f T = sweep.rig.T_base_arm(sweep.reference_tilt_rad).matrix().cast<float>();
  for (auto& q : cloud.xyz) q = (T * q.homogeneous()).head<3>();
  return cloud;
}

namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Isometry3d pose_of(const lasercam::odometry_t& o) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(o.orientation[0], o.orientation[1], o.orientation[2], o.orientation[3])
                   .normalized()
                   .toRotationMatrix();
  T.translation() = Eigen::Vector3d(o.position[0], o.position[1], o.position[2]);
  return T;
}

// Adjoint of T for a left perturbation [rho; phi]: [R, [t]x R; 0, R].
Matrix6d adjoint(const Eigen::Isometry3d& T) {
  const Eigen::Vector3d t = T.translation();
  Eigen::Matrix3d tx;
  tx << 0, -t.z(), t.y(), t.z(), 0, -t.x(), -t.y(), t.x(), 0;
  Matrix6d A = Matrix6d::Zero();
  A.block<3, 3>(0, 0) = T.linear();
  A.block<3, 3>(0, 3) = tx * T.linear();
  A.block<3, 3>(3, 3) = T.linear();
  return A;
}

// [translation; rotation vector] of a small transform, and back (first order in the
// coupling, which for a reading's jitter of millimetres and tenths of a degree is exact
// enough).
Vector6d small_log(const Eigen::Isometry3d& T) {
  const Eigen::AngleAxisd aa(T.linear());
  Vector6d v;
  v.head<3>() = T.translation();
  v.tail<3>() = aa.angle() * aa.axis();
  return v;
}

Eigen::Isometry3d small_exp(const Vector6d& v) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double a = v.tail<3>().norm();
  if (a > 0.0) T.linear() = Eigen::AngleAxisd(a, v.tail<3>() / a).toRotationMatrix();
  T.translation() = v.head<3>();
  return T;
}

}  // namespace

std::vector<std::optional<OdometryPose>> odometry_at_sweeps(const Log& log, const std::vector<Sweep>& sweeps,
                                                            std::int64_t max_age_us, int min_readings) {
  std::vector<std::optional<OdometryPose>> out;
  if (log.odometry.empty()) return out;
  for (const auto& sw : sweeps) {
    const std::int64_t mid = sw.start_utime + (sw.end_utime - sw.start_utime) / 2;
    const lasercam::odometry_t* at = nullptr;
    std::vector<const lasercam::odometry_t*> during;
    for (const auto& o : log.odometry) {
      if (o.utime <= mid && (!at || o.utime > at->utime)) at = &o;
      if (o.utime >= sw.start_utime && o.utime < sw.end_utime) during.push_back(&o);
    }
    if (!at || mid - at->utime > max_age_us) {
      out.emplace_back();
      continue;
    }
    OdometryPose p;
    p.T_odom_base = pose_of(*at);
    for (int i = 0; i < 36; ++i) p.covariance(i / 6, i % 6) = at->covariance[i];
    if (static_cast<int>(during.size()) >= std::max(2, min_readings)) {
      // The robot stands for a sweep: the readings taken meanwhile differ by their jitter
      // alone. Their mean in the middle reading's base frame, and their scatter.
      const Eigen::Isometry3d Ti = p.T_odom_base.inverse();
      std::vector<Vector6d> xi;
      xi.reserve(during.size());
      Vector6d mean = Vector6d::Zero();
      for (const auto* o : during) {
        xi.push_back(small_log(Ti * pose_of(*o)));
        mean += xi.back();
      }
      const double n = static_cast<double>(xi.size());
      mean /= n;
      Matrix6d scatter = Matrix6d::Zero();
      for (const auto& v : xi) scatter += (v - mean) * (v - mean).transpose();
      scatter /= n - 1.0;
      p.T_odom_base = p.T_odom_base * small_exp(mean);
      const Matrix6d A = adjoint(p.T_odom_base);
      p.reading_noise = A * (scatter / n) * A.transpose();
      p.readings = static_cast<int>(xi.size());
    }
    out.push_back(p);
  }
  return out;
}

OdometryPose odometry_between(const OdometryPose& a, const OdometryPose& b) {
  OdometryPose r;
  r.T_odom_base = a.T_odom_base.inverse() * b.T_odom_base;
  const Matrix6d Ad = adjoint(a.T_odom_base.inverse());
  // The growth, made the nearest positive semi-definite matrix (C_b - C_a need not be one:
  // a publisher's per-reading noise inside C is no random walk), then the readings' own
  // noise on top, so that no direction claims less than what was measured.
  const Matrix6d G = Ad * (b.covariance - a.covariance) * Ad.transpose();
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(0.5 * (G + G.transpose()));
  const Vector6d ev = es.eigenvalues().cwiseMax(0.0);
  const Matrix6d N = Ad * (a.reading_noise + b.reading_noise) * Ad.transpose();
  r.covariance = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose() + 0.5 * (N + N.transpose());
  r.readings = a.readings + b.readings;
  return r;
}

Eigen::Vector3d laser_viewpoint(const Rig& rig) {
  return rig.T_base_arm(0.5 * (rig.tilt_min_rad + rig.tilt_max_rad)) * rig.T_arm_laser.translation();
}

}  // namespace lasercam::ws

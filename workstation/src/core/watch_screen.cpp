// lasercam watch: the screen (ANSI text) and the top view of the last sweep (ws/watch.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "lasercam/ws/watch.hpp"

namespace lasercam::ws::watch {
namespace {

// A run of text in one colour; a line is a few of them.
struct Seg {
  std::string text;
  Level level = Level::kPlain;
};
using Line = std::vector<Seg>;

// Columns of UTF-8 text: every code point here is one column wide (ASCII, braille).
int columns(const std::string& s) {
  int n = 0;
  for (unsigned char c : s) n += (c & 0xC0) != 0x80;
  return n;
}

// The first `cols` columns of s.
std::string clip(const std::string& s, int cols) {
  int n = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80 && n++ == cols) return s.substr(0, i);
  }
  return s;
}

const char* ansi(Level l) {
  switch (l) {
    case Level::kGood:
      return "\x1b[32m";
    case Level::kDim:
      return "\x1b[2m";
    case Level::kWarn:
      return "\x1b[33;1m";
    case Level::kError:
      return "\x1b[31;1m";
    case Level::kPlain:
      break;
  }
  return "";
}

// The line, cut to cols and padded to exactly `pad` columns when pad > 0.
std::string emit(const Line& line, int cols, bool colour, int pad = 0) {
  std::string out;
  int used = 0;
  for (const auto& seg : line) {
    if (used >= cols) break;
    const std::string t = clip(seg.text, cols - used);
    used += columns(t);
    if (colour && seg.level != Level::kPlain && !t.empty()) {
      out += ansi(seg.level);
      out += t;
      out += "\x1b[0m";
    } else {
      out += t;
    }
  }
  if (pad > used) out.append(static_cast<std::size_t>(pad - used), ' ');
  return out;
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string left_pad(std::string s, std::size_t w) {
  if (s.size() < w) s.insert(0, w - s.size(), ' ');
  return s;
}
std::string right_pad(std::string s, std::size_t w) {
  if (s.size() < w) s.append(w - s.size(), ' ');
  return s;
}

double percentile(std::vector<float> v, double q) {
  if (v.empty()) return 0.0;
  const auto k =
      static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
  return v[k];
}

std::string braille(unsigned bits) {
  if (bits == 0) return " ";
  // U+2800 + bits, in UTF-8: E2, A0 | bits >> 6, 80 | bits & 3F.
  return {static_cast<char>(0xE2), static_cast<char>(0xA0 | (bits >> 6)),
          static_cast<char>(0x80 | (bits & 0x3F))};
}

// The bit of braille dot (dx, dy) of a cell (dx 0..1, dy 0..3): dots 1-2-3-7 on the left,
// 4-5-6-8 on the right (Unicode's braille patterns block).
constexpr unsigned kBrailleBit[4][2] = {{0x01, 0x08}, {0x02, 0x10}, {0x04, 0x20}, {0x40, 0x80}};

void counter(Line& line, const Snapshot& s, const char* key, const char* label,
             std::int64_t value) {
  const auto it = s.counter_growth.find(key);
  const std::int64_t growth = it == s.counter_growth.end() ? 0 : it->second;
  std::string t = std::string(label) + " " + std::to_string(value);
  if (growth > 0) t += " (+" + std::to_string(growth) + ")";
  line.push_back({t, growth > 0 ? Level::kWarn : Level::kPlain});
  line.push_back({"  "});
}

std::vector<Line> left_panel(const Snapshot& s, const FrameOptions& o, int max_warnings) {
  std::vector<Line> L;
  L.push_back({{"lasercam watch", Level::kGood},
               {"  " + (o.url.empty() ? std::string("LCM default URL") : o.url) + "  " + o.clock +
                "  " + std::to_string(s.messages) + " messages"}});
  // Warnings at the top: what needs looking at first.
  if (s.warnings.empty()) {
    L.push_back({{"WARNINGS "}, {"none", Level::kGood}});
  } else {
    L.push_back({{"WARNINGS " + std::to_string(s.warnings.size())}});
    const int shown = std::min<int>(max_warnings, static_cast<int>(s.warnings.size()));
    for (int i = 0; i < shown; ++i) {
      const bool last = i == shown - 1 && shown < static_cast<int>(s.warnings.size());
      L.push_back(
          {{"  " + (last ? "... and " +
                               std::to_string(s.warnings.size() - static_cast<std::size_t>(i)) +
                               " more"
                         : s.warnings[static_cast<std::size_t>(i)].text),
            s.warnings[static_cast<std::size_t>(i)].level}});
    }
  }

  L.push_back({{"CHANNEL            RATE Hz  EXPECTED   LAST s     COUNT  GAPS", Level::kDim}});
  for (const auto& r : s.channels) {
    std::string expected = r.expected_hz ? fmt("%.1f", *r.expected_hz) : "-";
    if (!r.expected_note.empty())
      expected = r.expected_hz ? expected + " " + r.expected_note : r.expected_note;
    const std::string age = r.count ? fmt("%.1f", r.age_s) : "never";
    L.push_back({{right_pad(r.name, 17) + left_pad(fmt("%.1f", r.rate_hz), 8) + "  " +
                      right_pad(expected, 10) + left_pad(age, 7) +
                      left_pad(std::to_string(r.count), 10) + left_pad(std::to_string(r.gaps), 6),
                  r.level}});
  }

  if (s.status) {
    const auto& st = *s.status;
    const bool stale = s.status_age_s > 3.0;
    L.push_back({{"DAEMON uptime " + std::to_string(st.uptime_s) + " s, status " +
                      fmt("%.1f", s.status_age_s) + " s ago" + (stale ? " (stale)" : ""),
                  stale ? Level::kError : Level::kPlain}});
    auto state = [&](const char* dev, const std::string& v) {
      return Seg{v, stale ? Level::kDim : device_level(dev, v)};
    };
    L.push_back(
        {{"  sick   "},
         state("sick", st.sick_state),
         {"  " + (st.sick_baud ? std::to_string(st.sick_baud) + " Bd" : std::string("baud ?")) +
          "  " + fmt("%.1f", st.scan_rate_hz) + " Hz  latency " +
          fmt("%.1f", st.telegram_latency_us / 1000.0) + " ms  scans " +
          std::to_string(st.scans_published)}});
    L.push_back({{"  tilt   "},
                 state("tilt", st.tilt_state),
                 {"  " + fmt("%.1f", st.tilt_rate_hz) + " Hz  readings " +
                  std::to_string(st.tilt_readings) + "  sweeps " + std::to_string(st.sweeps)}});
    L.push_back({{"  camera "},
                 state("camera", st.camera_state),
                 {"  frames " + std::to_string(st.frames_captured) + " captured, " +
                  std::to_string(st.frames_published) + " published"}});
    for (const char* dev : {"sick", "tilt", "camera"}) {
      Line f{{std::string(dev == std::string("sick") ? "  faults " : "         ") + dev + ": "}};
      for (const auto& c : fault_counters())
        if (c.device == std::string_view(dev)) counter(f, s, c.key, c.label, st.*c.field);
      if (dev == std::string("camera"))
        f.push_back({"eeprom writes " + std::to_string(st.eeprom_writes)});
      L.push_back(f);
    }
    L.push_back({{"  last error: "},
                 {st.last_error.empty() ? "none" : st.last_error,
                  st.last_error.empty() ? Level::kDim : Level::kPlain}});
  } else {
    L.push_back({{"DAEMON no LASERCAMD_STATUS yet", Level::kDim}});
  }

  const auto& p = s.sweep;
  if (p.known) {
    constexpr int kBar = 16;
    const int filled = static_cast<int>(std::lround(p.fraction * kBar));
    const std::string bar = "[" + std::string(static_cast<std::size_t>(filled), '#') +
                            std::string(static_cast<std::size_t>(kBar - filled), '-') + "]";
    std::string what = p.moving ? (p.velocity_rad_s > 0 ? "rising " : "falling") : "waiting";
    L.push_back({{"SWEEP " + (p.sweep_id >= 0 ? std::to_string(p.sweep_id) : std::string("-")) +
                  " " + bar + " " + left_pad(fmt("%.0f", 100.0 * p.fraction), 3) + " % " + what +
                  " " + fmt("%+.1f", p.tilt_rad * 180.0 / M_PI) + " deg " +
                  std::to_string(p.scans) + " scans " + fmt("%.1f", p.elapsed_s) + " s"}});
  } else {
    L.push_back({{"SWEEP no TILT_STATE and LASERCAM_RIG yet", Level::kDim}});
  }
  if (p.last_closed >= 0)
    L.push_back(
        {{"  last closed: sweep " + std::to_string(p.last_closed) + ", " +
          fmt("%.2f", p.last_duration_s) + " s, " + std::to_string(p.last_nscans) + " scans"}});
  if (s.image_age_s)
    L.push_back({{"IMAGE  "},
                 {fmt("%.1f", *s.image_age_s) + " s old", Level::kPlain},
                 {"  " + s.image_note}});
  else
    L.push_back({{"IMAGE  none yet", Level::kDim}});
  if (s.disk) {
    const auto& d = *s.disk;
    if (!d.error.empty()) {
      L.push_back({{"DISK   " + d.dir + ": " + d.error, Level::kWarn}});
    } else {
      L.push_back({{"DISK   " + d.dir + "  " + fmt("%.0f", d.free_mb) + " MB free of " +
                    fmt("%.0f", d.total_mb)}});
      if (!d.newest_log.empty())
        L.push_back({{"  newest " + d.newest_log + "  " + fmt("%.1f", d.newest_log_mb) +
                      " MB, written " + fmt("%.1f", d.newest_log_age_s) + " s ago"}});
    }
  }
  return L;
}

}  // namespace

std::vector<std::string> draw_top_view(const std::vector<Eigen::Vector3f>& xyz, int cols, int rows,
                                       bool ascii) {
  std::vector<std::string> out;
  if (cols < 4 || rows < 4) return out;
  if (xyz.empty()) {
    out.emplace_back("top view: no points");
    return out;
  }
  // The height band: without the floor and the ceiling (the lowest and highest 2 % of the
  // points, 15 cm in from them), the walls and objects stand out as lines.
  std::vector<float> z(xyz.size());
  for (std::size_t i = 0; i < xyz.size(); ++i) z[i] = xyz[i].z();
  double z_lo = percentile(z, 0.02), z_hi = percentile(z, 0.98);
  if (z_hi - z_lo > 0.6) {
    z_lo += 0.15;
    z_hi -= 0.15;
  }
  std::vector<float> xs, ys;
  for (const auto& q : xyz) {
    if (q.z() < z_lo || q.z() > z_hi) continue;
    xs.push_back(q.x());
    ys.push_back(q.y());
  }
  if (xs.empty()) {
    out.emplace_back("top view: no points in the height band");
    return out;
  }
  // The extent: 1 % to 99 % of the points and the robot, 5 % margin.
  double x0 = std::min(0.0, percentile(xs, 0.01)), x1 = std::max(0.0, percentile(xs, 0.99));
  double y0 = std::min(0.0, percentile(ys, 0.01)), y1 = std::max(0.0, percentile(ys, 0.99));
  const double mx = 0.05 * (x1 - x0) + 0.1, my = 0.05 * (y1 - y0) + 0.1;
  x0 -= mx;
  x1 += mx;
  y0 -= my;
  y1 += my;
  const int cell_rows = rows - 2;  // two lines of caption
  // A braille dot is about square on a terminal (cells are ~1:2, 2 x 4 dots); a cell in the
  // ASCII view is counted as 1 x 2 units for the same reason.
  const int W = ascii ? cols : cols * 2, H = ascii ? cell_rows : cell_rows * 4;
  const double unit_w = ascii ? 2.0 : 1.0;  // height units per horizontal step
  const double s = std::max((x1 - x0) / H, (y1 - y0) / (W / unit_w));  // metres per vertical step
  const double xc = 0.5 * (x0 + x1), yc = 0.5 * (y0 + y1);
  auto to_grid = [&](double x, double y, int& u, int& v) {
    u = static_cast<int>(std::floor(W / 2.0 + (yc - y) / (s * unit_w)));  // y left
    v = static_cast<int>(std::floor(H / 2.0 + (xc - x) / s));             // x up
    return u >= 0 && u < W && v >= 0 && v < H;
  };
  std::vector<int> count(static_cast<std::size_t>(W * H), 0);
  for (std::size_t i = 0; i < xs.size(); ++i) {
    int u, v;
    if (to_grid(xs[i], ys[i], u, v)) ++count[static_cast<std::size_t>(v * W + u)];
  }
  // Two lines of caption: the axes and scale, the extent.
  char caption[160];
  std::snprintf(caption, sizeof caption, "x up, y left, %.2f m a line, robot ^",
                ascii ? s : s * 4.0);
  out.push_back(clip(caption, cols));
  std::snprintf(caption, sizeof caption, "x %.1f..%.1f y %.1f..%.1f z %.1f..%.1f m", xc - H * s / 2,
                xc + H * s / 2, yc - W * s * unit_w / 2, yc + W * s * unit_w / 2, z_lo, z_hi);
  out.push_back(clip(caption, cols));
  int ru = -1, rv = -1;
  const bool robot = to_grid(0.0, 0.0, ru, rv);
  const int rc = ascii ? ru : ru / 2, rr = ascii ? rv : rv / 4;
  int max_count = 1;
  for (int c : count) max_count = std::max(max_count, c);
  for (int r = 0; r < cell_rows; ++r) {
    std::string line;
    for (int c = 0; c < cols; ++c) {
      if (robot && r == rr && c == rc) {
        line += '^';
        continue;
      }
      if (ascii) {
        const int n = count[static_cast<std::size_t>(r * W + c)];
        static const char kShades[] = " .:+#";
        const int k =
            n == 0 ? 0 : 1 + static_cast<int>(3.0 * std::log1p(n) / std::log1p(max_count) + 0.5);
        line += kShades[std::min(k, 4)];
      } else {
        unsigned bits = 0;
        for (int dy = 0; dy < 4; ++dy)
          for (int dx = 0; dx < 2; ++dx)
            if (count[static_cast<std::size_t>((r * 4 + dy) * W + c * 2 + dx)] > 0)
              bits |= kBrailleBit[dy][dx];
        line += braille(bits);
      }
    }
    out.push_back(line);
  }
  return out;
}

std::string render_frame(const Snapshot& s, const TopView& top, const FrameOptions& o) {
  const int cols = std::max(20, o.cols), rows = std::max(5, o.rows);
  // Wide terminals: the top view on the right of the text; narrow ones: below it.
  constexpr int kLeft = 74;
  const bool side = cols >= kLeft + 30;
  const int body_rows = rows - 1;  // the footer
  std::vector<Line> L = left_panel(s, o, side ? 10 : 6);
  if (static_cast<int>(L.size()) > body_rows) L.resize(static_cast<std::size_t>(body_rows));

  std::vector<std::string> R;
  const int right_cols = side ? cols - kLeft - 1 : cols;
  const int right_rows = side ? body_rows : body_rows - static_cast<int>(L.size());
  if (right_rows >= 2) {
    if (top.sweep_id < 0) {
      R.push_back(clip(top.problem.empty() ? "top view: waiting for a sweep to close"
                                           : "top view: " + top.problem,
                       right_cols));
    } else {
      R.push_back(clip("top view of sweep " + std::to_string(top.sweep_id) + ", " +
                           std::to_string(top.points) + " points, " + fmt("%.0f", top.assemble_ms) +
                           " ms",
                       right_cols));
      if (!top.problem.empty()) R.push_back(clip(top.problem, right_cols));
      auto view =
          draw_top_view(top.xyz_base, right_cols, right_rows - static_cast<int>(R.size()), o.ascii);
      R.insert(R.end(), view.begin(), view.end());
    }
  }

  std::vector<std::string> lines;
  if (side) {
    for (int i = 0; i < body_rows; ++i) {
      const bool has_l = i < static_cast<int>(L.size()), has_r = i < static_cast<int>(R.size());
      if (!has_l && !has_r) break;
      std::string line =
          has_l ? emit(L[static_cast<std::size_t>(i)], kLeft, o.colour, has_r ? kLeft : 0)
                : std::string(has_r ? kLeft : 0, ' ');
      if (has_r) line += " " + R[static_cast<std::size_t>(i)];
      lines.push_back(line);
    }
  } else {
    for (const auto& l : L) lines.push_back(emit(l, cols, o.colour));
    for (const auto& r : R) lines.push_back(r);
  }
  Line footer{{"cpu " + fmt("%.1f", o.cpu_percent) + " % of a core  refresh " +
                   fmt("%.1f", o.refresh_s) + " s  frame " + std::to_string(o.frame) +
                   "  Ctrl-C quits",
               Level::kDim}};
  lines.push_back(emit(footer, cols, o.colour));

  std::string out;
  if (o.cursor_home) out += "\x1b[H";
  for (std::size_t i = 0; i < lines.size(); ++i) {
    out += lines[i];
    if (o.cursor_home) out += "\x1b[K";
    if (i + 1 < lines.size()) out += o.cursor_home ? "\r\n" : "\n";
  }
  out += o.cursor_home ? "\x1b[J" : "\n";
  return out;
}

}  // namespace lasercam::ws::watch

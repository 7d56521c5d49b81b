// `lasercam watch`: a live terminal view of the robot while it records. The edges live here
// (LCM, the terminal, signals, the clock, statvfs, getrusage); what is shown is ws/watch.hpp.
#include <fcntl.h>
#include <sys/ioctl.h>
#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <span>

#include "commands.hpp"
#include "lasercam/clock.hpp"
#include "lasercam/ws/watch.hpp"

namespace lasercam::app {
namespace {

namespace watch = ws::watch;

struct Options {
  std::string url;
  double once_s = 0.0;
  bool no_colour = false;
  bool ascii = false;
  double refresh_s = 0.5;
  std::vector<std::string> expect;
  std::string log_dir;
  double disk_floor_mb = 2048.0;  // lasercam-logger-run's LASERCAM_LOG_FREE_FLOOR_MB default
  watch::Config cfg;
} opts;

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

void on_message(const lcm::ReceiveBuffer* rbuf, const std::string& channel, watch::Monitor* m) {
  m->on_message(channel, {static_cast<const std::uint8_t*>(rbuf->data), rbuf->data_size},
                lasercam::monotonic_us());
}

double cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// The terminal's size: the ioctl on stdout, else $COLUMNS / $LINES, else 120 x 40.
void terminal_size(int& cols, int& rows) {
  winsize ws{};
  if (ioctl(STDOUT_FILENO, TIOCGWINSZ, &ws) == 0 && ws.ws_col > 0 && ws.ws_row > 0) {
    cols = ws.ws_col;
    rows = ws.ws_row;
    return;
  }
  const char* c = std::getenv("COLUMNS");
  const char* l = std::getenv("LINES");
  cols = c ? std::max(20, std::atoi(c)) : 120;
  rows = l ? std::max(5, std::atoi(l)) : 40;
}

// The logger's disk: free space of the file system holding dir (statvfs) and the newest
// lcm-logger file in it (lasercam-logger writes lasercam-*.lcmlog, split into .lcmlog.NN).
watch::DiskState measure_disk(const std::string& dir) {
  watch::DiskState d;
  d.dir = dir;
  struct statvfs v {};
  if (statvfs(dir.c_str(), &v) != 0) {
    d.error = std::string("statvfs: ") + std::strerror(errno);
    return d;
  }
  d.free_mb = static_cast<double>(v.f_bavail) * static_cast<double>(v.f_frsize) / (1024.0 * 1024.0);
  d.total_mb =
      static_cast<double>(v.f_blocks) * static_cast<double>(v.f_frsize) / (1024.0 * 1024.0);
  std::error_code ec;
  std::filesystem::file_time_type newest{};
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec) || e.path().filename().string().find(".lcmlog") == std::string::npos)
      continue;
    const auto t = e.last_write_time(ec);
    if (ec) continue;
    if (d.newest_log.empty() || t > newest) {
      newest = t;
      d.newest_log = e.path().filename().string();
      d.newest_log_mb = static_cast<double>(e.file_size(ec)) / (1024.0 * 1024.0);
    }
  }
  if (!d.newest_log.empty())
    d.newest_log_age_s =
        std::chrono::duration<double>(std::filesystem::file_time_type::clock::now() - newest)
            .count();
  return d;
}

std::string wall_clock() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%H:%M:%S", &tm);
  return b;
}

// Puts the terminal into a full-screen view (alternate screen, no cursor) and back.
class Screen {
 public:
  explicit Screen(bool live) : live_(live) {
    if (live_) put("\x1b[?1049h\x1b[?25l\x1b[2J");
  }
  ~Screen() {
    if (live_) put("\x1b[0m\x1b[?25h\x1b[?1049l");
  }
  Screen(const Screen&) = delete;
  Screen& operator=(const Screen&) = delete;
  static void put(const std::string& s) {
    std::fwrite(s.data(), 1, s.size(), stdout);
    std::fflush(stdout);
  }

 private:
  bool live_;
};

int run(const GlobalOptions&) {
  watch::Config cfg = opts.cfg;
  for (const auto& e : opts.expect) {
    const auto eq = e.find('=');
    char* end = nullptr;
    const double hz = eq == std::string::npos ? 0.0 : std::strtod(e.c_str() + eq + 1, &end);
    if (eq == std::string::npos || eq == 0 || end == e.c_str() + eq + 1 || *end != '\0' ||
        !(hz >= 0.0))
      throw CommandError(exit_code::kUsage,
                         "--expect " + e + ": want CHANNEL=HZ, e.g. ODOMETRY=20");
    cfg.expected_hz[e.substr(0, eq)] = hz;
  }
  if (!opts.log_dir.empty()) cfg.disk_floor_mb = opts.disk_floor_mb;
  if (opts.refresh_s < 0.05 || opts.refresh_s > 10.0)
    throw CommandError(exit_code::kUsage, "--refresh: between 0.05 and 10 s");

  lcm::LCM lcm(opts.url);
  if (!lcm.good())
    throw CommandError(exit_code::kFailure,
                       "cannot open LCM at '" +
                           (opts.url.empty() ? std::string("default URL") : opts.url) +
                           "' (multicast route? see docs/robot-guide.md)");
  watch::Monitor monitor(cfg);
  lcm.subscribeFunction(".*", &on_message, &monitor);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const bool once = opts.once_s > 0.0;
  const bool live = !once && isatty(STDOUT_FILENO);
  // Colour on a terminal only (a pipe or a file gets plain text), and never with $NO_COLOR.
  const bool colour =
      !opts.no_colour && isatty(STDOUT_FILENO) && std::getenv("NO_COLOR") == nullptr;
  Screen screen(live);

  const auto period_us = static_cast<std::int64_t>(opts.refresh_s * 1e6);
  const std::int64_t start_us = lasercam::monotonic_us();
  const std::int64_t end_us = once ? start_us + static_cast<std::int64_t>(opts.once_s * 1e6) : 0;
  std::int64_t next_us = start_us + period_us;
  std::int64_t next_disk_us = start_us;
  std::int64_t frame = 0;
  // The watcher's CPU share over the last 10 s: (monotonic us, CPU s) samples.
  std::deque<std::pair<std::int64_t, double>> cpu{{start_us, cpu_seconds()}};
  int last_cols = 0, last_rows = 0;
  bool error_shown = false;
  monitor.update(start_us);

  while (!g_stop) {
    std::int64_t now = lasercam::monotonic_us();
    const std::int64_t deadline = once ? end_us : next_us;
    if (now < deadline) {
      // Waits for one message or the deadline: no busy loop (a signal ends the wait too).
      const int ms = static_cast<int>((deadline - now + 999) / 1000);
      if (lcm.handleTimeout(ms) < 0 && !g_stop)
        throw CommandError(exit_code::kFailure, "LCM: receiving failed");
      continue;
    }
    if (opts.log_dir.size() && now >= next_disk_us) {
      monitor.set_disk(measure_disk(opts.log_dir));
      next_disk_us = now + 2'000'000;
    }
    monitor.update(now);
    cpu.emplace_back(now, cpu_seconds());
    while (cpu.size() > 2 && cpu[1].first < now - 10'000'000) cpu.pop_front();
    const double wall = (cpu.back().first - cpu.front().first) * 1e-6;
    watch::FrameOptions fo;
    terminal_size(fo.cols, fo.rows);
    fo.colour = colour;
    fo.ascii = opts.ascii;
    fo.cursor_home = live;
    fo.url = opts.url;
    fo.cpu_percent = wall > 0 ? 100.0 * (cpu.back().second - cpu.front().second) / wall : 0.0;
    fo.frame = ++frame;
    fo.refresh_s = opts.refresh_s;
    fo.clock = wall_clock();
    const auto snap = monitor.snapshot(now);
    error_shown =
        std::any_of(snap.warnings.begin(), snap.warnings.end(),
                    [](const watch::Warning& w) { return w.level == watch::Level::kError; });
    if (live && (fo.cols != last_cols || fo.rows != last_rows)) Screen::put("\x1b[2J");
    last_cols = fo.cols;
    last_rows = fo.rows;
    Screen::put(watch::render_frame(snap, monitor.top_view(), fo));
    if (once) break;
    next_us += period_us;
    if (next_us <= now) next_us = now + period_us;  // late (a slow terminal): skip frames
  }
  // --once is a health check too: 1 when the frame shows an error (red) warning.
  return once && error_shown ? exit_code::kFailure : exit_code::kOk;
}

const Registration reg{{
    "watch",
    "Live terminal view of the robot while it records: channel rates, daemon states and fault "
    "counters, sweep progress, warnings, a top view of the last sweep",
    [](CLI::App& c) {
      c.add_option("--url", opts.url,
                   "LCM URL (default: LCM's, $LCM_DEFAULT_URL or udpm://239.255.76.67:7667)");
      c.add_option("--once", opts.once_s,
                   "Listen this many seconds, print one frame and exit (1 if it shows an error)")
          ->check(CLI::PositiveNumber);
      c.add_flag("--no-colour,--no-color", opts.no_colour,
                 "No ANSI colours (none either when stdout is no terminal or $NO_COLOR is set)");
      c.add_flag("--ascii", opts.ascii,
                 "Draw the top view with ASCII characters instead of braille dots");
      c.add_option("--refresh", opts.refresh_s, "Seconds between frames")->capture_default_str();
      c.add_option("--expect", opts.expect,
                   "CHANNEL=HZ: an expected rate (repeatable), e.g. ODOMETRY=20");
      c.add_option("--tilt-hz", opts.cfg.tilt_hz,
                   "Expected TILT_STATE rate: the daemon's [powercube] poll_hz")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      c.add_option("--status-hz", opts.cfg.status_hz,
                   "Expected LASERCAMD_STATUS and LASERCAM_RIG rate: 1 / [daemon] status_period_s")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      c.add_option("--lost-after", opts.cfg.lost_after_s,
                   "Seconds of silence on an expected channel that make it lost")
          ->capture_default_str()
          ->check(CLI::PositiveNumber);
      c.add_option("--log-dir", opts.log_dir,
                   "The logger's folder: watch its free space and newest log (statvfs)")
          ->check(CLI::ExistingDirectory);
      c.add_option("--disk-floor-mb", opts.disk_floor_mb,
                   "The logger's free-space floor (LASERCAM_LOG_FREE_FLOOR_MB): red below it, "
                   "yellow below twice it")
          ->capture_default_str()
          ->check(CLI::NonNegativeNumber);
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

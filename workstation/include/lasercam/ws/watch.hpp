// `lasercam watch`'s core: what the live view of a recording robot knows and shows, kept
// apart from LCM, the terminal and the clock (the command feeds it messages with their
// receive times and asks it for frames), so that tests drive it with synthetic messages on a
// fake clock.
//
// What it tracks, from the messages alone:
//  - every channel's rate over a sliding window, against its expected rate: LASER_SCAN
//    75 Hz / interlace (the mirror's limit; the interlace from LASERCAM_RIG's resolution),
//    TILT_STATE the daemon's poll rate (Config::tilt_hz: [powercube] poll_hz, not published),
//    LASERCAMD_STATUS and LASERCAM_RIG 1 / [daemon] status_period_s, CAMERA_IMAGE one per
//    sweep (the measured SWEEP rate), SWEEP none (its period follows the tilt speed, which is
//    not published: only its silence counts); --expect overrides any of them;
//  - message sequence gaps (seq of LASER_SCAN, TILT_STATE, CAMERA_IMAGE), undecodable messages;
//  - the daemon's device states and fault counters (LASERCAMD_STATUS), with each counter's
//    growth over the last Config::counter_window_s;
//  - the current sweep's progress: the last TILT_STATE against the rig's nodding limits;
//  - the last image's age; the last completed sweep, assembled with assemble_sweep from the
//    buffered LASER_SCAN and TILT_STATE messages when its SWEEP message arrives, as a top
//    view (x forward up the screen, y to the left);
//  - optionally the logger's disk (the logger publishes nothing: the command reads statvfs
//    of --log-dir and passes it in as DiskState).
// Warnings: an error (red) when an expected channel is silent for more than
// Config::lost_after_s (the per-sweep channels: two sweep periods), a device state that is
// no state of work (absent, stalled, recovering), the disk under the logger's free floor;
// a warning (yellow) when a rate is below Config::low_rate_fraction of the expected one, a
// device in a transitional state (probing, homing, ...), a fault counter that grew, a sweep
// closed without an image, the disk under twice the floor, gaps in a sequence.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "lasercam/laser_scan_t.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::ws::watch {

enum class Level { kPlain, kGood, kDim, kWarn, kError };

// A device state of LASERCAMD_STATUS ("sick", "tilt" or "camera"): the one the daemon works
// in (kGood), states on the way there (kWarn: probing, homing, ...), states where the device
// gives nothing (kError: absent, stalled, recovering), no device configured (kDim: camera
// "none"). State names from daemon/src (state_name(), camera_state()).
Level device_level(const std::string& device, const std::string& state);

// The daemon's fault counters in status_t, by device: one table for the warnings and the
// screen. key ("sick crc_errors") names the counter in Snapshot::counter_growth and warnings.
struct FaultCounter {
  const char* key;
  const char* device;  // "sick", "tilt", "camera"
  const char* label;   // short, for the screen
  std::int64_t lasercam::status_t::*field;
};
std::span<const FaultCounter> fault_counters();

struct Config {
  double rate_window_s = 2.0;      // rates are measured over this (longer for slow channels)
  double lost_after_s = 2.0;       // an expected channel silent this long: error
  double low_rate_fraction = 0.8;  // a rate below this share of the expected one: warning
  double tilt_hz = 50.0;           // the daemon's [powercube] poll_hz
  double status_hz = 1.0;          // 1 / the daemon's [daemon] status_period_s
  std::map<std::string, double> expected_hz;  // per channel, overrides the above
  double counter_window_s = 10.0;             // a fault counter that grew within this: warning
  double history_s = 30.0;                    // scans and tilt readings kept for the sweep assembly
  std::optional<double> disk_floor_mb;        // the logger's free floor (only with a DiskState)
};

// The logger's disk, as the command measured it (statvfs of --log-dir, newest log file).
struct DiskState {
  std::string dir;
  std::string error;  // non-empty: could not be measured (the message says why)
  double free_mb = 0.0;
  double total_mb = 0.0;
  std::string newest_log;  // newest *.lcmlog* file in dir, "" if none
  double newest_log_mb = 0.0;
  double newest_log_age_s = 0.0;  // since its last modification
};

struct ChannelRow {
  std::string name;
  double rate_hz = 0.0;
  std::optional<double> expected_hz;  // none: no expectation (or not known yet)
  std::string expected_note;          // e.g. "1/sweep", "" when expected_hz says it
  double age_s = 0.0;                 // since the last message
  std::uint64_t count = 0;
  std::uint64_t bytes = 0;
  std::uint64_t gaps = 0;  // messages missing from the sequence numbers
  std::uint64_t undecodable = 0;
  Level level = Level::kPlain;
};

struct Warning {
  Level level = Level::kWarn;  // kWarn or kError
  std::string text;
};

struct SweepProgress {
  bool known = false;     // a tilt reading and a rig are there
  int sweep_id = -1;      // the sweep in progress (TILT_STATE sweep_id)
  bool moving = false;    // false: waiting at a limit
  double fraction = 0.0;  // of the way from the start limit to the end limit, 0..1
  double tilt_rad = 0.0;
  double velocity_rad_s = 0.0;
  int scans = 0;           // LASER_SCAN messages of this sweep so far
  double elapsed_s = 0.0;  // since the sweep's first scan
  int last_closed = -1;    // the last SWEEP's id
  double last_duration_s = 0.0;
  int last_nscans = 0;
};

// The last completed sweep that could be drawn, seen from above: base-frame points.
struct TopView {
  int sweep_id = -1;  // -1: none yet
  std::vector<Eigen::Vector3f> xyz_base;
  std::size_t points = 0;
  std::string problem;  // a later sweep could not be drawn (which, why); "" otherwise
  double assemble_ms = 0.0;
};

struct Snapshot {
  std::vector<ChannelRow> channels;  // the expected ones first, then the others by name
  std::optional<lasercam::status_t> status;
  double status_age_s = 0.0;
  std::map<std::string, std::int64_t> counter_growth;  // status counter -> growth in window
  SweepProgress sweep;
  std::optional<double> image_age_s;
  std::string image_note;  // "640x480 MJPG 45 kB seq 12 sweep 3"
  std::optional<DiskState> disk;
  std::vector<Warning> warnings;
  std::int64_t messages = 0;
};

class Monitor {
 public:
  explicit Monitor(Config config);

  // One message as received: its channel, bytes and the receive time (any monotonic clock,
  // microseconds). Known channels are decoded; the rest are only counted.
  void on_message(std::string_view channel, std::span<const std::uint8_t> data,
                  std::int64_t now_us);
  // Heavy work deferred from on_message: assembles a sweep that was closed since the last
  // call. Called once per frame.
  void update(std::int64_t now_us);
  void set_disk(std::optional<DiskState> disk) { disk_ = std::move(disk); }

  [[nodiscard]] Snapshot snapshot(std::int64_t now_us) const;
  [[nodiscard]] const TopView& top_view() const { return top_; }
  [[nodiscard]] const std::optional<Rig>& rig() const { return rig_; }

 private:
  struct Channel {
    std::deque<std::int64_t> times;  // receive times within the longest window
    std::int64_t first_us = 0, last_us = 0;
    std::uint64_t count = 0, bytes = 0, gaps = 0, undecodable = 0;
    std::int64_t last_seq = -1;
  };
  void sequence(Channel& c, std::int64_t seq);
  [[nodiscard]] std::optional<double> expected(const std::string& name, std::string& note) const;
  [[nodiscard]] double window_s(const std::string& name) const;
  [[nodiscard]] double lost_after_s(const std::string& name) const;
  [[nodiscard]] std::optional<double> sweep_period_s() const;
  void prune(std::int64_t now_us);

  Config cfg_;
  std::map<std::string, Channel, std::less<>> channels_;
  std::optional<Rig> rig_;
  std::optional<lasercam::rig_t> rig_msg_;
  std::deque<std::pair<std::int64_t, lasercam::status_t>> statuses_;  // receive time, status
  std::deque<lasercam::laser_scan_t> scans_;
  std::deque<lasercam::tilt_state_t> tilts_;
  std::deque<lasercam::sweep_t> closed_;      // the last few SWEEP messages
  std::optional<lasercam::sweep_t> pending_;  // closed, not assembled yet
  std::int64_t start_us_ = -1;                // the first message or update
  int interlace_ = 0;                         // of the last scan
  int scan_sweep_ = -2;  // sweep id of the last scan, its scans so far, the first's time
  int scan_sweep_count_ = 0;
  std::int64_t scan_sweep_first_us_ = 0;
  std::int64_t image_us_ = 0;
  std::string image_note_;
  std::int64_t messages_ = 0;
  std::optional<DiskState> disk_;
  TopView top_;
};

// The top view drawn into cols x rows character cells, x (forward) up, y (left) to the left,
// the robot at its place ('^'). Braille dots (2 x 4 per cell, U+2800..U+28FF) or, with
// ascii, one character per cell by point density (" .:+#"). Points outside the height band
// the floor and ceiling leave (see watch_screen.cpp) are left out. The first two lines are a
// caption (axes and scale, extent).
std::vector<std::string> draw_top_view(const std::vector<Eigen::Vector3f>& xyz_base, int cols,
                                       int rows, bool ascii);

struct FrameOptions {
  int cols = 120, rows = 40;
  bool colour = true;
  bool ascii = false;        // no braille in the top view
  bool cursor_home = true;   // ANSI cursor home + clear-to-end (a live screen); false: plain lines
  std::string url;           // shown in the title
  double cpu_percent = 0.0;  // the watcher's own CPU share, shown in the footer
  std::int64_t frame = 0;
  double refresh_s = 0.5;
  std::string clock;  // wall-clock time shown in the title
};

// One screen: channels, devices and counters, sweep progress, image age, disk, warnings, the
// top view (to the right when the terminal is wide enough, else below), a footer. Every
// line fits `cols` (counted in characters), at most `rows` lines.
std::string render_frame(const Snapshot& s, const TopView& top, const FrameOptions& o);

}  // namespace lasercam::ws::watch

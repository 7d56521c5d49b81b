// The session layer: what every `lasercam` command that reads a log would otherwise repeat,
// written once, between the pure stages (sweeps, colour, calibration) and the commands
// (app/cmd_*.cpp, which keep their options, progress and printing).
//
//   open_session      the rig (a --rig TOML, or the log's own LASERCAM_RIG), the log, its sweeps
//   decode_rgb        a sweep's (or a file's) image, decoded once into the one RGB image type
//                     (lasercam/ws/image_io.hpp, the images' I/O edge)
//   colour_cloud      a cloud coloured with a calibration: one dispatch on CalibrationMethod
//   colour_sweep      a sweep of a session coloured from its own image
//   summarise_log     what a log holds: channels and rates, sequence and time gaps, sweeps
//
// Errors name the file (log, rig TOML, image, calibration) or the sweep they concern.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/image.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::ws {

// ---- A log and its sweeps ----------------------------------------------------------------

struct SessionOptions {
  // A rig TOML (--rig) that overrides the log's LASERCAM_RIG; empty: sweeps.rig when set,
  // else the log's own rig.
  std::string rig_path;
  LogReadOptions read;
  SweepOptions sweeps;
  // Called once the log is read, before the sweeps are assembled (for the caller's stage
  // clock, progress bars and the log's problems).
  std::function<void(const Log&)> before_assembly;
};

struct Session {
  Log log;
  SweepSet sweeps;
};

// Reads the rig TOML (when given, first: a bad --rig fails before a long read), the log, and
// assembles its sweeps. Errors name the rig TOML or the log (ws::read_log, assemble_sweeps);
// a session holds at least one sweep (assemble_sweeps fails when none can be assembled).
Result<Session> open_session(const std::string& log_path, const SessionOptions& options = {});

// ---- Colour with a calibration ------------------------------------------------------------

// A cloud in the arm frame coloured from an image with a calibration:
//  - kPnp, kTruth: the camera model and T_camera_arm (ws::colorize); the image must be the
//    size the calibration's camera is for, else the error
//    "WHAT: image is WxH but CALIB_NAME is for W'xH'";
//  - kHomography: the paper's mapping (ws::colorize_homography) from the laser's virtual
//    image, whose centre is laser_origin_arm; a calibration without its homography is the
//    error "CALIB_NAME: method homography without a homography".
// calib_name (the calibration's file) and what (the image or sweep) go into the messages.
Result<ColourResult> colour_cloud(const Cloud& cloud_arm, const RgbImage& image,
                                  const Calibration& calibration, const std::string& calib_name,
                                  const ColourOptions& options,
                                  const Eigen::Vector3d& laser_origin_arm, const std::string& what);

struct SweepColour {
  bool has_image = false;  // the sweep has an image at its reference tilt
  // Set when the sweep was coloured; otherwise `skipped` says why: "no image" (none at the
  // reference tilt), or why its image could not be decoded.
  std::optional<ColourResult> coloured;
  std::string skipped;
};

// Sweep `index` of `sweeps` coloured from its own image in the arm frame at the image's tilt
// (options.capture is replaced). Its capture is `index`, the sweep's place among the log's
// assembled sweeps (0, 1, ...), in `colorize` as in `map`: a dense number, which
// estimate_gains indexes by, and one that fits Cloud::capture's 16 bits whatever the daemon's
// sweep ids are. A sweep without an image or with an undecodable one is skipped (the reason
// in SweepColour); a calibration that does not fit the image is an error (colour_cloud's),
// since it fits none of the log's images.
Result<SweepColour> colour_sweep(const SweepSet& sweeps, std::size_t index,
                                 const Calibration& calibration, const std::string& calib_name,
                                 ColourOptions options = {});

// ---- What a log holds -------------------------------------------------------------------

struct SequenceGaps {
  std::uint64_t gaps = 0;     // places where the numbers jump
  std::uint64_t missing = 0;  // numbers absent
  std::uint64_t resets = 0;   // numbers going back (a daemon restart)
  std::vector<std::pair<std::int64_t, std::int64_t>> first;  // the first 5 missing ranges
};
SequenceGaps sequence_gaps(const std::vector<std::int64_t>& seq);

struct TimeGaps {
  double median_s = 0.0;    // median interval between consecutive messages
  std::uint64_t count = 0;  // intervals longer than 3x the median (and 1 ms)
  double longest_s = 0.0;
  std::int64_t longest_at = 0;  // utime where the longest interval starts
};
// Over the message times (any order); empty below 3 times.
TimeGaps time_gaps(std::vector<std::int64_t> utimes);

// Messages per second over a channel's span of event timestamps (0 below 2 messages).
double channel_rate_hz(const ChannelStats& stats);

// A sweep as the log's messages describe it (not assembled).
struct LogSweep {
  int id = 0;
  std::uint64_t scans = 0;               // LASER_SCAN messages with its id
  double tilt_lo = 1e9, tilt_hi = -1e9;  // of those scans' mid tilts (rad)
  std::int64_t first_scan_utime = 0, last_scan_utime = 0;
  bool image = false;                       // a CAMERA_IMAGE with its id
  std::optional<lasercam::sweep_t> closed;  // the SWEEP message that closed it
  // Start and end: the SWEEP message's, else its first and last scans'.
  [[nodiscard]] std::int64_t start_utime() const {
    return closed ? closed->start_utime : first_scan_utime;
  }
  [[nodiscard]] std::int64_t end_utime() const {
    return closed ? closed->end_utime : last_scan_utime;
  }
};

struct LogSummary {
  std::int64_t t0 = 0;  // the first event's timestamp: times below are relative to it
  std::map<std::string, SequenceGaps> sequence;  // LASER_SCAN, TILT_STATE, CAMERA_IMAGE
  std::map<std::string, TimeGaps> time;          // LASER_SCAN, TILT_STATE
  std::vector<LogSweep> sweeps;                  // by id
  std::uint64_t scans_outside_sweeps = 0;        // sweep id -1
  std::vector<std::string> missing_channels;     // lasercam channels absent from the log

  [[nodiscard]] double seconds(std::int64_t utime) const {
    return 1e-6 * static_cast<double>(utime - t0);
  }
};

LogSummary summarise_log(const Log& log);

}  // namespace lasercam::ws

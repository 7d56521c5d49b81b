// Sweep assembly: the scans of one pass of the tilt unit, rebuilt as a 3D cloud in the arm
// frame.
//
// For beam j of a scan (laser_scan_t): its time is the scan's first-beam time plus
//   (j % interlace) * revolution_s + (j / interlace) * beam_dt_s,
// its tilt phi_j is interpolated linearly from TILT_STATE at that time and corrected for the
// tilt unit's encoder offset and backlash (Rig::arm_angle, with the direction of the unit's
// last motion from the readings), and its point is
//   p_arm(phi_ref) = R(axis, phi_j - phi_ref) * T_arm_laser * (r cos a_j, r sin a_j, 0)
// i.e. the point in the base frame (T_base_arm(phi_j) * T_arm_laser * p_laser) seen from the
// arm at the reference tilt phi_ref: the tilt of the sweep's image (the camera is on the arm,
// so the image colours the sweep in that frame), or the sweep's start tilt without an image.
//
// Beams with a range code (invalid, dazzle, no return, ...) are dropped and counted. The
// mixed-pixel filter works on the grid (row = scan index in the sweep, col = beam index):
// a point whose range lies between its two neighbours' along a grid line, away from what
// each side's surface predicts (its neighbour plus that side's slope), is a blend of two
// surfaces seen along the beam, and is removed.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/rig_message.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/log.hpp"

namespace lasercam::ws {

struct SweepImage {
  std::vector<std::uint8_t> data;  // encoded frame (JPEG when pixelformat is 'MJPG')
  std::int32_t pixelformat = 0;    // V4L2 FOURCC
  int width = 0;
  int height = 0;
  std::int64_t utime = 0;          // middle of the exposure
  double tilt_rad = 0.0;           // tilt at utime (the daemon's reading)
  std::int64_t seq = 0;

  [[nodiscard]] bool is_jpeg() const { return pixelformat == 0x47504A4D; }
};

struct SweepStats {
  std::uint64_t scans = 0;          // scans assembled
  std::uint64_t missing_scans = 0;  // scan numbers (seq) absent inside the sweep
  std::uint64_t bad_scans = 0;      // scan messages with impossible geometry, ignored
  std::uint64_t beams = 0;          // all beams of those scans
  std::array<std::uint64_t, 8> dropped_code{};  // by laser_scan_t CODE_* (index 0: bad range)
  std::uint64_t dropped_no_tilt = 0;  // beams whose time no tilt reading covers
  std::uint64_t mixed_removed = 0;    // removed by the mixed-pixel filter
  std::uint64_t points = 0;           // in the cloud
  double max_tilt_gap_s = 0.0;        // longest gap between tilt readings inside the sweep
  double tilt_min_rad = 0.0, tilt_max_rad = 0.0;  // range of the beams' tilts
};

struct Sweep {
  int id = -1;
  // Arm frame at reference_tilt_rad. Grid: row = scan index within the sweep (seq minus the
  // first scan's seq, so lost scans leave empty rows), col = beam index; intensity = the
  // scan's reflectivity value; time_s = seconds since time_origin_utime.
  Cloud cloud;
  double reference_tilt_rad = 0.0;  // the arm's true angle there (Rig::arm_angle of the reading)
  bool reference_is_image = false;  // false: the start tilt (no image)
  std::int64_t start_utime = 0;     // the arm left its start limit (sweep_t; else first scan)
  std::int64_t end_utime = 0;       // the arm reached its end limit (sweep_t; else last scan)
  double start_tilt_rad = 0.0;
  double end_tilt_rad = 0.0;
  std::int64_t time_origin_utime = 0;  // the first beam of the first scan
  bool closed = false;                 // a SWEEP message closed it (false: log ended or cut)
  std::optional<SweepImage> image;
  Rig rig;
  SweepStats stats;
};

struct MixedPixelOptions {
  bool enabled = true;
  double min_gap_m = 0.05;   // a mixed point lies this far from both sides' predictions...
  double rel_gap = 0.01;     // ... or this fraction of its range, ...
  double jump_fraction = 0.15;  // ... or this fraction of the jump between the neighbours
};

struct SweepOptions {
  std::optional<Rig> rig;         // overrides the log's LASERCAM_RIG
  bool per_beam_tilt = true;      // false: every beam of a scan at the tilt of its mid time
  MixedPixelOptions mixed;
  double max_tilt_extrapolation_s = 0.05;  // beams this far outside the readings keep the
                                           // nearest reading; further: dropped (no tilt)
  bool keep_image_data = true;
  // Called after each sweep with (sweeps done, sweeps in the log).
  std::function<void(std::size_t, std::size_t)> progress;
};

struct SweepSet {
  std::vector<Sweep> sweeps;
  Rig rig;
  std::string rig_source;             // "log (LASERCAM_RIG)" or the override's description
  std::vector<std::string> problems;  // sweeps skipped or damaged, and why (one line each)
  std::vector<std::string> notes;     // worth knowing, not damage (a last sweep the log's end cut)
};

// The rig a rig_t message describes: lasercam::rig_from_message (lasercam/rig_message.hpp).

// A rig TOML (--rig): lasercam::load_rig (lasercam/rig.hpp).
using lasercam::load_rig;

// Piecewise-linear tilt from TILT_STATE readings (sorted by time, duplicates dropped).
class TiltTrack {
 public:
  explicit TiltTrack(const std::vector<lasercam::tilt_state_t>& readings);
  [[nodiscard]] bool empty() const { return t_.empty(); }
  [[nodiscard]] std::size_t size() const { return t_.size(); }
  [[nodiscard]] std::int64_t first_utime() const { return t_.front(); }
  [[nodiscard]] std::int64_t last_utime() const { return t_.back(); }
  // Tilt at utime (clamped to the first/last reading outside them).
  [[nodiscard]] double at(double utime) const;
  // Index i with t_[i] <= utime < t_[i+1] (clamped to 0 .. size()-2).
  [[nodiscard]] std::size_t segment(double utime) const;
  // Readings within [from, to], and the longest gap between consecutive readings there
  // (including the gaps to the first reading after and the last before), seconds.
  [[nodiscard]] std::size_t count_between(std::int64_t from, std::int64_t to) const;
  [[nodiscard]] double max_gap_s(std::int64_t from, std::int64_t to) const;
  [[nodiscard]] const std::vector<std::int64_t>& times() const { return t_; }
  [[nodiscard]] const std::vector<double>& positions() const { return p_; }
  // slopes()[i]: rad per microsecond from reading i to i+1.
  [[nodiscard]] const std::vector<double>& slopes() const { return slope_; }
  // The direction of the unit's last motion at utime: +1 towards positive angles, -1
  // towards negative ones, 0 before any motion. A segment counts as motion when it moves
  // faster than kMotionRadPerS (slower drifts are an encoder's noise, not motion). This is
  // the s of the backlash term (Rig::arm_angle).
  [[nodiscard]] int direction(double utime) const;
  static constexpr double kMotionRadPerS = 0.002;

  // How long the arm stayed still around utime: the tilt at utime - d is within tol_rad of
  // the tilt at utime for every d in [-after_s, before_s] (each capped at max_s, and at the
  // readings' ends). A camera whose stamps are d late of the true exposure, d in that range,
  // sees the arm where its stamp says: the time offset changes nothing and no image can
  // measure it. rate_rad_s is |tilt rate| at utime.
  struct StillWindow {
    double before_s = 0.0;
    double after_s = 0.0;
    double rate_rad_s = 0.0;
  };
  [[nodiscard]] StillWindow still_window(double utime, double tol_rad, double max_s) const;

 private:
  std::vector<std::int64_t> t_;
  std::vector<double> p_;
  std::vector<double> slope_;
  std::vector<std::int8_t> dir_;  // dir_[i]: the direction in force on segment i
};

// The mixed-pixel filter on a range grid (rows x cols, row-major, 0 = no point): sets
// mixed[i] = 1 for each mixed point and returns how many it marked. Along a scan, the
// neighbours compared are the beams of the same mirror revolution (`interlace` apart).
std::size_t mark_mixed_pixels(const std::vector<float>& range_m, int rows, int cols,
                              const MixedPixelOptions& options, std::vector<std::uint8_t>& mixed,
                              int interlace = 1);

// One sweep from its scans (in any order), the tilt track and the rig. `scans` point into
// the log. No SWEEP message: pass nullptr (start/end from the scans).
Result<Sweep> assemble_sweep(int id, const std::vector<const lasercam::laser_scan_t*>& scans,
                             const lasercam::sweep_t* sweep_msg, const lasercam::image_t* image,
                             const TiltTrack& tilt, const Rig& rig, const SweepOptions& options);

// Every sweep of a log. Fails when nothing can be assembled: no rig (log or options), no
// LASER_SCAN, no TILT_STATE, no scan inside a sweep. A sweep that cannot be assembled (no
// tilt readings during it) is skipped and named in SweepSet::problems.
Result<SweepSet> assemble_sweeps(const Log& log, const SweepOptions& options = {});

// A cloud of the sweep (its own, or one derived from it, e.g. coloured) moved from the arm
// frame at the sweep's reference tilt into the robot's base frame: T_base_arm(tilt).
[[nodiscard]] Cloud in_base_frame(const Sweep& sweep, Cloud cloud_arm);

// Where the laser sees from in the base frame: its origin at the middle of the nod (the
// viewpoint of a sweep's range image, MappingOptions::viewpoint).
[[nodiscard]] Eigen::Vector3d laser_viewpoint(const Rig& rig);

}  // namespace lasercam::ws

// A synthetic lasercam log with geometry the test controls exactly: a box room with a panel
// in front of one wall, a tilt unit nodding at constant speed between two limits (tilt
// readings sampled exactly, including at the corners, so linear interpolation is exact), a
// SICK LMS scanning it with the real beam timing, images at the limits, SWEEP and status
// messages. Used by the ws_core tests, the log fuzzer's seeds and the sweep benchmark.
#pragma once

#include <cstdint>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"

namespace lasercam::testing {

struct SynthConfig {
  Rig rig;                      // default: 10 cm above the axis, slight yaw (see make_rig)
  double tilt_lo_rad = -0.5;
  double tilt_hi_rad = 0.3;
  double tilt_speed_rad_s = 0.5;
  int sweeps = 2;
  double dwell_s = 0.3;         // at each limit, between sweeps
  double tilt_rate_hz = 100.0;  // TILT_STATE readings
  double range_noise_m = 0.0;
  bool inject_mixed = false;    // blend the beam at each panel edge along the scan
  double invalid_every = 0.0;   // > 0: every n-th beam gets CODE_INVALID
  bool images = true;
  std::uint64_t seed = 1;
  std::int64_t t0_utime = 1700000000000000;
};

Rig make_rig();

struct Plane {
  Eigen::Vector3d n;  // unit normal
  double d;           // n.x = d
};

struct SynthLog {
  SynthConfig cfg;
  std::vector<lasercam::laser_scan_t> scans;
  std::vector<lasercam::tilt_state_t> tilts;
  std::vector<lasercam::image_t> images;
  std::vector<lasercam::sweep_t> sweeps;
  std::vector<lasercam::status_t> statuses;
  std::vector<lasercam::rig_t> rigs;
  std::set<std::pair<std::int64_t, int>> mixed;  // (scan seq, beam) of injected blends
  std::int64_t invalid_beams = 0;

  // The true tilt at utime.
  [[nodiscard]] double tilt_at(double utime) const;
  // Distance from a base-frame point to the nearest surface of the scene.
  [[nodiscard]] static double surface_distance(const Eigen::Vector3d& p_base);
  // The true range of a ray (origin, unit direction) in the scene.
  [[nodiscard]] static double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d);

  std::vector<std::pair<double, double>> knots;  // (utime, tilt) of the piecewise-linear motion
};

SynthLog make_synthetic(const SynthConfig& cfg);

struct WriteOptions {
  bool rig = true;
  bool tilt = true;
  bool scans = true;
  // Drop tilt readings inside this utime window (a sweep without readings).
  std::int64_t drop_tilt_from = 0, drop_tilt_to = 0;
};

// Writes the messages in time order with lcm::LogFile. Returns the byte offset at which each
// event starts (for tests that damage a chosen event) and its channel.
struct EventIndex {
  std::vector<std::uint64_t> offset;
  std::vector<std::string> channel;
};
EventIndex write_log(const SynthLog& log, const std::string& path, const WriteOptions& w = {});

// BINARY_DIR/test-tmp/NAME, created.
std::string scratch_dir(const std::string& binary_dir, const std::string& name);

}  // namespace lasercam::testing

// The offline recorder (lasercam-sim record; docs/simulator.md): the log that the real chain
// lasercam-sim -> lasercamd -> lcm-logger would record of a scene, written as fast as the
// CPU allows, without ptys, a daemon or real time. The same channels and message contents:
// LASERCAM_RIG and LASERCAMD_STATUS once a second, TILT_STATE at the daemon's poll rate,
// LASER_SCAN at 37.5 Hz (180 deg at 0.5 deg, streaming at 500000 baud, the real beam timing;
// ranges through the SICK codec as the daemon decodes them), CAMERA_IMAGE at each sweep's
// start, SWEEP, and ODOMETRY when the scene has [odometry]. Sweep k is scanned from pose k;
// the arm nods between the rig's tilt limits with the PowerCube's trapezoid, dwelling at each
// limit as the daemon does. Truth files as the real-time simulator writes them. With the
// scene's [rig_error] the devices report what the true robot's would (the encoder's tilt,
// biased ranges, late image stamps) and the messages carry what the daemon would make of it.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "lasercam/result.hpp"
#include "lasercam/sim/scene.hpp"

namespace lasercam::sim {

struct RecordOptions {
  std::string log_path;             // the lcm-logger file to write
  std::string truth_dir;            // empty: no truth files
  int sweeps = 0;                   // 0: one per scene pose
  double tilt_speed_rad_s = 0.0;    // 0: the scene's powercube ramp_velocity
  double tilt_accel_rad_s2 = 0.0;   // 0: the scene's powercube ramp_acceleration
  bool images = true;               // false: no camera (as the daemon without one)
  std::int64_t start_utime = 0;     // daemon-clock utime of the recording's start; 0: now
  // The daemon's behaviour (sim/lasercamd-sim.toml's values).
  double poll_hz = 50.0;            // TILT_STATE rate
  double dwell_s = 0.25;            // at each limit before the next sweep
  double status_period_s = 1.0;     // LASERCAMD_STATUS and LASERCAM_RIG
  int sick_baud = 500000;
  int powercube_baud = 38400;
};

struct RecordSummary {
  std::map<std::string, std::int64_t> messages;  // per channel
  int sweeps = 0;
  double duration_s = 0.0;  // of the recording (daemon clock)
  std::int64_t log_bytes = 0;
};

// Records `scene` into options.log_path. Errors name the file that could not be written or
// the option that is out of range.
Result<RecordSummary> record_offline(const Scene& scene, const RecordOptions& options);

}  // namespace lasercam::sim

// Reading a chain run (tests/e2e/run_chain.sh) back: the LCM log through lcm::LogFile and
// the simulator's truth CSVs.
#pragma once

#include "fixture_state.hpp"

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"

namespace e2e {

struct Run {
  bool ok = false;
  std::string why;
  std::vector<lasercam::laser_scan_t> scans;
  std::vector<lasercam::tilt_state_t> tilts;
  std::vector<lasercam::image_t> images;
  std::vector<lasercam::sweep_t> sweeps;
  std::vector<lasercam::status_t> status;
  std::vector<lasercam::rig_t> rigs;
  struct TruthScan {
    std::int64_t utime;
    double tilt_mid;
    int sweep;
  };
  std::vector<TruthScan> truth_scans;
  struct TruthSweep {
    int sweep;
    std::int64_t start, end;
    double start_tilt, end_tilt;
  };
  std::vector<TruthSweep> truth_sweeps;
  int daemon_rc = -1;
  int daemon_stop_ms = -1;
  // run_chain.sh's stop_utime: SIGTERM sent, lasercamd reaped, simulator stopped (the
  // simulator ran on alone in between); 0 when the file is missing.
  std::int64_t sigterm_utime = 0, daemon_exit_utime = 0, sim_stop_utime = 0;
  std::int64_t first_event_utime = 0;
};

template <typename T>
bool decode(const lcm::LogEvent* ev, std::vector<T>& out) {
  T m;
  if (m.decode(ev->data, 0, static_cast<int>(ev->datalen)) < 0) return false;
  out.push_back(std::move(m));
  return true;
}

inline std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (header) {
      header = false;
      continue;
    }
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

// fixture: the ctest fixture that records into dir (its SKIPPED reason is passed on).
inline Run load(const std::string& dir, const std::string& fixture) {
  Run r;
  const std::string log_path = dir + "/lasercam.lcmlog";
  if (const FixtureState f = fixture_state(dir, fixture); !f.have_log) {
    r.why = f.why_not;
    return r;
  }
  lcm::LogFile log(log_path, "r");
  if (!log.good()) {
    r.why = "cannot read " + log_path;
    return r;
  }
  while (const lcm::LogEvent* ev = log.readNextEvent()) {
    if (r.first_event_utime == 0) r.first_event_utime = ev->timestamp;
    const std::string& ch = ev->channel;
    if (ch == "LASER_SCAN") decode(ev, r.scans);
    else if (ch == "TILT_STATE") decode(ev, r.tilts);
    else if (ch == "CAMERA_IMAGE") decode(ev, r.images);
    else if (ch == "SWEEP") decode(ev, r.sweeps);
    else if (ch == "LASERCAMD_STATUS") decode(ev, r.status);
    else if (ch == "LASERCAM_RIG") decode(ev, r.rigs);
  }
  for (const auto& row : read_csv(dir + "/truth/scans.csv")) {
    if (row.size() < 3) continue;
    r.truth_scans.push_back({std::stoll(row[0]), std::stod(row[1]), std::stoi(row[2])});
  }
  for (const auto& row : read_csv(dir + "/truth/sweeps.csv")) {
    if (row.size() < 5) continue;
    r.truth_sweeps.push_back(
        {std::stoi(row[0]), std::stoll(row[1]), std::stoll(row[2]), std::stod(row[3]), std::stod(row[4])});
  }
  std::ifstream stop(dir + "/daemon_stop");
  stop >> r.daemon_rc >> r.daemon_stop_ms;
  std::ifstream stop_utime(dir + "/stop_utime");
  stop_utime >> r.sigterm_utime >> r.daemon_exit_utime >> r.sim_stop_utime;
  r.ok = true;
  return r;
}

}  // namespace e2e

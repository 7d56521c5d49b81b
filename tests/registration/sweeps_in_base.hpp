// A recorded log's sweeps in the robot's base frame with their start times, and a sequence's
// poses as a trajectory on those times: what the corridor-loop tests compare with the truth.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::test {

struct SweepsInBase {
  std::vector<ws::Cloud> base;  // sweeps in the robot base frame
  std::vector<std::int64_t> start_utime;
  ws::Trajectory truth;
};

// DIR/lasercam.lcmlog assembled with the log's rig, and DIR/truth/poses.tum; nullopt (with the
// reason in *why) when either is missing or unreadable.
inline std::optional<SweepsInBase> load_sweeps_in_base(const std::string& dir, std::string* why) {
  auto log = ws::read_log(dir + "/lasercam.lcmlog");
  if (!log) {
    *why = log.error().message;
    return std::nullopt;
  }
  auto set = ws::assemble_sweeps(*log);
  if (!set) {
    *why = set.error().message;
    return std::nullopt;
  }
  auto truth = ws::read_tum(dir + "/truth/poses.tum");
  if (!truth) {
    *why = truth.error().message;
    return std::nullopt;
  }
  SweepsInBase l;
  l.truth = *truth;
  for (const ws::Sweep& sw : set->sweeps) {
    ws::Cloud c = sw.cloud;
    const Eigen::Matrix4f T = sw.rig.T_base_arm(sw.reference_tilt_rad).matrix().cast<float>();
    for (auto& p : c.xyz) p = (T * p.homogeneous()).head<3>();
    l.base.push_back(std::move(c));
    l.start_utime.push_back(sw.start_utime);
  }
  return l;
}

inline ws::Trajectory trajectory(const SweepsInBase& l, const ws::SequenceResult& s) {
  ws::Trajectory t;
  for (std::size_t k = 0; k < s.T_first_k.size(); ++k)
    t.push_back({static_cast<double>(l.start_utime[k]) * 1e-6, s.T_first_k[k]});
  return t;
}

}  // namespace lasercam::test

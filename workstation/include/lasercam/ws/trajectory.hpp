// Trajectories: TUM files ("t tx ty tz qx qy qz qw", one pose T_map_base per line, '#'
// comments) and their errors against a reference (absolute trajectory error, relative pose
// error per consecutive pair), as the SLAM benchmarks define them.
#pragma once

#include <string>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/transform.hpp"

namespace lasercam::ws {

struct StampedPose {
  double t_s = 0.0;  // seconds (utime / 1e6 for our logs)
  Isometry T = Isometry::Identity();
};

using Trajectory = std::vector<StampedPose>;

// Errors name the file and the line.
Result<Trajectory> read_tum(const std::string& path);
Result<void> write_tum(const std::string& path, const Trajectory& trajectory);
[[nodiscard]] std::string tum_line(const StampedPose& pose);

struct PairError {
  double t_s = 0.0;  // time of the pair's first pose
  double translation_m = 0.0;
  double rotation_deg = 0.0;
};

struct TrajectoryError {
  int matched = 0;             // poses matched by time
  double ate_rmse_m = 0.0;     // both trajectories in the first pose's frame, no alignment
  double ate_aligned_rmse_m = 0.0;  // after the best rigid alignment (Horn / Umeyama)
  double alignment_yaw_deg = 0.0;   // that alignment's turn about the first pose's z
  double ate_max_m = 0.0;
  std::vector<PairError> rpe;  // consecutive matched pairs
  double rpe_trans_rmse_m = 0.0;
  double rpe_rot_rmse_deg = 0.0;
  double rpe_trans_max_m = 0.0;
  double rpe_rot_max_deg = 0.0;
};

// Matches each estimated pose to the reference pose nearest in time (within max_dt_s).
// Both trajectories are first re-expressed relative to their first matched pose, so a
// reference in any frame can be used. Fails with fewer than 2 matches.
Result<TrajectoryError> compare_trajectories(const Trajectory& estimate,
                                             const Trajectory& reference, double max_dt_s = 0.5);

}  // namespace lasercam::ws

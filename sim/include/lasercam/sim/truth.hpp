// Ground truth files (--truth DIR; docs/simulator.md): rig.yaml (OpenCV FileStorage: the
// true and the nominal laser mount and [rig_error]), rig.toml (the true rig as a --rig file),
// poses.tum, scans.csv (the encoder's and
// the arm's true tilt at mid-scan), sweeps.csv (the arm's moves), and odometry.tum when the
// scene has [odometry]. Times are utime on a DaemonClock (monotonic + offset).
#pragma once

#include <cstdio>
#include <string>

#include "lasercam/clock.hpp"
#include "lasercam/result.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/sick_emulator.hpp"
#include "lasercam/sim/world.hpp"

namespace lasercam::sim {

// rig.yaml alone (also written by the render mode).
Result<void> write_rig_yaml(const std::string& path, const Scene& scene);

// The true rig as the workstation models it: the scene's [rig] with the true laser mount,
// encoder offset = [rig_error] encoder_zero and its backlash.
[[nodiscard]] Rig true_rig(const Scene& scene);
// rig.toml: true_rig as a rig file that every --rig option takes.
Result<void> write_true_rig_toml(const std::string& path, const Scene& scene);

class TruthWriter {
 public:
  TruthWriter() = default;
  TruthWriter(const TruthWriter&) = delete;
  TruthWriter& operator=(const TruthWriter&) = delete;
  ~TruthWriter();

  Result<void> open(const std::string& dir, const Scene& scene, const DaemonClock& clock);
  void scan(const ScanTruth& s);
  // Writes the sweeps that have ended by t.
  void sweeps(const World& world, double t);
  // One published odometry message at t (odometry.tum; only when the scene has [odometry]).
  void odometry(double t, const Isometry& T_odom_base);
  void flush();

 private:
  [[nodiscard]] Utime utime(double t) const;
  const Scene* scene_ = nullptr;
  DaemonClock clock_{0};
  std::FILE* scans_ = nullptr;
  std::FILE* sweeps_ = nullptr;
  std::FILE* poses_ = nullptr;
  std::FILE* odometry_ = nullptr;
  std::size_t written_ = 0;
};

}  // namespace lasercam::sim

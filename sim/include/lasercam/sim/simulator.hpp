// lasercam-sim's event loop: the SICK and PowerCube emulators on ptys, the camera on a Unix
// socket (frames rendered on a worker thread), truth files, faults, timers, signals: one
// ppoll loop. main() parses the command line; tests run it on a thread.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/sick_emulator.hpp"

namespace lasercam::sim {

// --fault SPEC (docs/simulator.md):
//   corrupt:DEV:RATE            flip one bit of a sent byte with probability RATE
//   drop:DEV:RATE               lose a sent byte with probability RATE
//   garbage:DEV:EVERY_S:BYTES   a burst of BYTES random bytes every EVERY_S seconds
//   vanish:DEV:AT_S:FOR_S       the device disappears (pty closed, link removed) at AT_S for FOR_S
//   powercube-error:AT_S        the PowerCube enters its error state at AT_S
//   camera-stall:AT_S:FOR_S     no camera frames from AT_S for FOR_S
// DEV is sick or powercube; times are seconds after the simulator started.
struct Fault {
  enum class Kind { Corrupt, Drop, Garbage, Vanish, PowerCubeError, CameraStall };
  Kind kind = Kind::Corrupt;
  int device = 0;  // 0 sick, 1 powercube
  double rate = 0, every_s = 0, at_s = 0, for_s = 0;
  int bytes = 0;
};
Result<Fault> parse_fault(const std::string& spec);

struct SimOptions {
  std::string sick_path;
  std::string powercube_path;
  std::string camera_path;
  std::string truth_dir;         // empty: none
  std::string save_frames_dir;   // empty: none
  double duration_s = 0;         // 0: until signalled
  std::vector<Fault> faults;
  bool strict_baud = true;
  int powercube_baud = 38400;
  std::vector<int> powercube_ids = {11};
  double sick_boot_s = 2.0;
  int signal_fd = -1;            // a signalfd to poll (main); -1: none
  bool quiet = false;
  // ODOMETRY (only when the scene has [odometry]) goes to this LCM URL; "" = LCM's default.
  std::string lcm_url;
};

class Simulator {
 public:
  Simulator(const Scene& scene, SimOptions options);
  ~Simulator();
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  // Runs until *stop, a signal, or the duration. Prints "ready" once all devices are up.
  // Returns 0 on a clean exit.
  Result<void> run(const std::atomic<bool>* stop = nullptr);

  // Test hook: every scan telegram queued (called on the loop thread).
  std::function<void(const ScanTruth&)> on_scan;
  // Test hook: called once everything is up (on the loop thread).
  std::function<void()> on_ready;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lasercam::sim

// The PowerCube tilt module as seen from its RS-232 port (../shared/reference/
// powercube-protocol.md): answers only its configured module ids; reset, home (takes time,
// then "home ok"), halt, get/set extended for every parameter of the reference, FRAMP as a
// trapezoid within the ramp velocity and acceleration and the position limits, FSTEP, FVEL;
// state bits true to the motion; a bad or faulted command raises the error bit until reset.
// Moves drive World::tilt() (the commanded trapezoid, which the state machine and the state
// bits follow) and report sweeps to the World; the position and velocity it reports are the
// encoder's (World::encoder_tilt: the command followed late, RigError). Framing uses
// lasercam/powercube.hpp.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "lasercam/powercube.hpp"
#include "lasercam/sim/serial_line.hpp"
#include "lasercam/sim/world.hpp"

namespace lasercam::sim {

struct PowerCubeOptions {
  std::vector<int> module_ids = {11};
  int baud = 38400;            // 9600 or 38400
  double reply_delay_s = 0.002;
  bool check_bcc = false;      // libm5api never checks it, Player computes another sum
  bool strict_baud = true;
};

struct PowerCubeCounters {
  std::uint64_t requests = 0;
  std::uint64_t ignored = 0;      // other module ids
  std::uint64_t errors = 0;       // commands that raised the error bit
  std::uint64_t garbled_bytes = 0;
};

class PowerCubeEmulator {
 public:
  PowerCubeEmulator(World& world, PowerCubeOptions options);

  void power_up(double t);  // not homed, no error, at rest where it is
  void receive(double t, std::span<const std::uint8_t> bytes, int host_baud);
  void tick(double t);
  // Fault injection: the module enters its error state (motion stops) at t.
  void raise_error(double t);

  PacedLine& line() { return line_; }
  [[nodiscard]] int baud() const { return opt_.baud; }
  [[nodiscard]] std::uint32_t state(double t) const;
  [[nodiscard]] std::uint8_t short_state(double t) const;
  [[nodiscard]] const PowerCubeCounters& counters() const { return counters_; }

 private:
  void handle(double t, const powercube::Message& m);
  void reply(double t, const powercube::Message& m);
  void fault(double t);
  [[nodiscard]] bool answers(int id) const;
  [[nodiscard]] float param_f32(std::uint8_t par, double t) const;

  World& world_;
  PowerCubeOptions opt_;
  PacedLine line_;
  powercube::Decoder decoder_;
  PowerCubeCounters counters_;

  bool homed_ = false;
  bool homing_ = false;
  double home_done_ = 0;
  bool error_ = false;
  bool halted_ = false;
  bool ramp_ = false;   // the last motion command was a ramp (ramp end is reported)
  bool step_ = false;   // FSTEP in progress until its end
  double motion_end_ = 0;
  double reply_busy_ = 0;
  // Parameters.
  double min_pos_, max_pos_, max_vel_, max_acc_, max_cur_, ramp_vel_, ramp_acc_;
};

}  // namespace lasercam::sim

#include "lasercam/sim/powercube_emulator.hpp"

#include <algorithm>
#include <cmath>

namespace lasercam::sim {

namespace pc = lasercam::powercube;

PowerCubeEmulator::PowerCubeEmulator(World& world, PowerCubeOptions options)
    : world_(world), opt_(std::move(options)), decoder_(opt_.check_bcc) {
  const PowerCubeModel& m = world_.scene().powercube;
  min_pos_ = m.min_position;
  max_pos_ = m.max_position;
  max_vel_ = m.max_velocity;
  max_acc_ = m.max_acceleration;
  max_cur_ = m.max_current;
  ramp_vel_ = m.ramp_velocity;
  ramp_acc_ = m.ramp_acceleration;
}

bool PowerCubeEmulator::answers(int id) const {
  return std::find(opt_.module_ids.begin(), opt_.module_ids.end(), id) != opt_.module_ids.end();
}

void PowerCubeEmulator::power_up(double t) {
  line_.clear(t);
  decoder_.reset();
  world_.on_interrupt(t);
  world_.tilt().stop(t, max_acc_ * 4);
  homed_ = homing_ = error_ = halted_ = ramp_ = step_ = false;
  reply_busy_ = t;
}

void PowerCubeEmulator::fault(double t) {
  error_ = true;
  ++counters_.errors;
  if (world_.tilt().moving(t)) {
    world_.on_interrupt(t);
    world_.tilt().stop(t, max_acc_);
  }
}

void PowerCubeEmulator::raise_error(double t) { fault(t); }

std::uint32_t PowerCubeEmulator::state(double t) const {
  std::uint32_t s = 0;
  if (error_) s |= pc::state::kError;
  if (homed_) s |= pc::state::kHomeOk;
  if (halted_) s |= pc::state::kHalted;
  const bool moving = world_.tilt().moving(t);
  if (moving) s |= pc::state::kMotion;
  if (ramp_ && !moving && t >= motion_end_) s |= pc::state::kRampEnd;
  if (step_ && t < motion_end_) s |= pc::state::kStepInProgress;
  const double p = world_.tilt().position(t);
  if (std::abs(p) < 0.002) s |= pc::state::kHomeSwitch;
  if (p <= min_pos_ + 1e-6) s |= pc::state::kLimitSwitch1;
  if (p >= max_pos_ - 1e-6) s |= pc::state::kLimitSwitch2;
  return s;
}

std::uint8_t PowerCubeEmulator::short_state(double t) const {
  const std::uint32_t s = state(t);
  std::uint8_t b = 0;
  if (s & pc::state::kError) b |= pc::short_state::kNotOk;
  if (s & pc::state::kLimitSwitch1) b |= pc::short_state::kSwitch1;
  if (s & pc::state::kLimitSwitch2) b |= pc::short_state::kSwitch2;
  if (s & pc::state::kHomeSwitch) b |= pc::short_state::kSwitch3;
  if (s & pc::state::kMotion) b |= pc::short_state::kMotion;
  if (s & pc::state::kRampEnd) b |= pc::short_state::kRampEnd;
  if (s & pc::state::kStepInProgress) b |= pc::short_state::kInProgress;
  return b;
}

void PowerCubeEmulator::receive(double t, std::span<const std::uint8_t> bytes, int host_baud) {
  if (opt_.strict_baud && host_baud > 0 && host_baud != opt_.baud) {
    counters_.garbled_bytes += bytes.size();
    decoder_.reset();
    return;
  }
  decoder_.feed(bytes, [&](const pc::DecodeEvent& ev) {
    if (ev.kind == pc::DecodeEvent::kMessage) handle(t, ev.message);
  });
}

void PowerCubeEmulator::reply(double t, const pc::Message& m) {
  const pc::Wire w = pc::encode(m);
  reply_busy_ = line_.send(w.bytes(), opt_.baud, std::max(t, reply_busy_) + opt_.reply_delay_s);
}

float PowerCubeEmulator::param_f32(std::uint8_t par, double t) const {
  switch (par) {
    // The encoder: the motor, following the command late (RigError), not the arm's true angle.
    case pc::par::kActualPosition: return static_cast<float>(world_.encoder_tilt(t));
    case pc::par::kActualVelocity: return static_cast<float>(world_.encoder_velocity(t));
    case pc::par::kMinPosition: return static_cast<float>(min_pos_);
    case pc::par::kMaxPosition: return static_cast<float>(max_pos_);
    case pc::par::kMaxVelocity: return static_cast<float>(max_vel_);
    case pc::par::kMaxAcceleration: return static_cast<float>(max_acc_);
    case pc::par::kMaxCurrent: return static_cast<float>(max_cur_);
    case pc::par::kRampVelocity: return static_cast<float>(ramp_vel_);
    case pc::par::kRampAcceleration: return static_cast<float>(ramp_acc_);
    default: return 0.0f;
  }
}

void PowerCubeEmulator::handle(double t, const pc::Message& m) {
  if (m.direction != pc::Direction::kToModule || !answers(m.module_id)) {
    ++counters_.ignored;
    return;
  }
  ++counters_.requests;
  const std::uint8_t id = m.module_id;
  const double tr = t + opt_.reply_delay_s;  // the module acts when it has parsed the frame
  const pc::Request r = pc::decode_request(m);
  switch (r.kind) {
    case pc::Request::kReset:
      error_ = false;
      halted_ = false;
      if (homing_) {  // a reset aborts the home search
        homing_ = false;
        world_.tilt().stop(tr, max_acc_);
      }
      reply(t, pc::echo_reply(id, pc::cmd::kReset));
      break;
    case pc::Request::kHome: {
      reply(t, pc::echo_reply(id, pc::cmd::kHome));
      if (error_ || halted_) {
        fault(tr);
        break;
      }
      world_.on_home(tr);
      homed_ = false;
      homing_ = true;
      ramp_ = false;
      step_ = false;
      const PowerCubeModel& pm = world_.scene().powercube;
      home_done_ = world_.tilt().ramp_to(tr, 0.0, pm.home_velocity, ramp_acc_) + 0.3;
      motion_end_ = home_done_;
      break;
    }
    case pc::Request::kHalt:
      reply(t, pc::echo_reply(id, pc::cmd::kHalt));
      world_.on_interrupt(tr);
      world_.tilt().stop(tr, max_acc_);
      halted_ = true;
      homing_ = false;
      ramp_ = step_ = false;
      break;
    case pc::Request::kGetExtended: {
      const std::uint8_t par = r.parameter;
      if (par == pc::par::kVersion) {
        reply(t, pc::get_extended_reply_u16(id, par, world_.scene().powercube.firmware));
      } else if (par == pc::par::kState) {
        reply(t, pc::get_extended_reply_u32(id, par, state(tr)));
      } else if (par == pc::par::kExtendedState) {
        reply(t, pc::extended_state_reply(id, param_f32(pc::par::kActualPosition, tr),
                                          short_state(tr), 0));
      } else {
        reply(t, pc::get_extended_reply_f32(id, par, param_f32(par, tr)));
      }
      break;
    }
    case pc::Request::kSetExtended: {
      const double v = r.value_f32();
      bool ok = std::isfinite(v);
      switch (r.parameter) {
        case pc::par::kMinPosition: ok = ok && v < max_pos_; if (ok) min_pos_ = v; break;
        case pc::par::kMaxPosition: ok = ok && v > min_pos_; if (ok) max_pos_ = v; break;
        case pc::par::kMaxVelocity: ok = ok && v > 0; if (ok) max_vel_ = v; break;
        case pc::par::kMaxAcceleration: ok = ok && v > 0; if (ok) max_acc_ = v; break;
        case pc::par::kMaxCurrent: ok = ok && v > 0; if (ok) max_cur_ = v; break;
        case pc::par::kRampVelocity: ok = ok && v > 0; if (ok) ramp_vel_ = std::min(v, max_vel_); break;
        case pc::par::kRampAcceleration: ok = ok && v > 0; if (ok) ramp_acc_ = std::min(v, max_acc_); break;
        default: ok = false;  // read-only or unknown
      }
      if (!ok) fault(tr);
      reply(t, pc::set_extended_reply(id, r.parameter));
      break;
    }
    case pc::Request::kSetMotion: {
      const std::uint8_t mode = r.motion_mode;
      const bool ramp = mode == pc::motion::kFramp || mode == pc::motion::kFrampAck;
      const bool stepm = mode == pc::motion::kFstep || mode == pc::motion::kFstepAck;
      const bool vel = mode == pc::motion::kFvel || mode == pc::motion::kFvelAck;
      const double target = r.position_rad;
      bool ok = homed_ && !error_ && !halted_ && std::isfinite(target);
      if (ramp || stepm) ok = ok && target >= min_pos_ - 1e-6 && target <= max_pos_ + 1e-6;
      if (!(ramp || stepm || vel)) ok = false;  // current and integer modes: not emulated
      if (ok && ramp) {
        const double end = world_.tilt().ramp_to(tr, target, ramp_vel_, ramp_acc_);
        world_.on_ramp(tr, end, target);
        ramp_ = true;
        step_ = false;
        motion_end_ = end;
      } else if (ok && stepm) {
        world_.on_interrupt(tr);
        motion_end_ = world_.tilt().step_to(tr, target, r.time_ms * 1e-3, max_vel_, max_acc_);
        ramp_ = false;
        step_ = true;
      } else if (ok && vel) {
        // FVEL: towards the limit in the velocity's direction at that speed.
        const double speed = std::min(std::abs(static_cast<double>(r.position_rad)), max_vel_);
        world_.on_interrupt(tr);
        if (speed < 1e-9) {
          world_.tilt().stop(tr, max_acc_);
        } else {
          const double lim = r.position_rad > 0 ? max_pos_ : min_pos_;
          motion_end_ = world_.tilt().ramp_to(tr, lim, speed, max_acc_);
        }
        ramp_ = step_ = false;
      } else {
        fault(tr);
      }
      if (pc::motion_with_ack(mode)) {
        reply(t, pc::set_motion_ack_reply(id, mode, param_f32(pc::par::kActualPosition, tr),
                                          short_state(tr), 0));
      } else {
        reply(t, pc::set_motion_reply(id, mode));
      }
      break;
    }
    case pc::Request::kUnknown:
    case pc::Request::kMalformed:
      fault(tr);
      // A module answers what it parsed: echo the command byte.
      reply(t, pc::echo_reply(id, m.command()));
      break;
  }
}

void PowerCubeEmulator::tick(double t) {
  if (homing_ && t >= home_done_) {
    homing_ = false;
    homed_ = true;
  }
  world_.tilt().forget_before(t - 30.0);
}

}  // namespace lasercam::sim

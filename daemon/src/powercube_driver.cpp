#include "powercube_driver.hpp"

#include <cmath>
#include <limits>

namespace lasercamd {
namespace pc = lasercam::powercube;

PowerCubeDriver::PowerCubeDriver(PowerCubeDriverConfig config, Link& link, TiltListener& listener)
    : cfg_(config),
      link_(link),
      listener_(listener),
      // STX, H0, H1, the data (command, parameter, value), BCC, ETX.
      poll_reply_min_wire_(2 + 2 + 2 + pc::parameter_size(pc::par::kExtendedState) + 1) {}

const char* PowerCubeDriver::state_name() const {
  if (recovering_ && state_ != State::kReady && state_ != State::kClosed) return "recovering";
  switch (state_) {
    case State::kClosed: return "absent";
    case State::kFinding: return "finding";
    case State::kCheckingState: return "checking";
    case State::kHalting: return "halting";
    case State::kResetting: return "resetting";
    case State::kHoming:
    case State::kWaitingHome: return "homing";
    case State::kSettingRampVelocity:
    case State::kSettingRampAcceleration: return "configuring";
    case State::kReady: return "nodding";
  }
  return "?";
}

void PowerCubeDriver::start(std::int64_t now_us) {
  decoder_.reset();
  retry_ = false;
  quiet_until_us_ = 0;
  consecutive_timeouts_ = 0;
  enter(State::kFinding, now_us);
}

void PowerCubeDriver::stop() {
  if (state_ == State::kReady) listener_.on_tilt_fault();
  state_ = State::kClosed;
  pending_ = Pending::kNone;
  have_last_ = false;
  decoder_.reset();
}

void PowerCubeDriver::move_to(float target_rad) {
  if (state_ == State::kReady) move_target_ = target_rad;
}

void PowerCubeDriver::send_halt() {
  const auto w = pc::encode(pc::halt(cfg_.module_id));
  link_.write(w.bytes());
}

void PowerCubeDriver::request(const pc::Message& m, Pending what, std::int64_t now_us) {
  const auto w = pc::encode(m);
  pending_ = what;
  sent_us_ = now_us;
  request_wire_ = w.bytes().size();
  reply_bytes_ = 0;
  deadline_us_ = now_us + cfg_.reply_timeout_us;
  link_.write(w.bytes());
}

void PowerCubeDriver::enter(State s, std::int64_t now_us) {
  state_ = s;
  pending_ = Pending::kNone;
  const std::uint8_t id = cfg_.module_id;
  switch (s) {
    case State::kClosed:
      break;
    case State::kFinding:
      request(pc::get_extended(id, pc::par::kVersion), Pending::kRequest, now_us);
      break;
    case State::kCheckingState:
      request(pc::get_extended(id, pc::par::kState), Pending::kRequest, now_us);
      break;
    case State::kHalting:
      request(pc::halt(id), Pending::kRequest, now_us);
      break;
    case State::kResetting:
      request(pc::reset(id), Pending::kRequest, now_us);
      break;
    case State::kHoming:
      home_deadline_us_ = now_us + cfg_.home_timeout_us;
      request(pc::home(id), Pending::kRequest, now_us);
      break;
    case State::kWaitingHome:
      next_poll_us_ = now_us + 20'000;  // polled from tick()
      break;
    case State::kSettingRampVelocity:
      request(pc::set_extended_f32(id, pc::par::kRampVelocity,
                                   static_cast<float>(cfg_.ramp_velocity_rad_s)),
              Pending::kRequest, now_us);
      break;
    case State::kSettingRampAcceleration:
      request(pc::set_extended_f32(id, pc::par::kRampAcceleration,
                                   static_cast<float>(cfg_.ramp_acceleration_rad_s2)),
              Pending::kRequest, now_us);
      break;
    case State::kReady:
      if (recovering_) {
        recovering_ = false;
        ++counters_.recoveries;
      }
      move_target_.reset();
      next_poll_us_ = now_us;
      break;
  }
}

void PowerCubeDriver::fault(const std::string& why, std::int64_t now_us, bool count_error) {
  last_error_ = why;
  if (count_error) ++counters_.errors;
  const bool was_ready = state_ == State::kReady;
  recovering_ = true;
  have_last_ = false;
  if (was_ready) listener_.on_tilt_fault();
  enter(State::kHalting, now_us);
}

void PowerCubeDriver::on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us) {
  if (state_ == State::kClosed) return;
  reply_bytes_ += bytes.size();
  decoder_.feed(bytes, [&](const pc::DecodeEvent& ev) {
    if (ev.kind == pc::DecodeEvent::kMessage) {
      handle(ev.message, now_us);
    } else if (ev.kind == pc::DecodeEvent::kBadBcc || ev.kind == pc::DecodeEvent::kMalformed) {
      ++counters_.bad_frames;
    }
  });
}

void PowerCubeDriver::handle(const pc::Message& m, std::int64_t now_us) {
  if (m.module_id != cfg_.module_id || pending_ == Pending::kNone) return;
  if (now_us < quiet_until_us_) return;
  const auto r = pc::decode_reply(m);
  if (!r) return;
  consecutive_timeouts_ = 0;
  handle_reply(*r, now_us);
}

void PowerCubeDriver::handle_reply(const pc::Reply& r, std::int64_t now_us) {
  const Pending what = pending_;
  pending_ = Pending::kNone;
  if (what == Pending::kPoll && r.kind == pc::Reply::kGetExtended && r.has_motion_state) {
    TiltReading t;
    t.round_trip_us = static_cast<std::int32_t>(now_us - sent_us_);
    t.mono_us = sent_us_ + t.round_trip_us / 2;
    t.position_rad = r.position_rad;
    std::uint32_t bits = state_bits_ & (pc::state::kHomeOk);
    if (r.short_state & pc::short_state::kNotOk) bits |= pc::state::kError;
    if (r.short_state & pc::short_state::kMotion) bits |= pc::state::kMotion;
    if (r.short_state & pc::short_state::kRampEnd) bits |= pc::state::kRampEnd;
    t.state = bits;
    if (have_last_ && t.mono_us > last_.mono_us) {
      t.velocity_rad_s = static_cast<float>((t.position_rad - last_.position_rad) * 1e6 /
                                            static_cast<double>(t.mono_us - last_.mono_us));
    }
    last_ = t;
    have_last_ = true;
    ++counters_.readings;
    listener_.on_tilt(t);
    if (r.short_state & pc::short_state::kNotOk) {
      // Ask for the full state: an error bit means recovery.
      request(pc::get_extended(cfg_.module_id, pc::par::kState), Pending::kState, now_us);
    }
    return;
  }
  if (what == Pending::kState) {
    const auto bits = r.as_u32().value_or(0);
    state_bits_ = bits;
    if (bits & (pc::state::kError | pc::state::kPowerFault | pc::state::kTowError)) {
      fault("tilt module reports an error state", now_us, true);
    }
    return;
  }
  if (what == Pending::kMove) {
    if (r.kind != pc::Reply::kSetMotion) fault("FRAMP not acknowledged", now_us, true);
    return;
  }
  switch (state_) {
    case State::kFinding:
      if (r.kind == pc::Reply::kGetExtended) enter(State::kCheckingState, now_us);
      break;
    case State::kCheckingState: {
      state_bits_ = r.as_u32().value_or(0);
      if (state_bits_ & (pc::state::kError | pc::state::kPowerFault | pc::state::kTowError)) {
        ++counters_.errors;
        recovering_ = true;
        enter(State::kResetting, now_us);
      } else if (state_bits_ & pc::state::kHomeOk && !recovering_) {
        enter(State::kSettingRampVelocity, now_us);
      } else {
        enter(State::kHoming, now_us);
      }
      break;
    }
    case State::kHalting:
      enter(State::kResetting, now_us);
      break;
    case State::kResetting:
      enter(State::kHoming, now_us);
      break;
    case State::kHoming:
      enter(State::kWaitingHome, now_us);
      break;
    case State::kWaitingHome: {
      state_bits_ = r.as_u32().value_or(0);
      if (state_bits_ & pc::state::kError) {
        fault("error while homing", now_us, true);
      } else if (state_bits_ & pc::state::kHomeOk) {
        enter(State::kSettingRampVelocity, now_us);
      } else {
        next_poll_us_ = now_us + 20'000;
      }
      break;
    }
    case State::kSettingRampVelocity:
      enter(State::kSettingRampAcceleration, now_us);
      break;
    case State::kSettingRampAcceleration:
      enter(State::kReady, now_us);
      break;
    default:
      break;
  }
}

std::int64_t PowerCubeDriver::next_due_us() const {
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  if (state_ == State::kClosed) return kNever;
  if (pending_ != Pending::kNone) return deadline_us_;
  std::int64_t due = kNever;
  if (retry_ || (state_ == State::kReady && move_target_)) due = 0;
  else if (state_ == State::kReady)
    due = next_poll_us_ + poll_slack_us();
  else if (state_ == State::kWaitingHome) due = std::min(next_poll_us_, home_deadline_us_);
  return std::max(due, quiet_until_us_);
}

std::int64_t PowerCubeDriver::next_welcome_us() const {
  if (!polling_idle()) return next_due_us();
  return std::max(next_poll_us_ - poll_slack_us(), quiet_until_us_);
}

void PowerCubeDriver::tick(std::int64_t now_us) {
  if (state_ == State::kClosed) return;
  if (pending_ != Pending::kNone) {
    if (now_us < deadline_us_) return;
    ++counters_.timeouts;
    if (pending_ == Pending::kMove) move_target_ = last_move_target_;  // send it again
    pending_ = Pending::kNone;
    quiet_until_us_ = now_us + cfg_.reply_timeout_us;
    next_poll_us_ = std::max(next_poll_us_, quiet_until_us_);
    if (++consecutive_timeouts_ >= cfg_.max_timeouts) {
      consecutive_timeouts_ = 0;
      last_error_ = "tilt module not answering";
      if (state_ == State::kReady) {
        recovering_ = true;
        have_last_ = false;
        listener_.on_tilt_fault();
      }
      state_ = State::kFinding;
    }
    // The step is retried (poll states simply poll again) once the line is quiet.
    retry_ = state_ != State::kReady && state_ != State::kWaitingHome;
    return;
  }
  if (now_us < quiet_until_us_) return;
  if (retry_) {
    retry_ = false;
    enter(state_, now_us);
    return;
  }
  const std::uint8_t id = cfg_.module_id;
  if (state_ == State::kWaitingHome) {
    if (now_us > home_deadline_us_) {
      fault("homing timed out", now_us, true);
    } else if (now_us >= next_poll_us_) {
      request(pc::get_extended(id, pc::par::kState), Pending::kRequest, now_us);
    }
    return;
  }
  if (state_ != State::kReady) return;
  if (move_target_) {
    request(pc::set_motion_framp(id, *move_target_), Pending::kMove, now_us);
    last_move_target_ = *move_target_;
    move_sent_us_ = now_us;
    move_target_.reset();
    return;
  }
  if (now_us >= next_poll_us_ - poll_slack_us()) {
    const std::int64_t period = poll_period_us();
    next_poll_us_ += period;
    if (next_poll_us_ + poll_slack_us() < now_us) next_poll_us_ = now_us + period;  // fell behind
    request(pc::get_extended(id, pc::par::kExtendedState), Pending::kPoll, now_us);
  }
}

}  // namespace lasercamd

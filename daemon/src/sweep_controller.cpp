#include "sweep_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lasercamd {
namespace sick = lasercam::sick;

SweepController::SweepController(SweepConfig config, lasercam::DaemonClock clock, SweepSink& sink,
                                 TiltCommand& tilt)
    : cfg_(config), clock_(clock), sink_(sink), tilt_(tilt) {
  // Every buffer the hot path touches is sized here, once.
  for (auto& s : slots_) {
    s.msg.range_m.reserve(sick::kMaxValues);
    s.msg.reflectivity.reserve(sick::kMaxValues);
    s.msg.code.reserve(sick::kMaxValues);
  }
}

std::int64_t SweepController::last_reading_us() const {
  if (hist_count_ == 0) return std::numeric_limits<std::int64_t>::min();
  return hist_[(hist_head_ + kTiltHistory - 1) % kTiltHistory].t_us;
}

const SweepController::Move* SweepController::model_for(std::int64_t t) const {
  for (const Move& m : moves_) {
    if (m.usable(cfg_.model_spread_us) && static_cast<double>(t) >= static_cast<double>(m.t_cmd_us) &&
        static_cast<double>(t) <= m.end_us()) {
      return &m;
    }
  }
  return nullptr;
}

void SweepController::start_move(float target, std::int64_t now_us) {
  if (cfg_.ramp_velocity_rad_s > 0 && cfg_.ramp_acceleration_rad_s2 > 0) {
    move_idx_ = (move_idx_ + 1) % moves_.size();
    Move& m = moves_[move_idx_];
    m = Move{};
    m.valid = true;
    m.t_cmd_us = now_us;
    const auto from = tilt_at(now_us);
    m.traj = Trapezoid{from ? *from : target_, target, cfg_.ramp_velocity_rad_s,
                       cfg_.ramp_acceleration_rad_s2};
  }
  tilt_.tilt_move_to(target);
}

void SweepController::cut_move(std::int64_t t_us) {
  Move& m = moves_[move_idx_];
  if (m.valid) m.cut_us = std::min(m.cut_us, static_cast<double>(t_us));
}

void SweepController::fit_move(const TiltReading& r) {
  Move& m = moves_[move_idx_];
  if (!m.valid || r.mono_us < m.t_cmd_us || static_cast<double>(r.mono_us) > m.cut_us) return;
  if (r.state & lasercam::powercube::state::kError) return;
  const double margin = 0.002;  // positions at the ends say nothing about time
  const double x = m.traj.sign() * (r.position_rad - m.traj.p0);
  if (x < margin || x > m.traj.distance() - margin) return;
  const double sampled = static_cast<double>(r.mono_us - r.round_trip_us / 2 + cfg_.request_tx_us);
  const double d = sampled - static_cast<double>(m.t_cmd_us) - m.traj.time_at(r.position_rad) * 1e6;
  const bool was_usable = m.usable(cfg_.model_spread_us);
  // Only readings answered about as fast as ever: the others were delayed somewhere.
  if (r.round_trip_us <= rt_floor_us_ + kRtSlackUs) {
    m.trusted_min_us = std::min(m.trusted_min_us, d);
    m.trusted_max_us = std::max(m.trusted_max_us, d);
    m.delay_us = m.trusted_max_us;
    ++m.trusted;
  }
  if (!was_usable && m.usable(cfg_.model_spread_us)) ++models_used_;
}

std::optional<float> SweepController::tilt_at(std::int64_t t) const {
  if (const Move* m = model_for(t)) {
    return static_cast<float>(m->traj.position((static_cast<double>(t) - m->start_us()) / 1e6));
  }
  // After a completed (modelled, not faulted) move the arm rests at its target.
  if (const Move& m = moves_[move_idx_]; m.usable(cfg_.model_spread_us) && m.cut_us > 1e17 &&
                                         static_cast<double>(t) > m.end_us()) {
    return static_cast<float>(m.traj.p1);
  }
  if (hist_count_ == 0) return std::nullopt;
  for (const bool only_trusted : {true, false}) {
    // Newest first: scans ask about the recent past.
    const Reading* newer = nullptr;
    const Reading* older = nullptr;
    for (std::size_t k = 0; k < hist_count_; ++k) {
      const Reading& r = hist_[(hist_head_ + kTiltHistory - 1 - k) % kTiltHistory];
      if (only_trusted && !trusted(r)) continue;
      if (r.t_us <= t) {
        older = &r;
        break;
      }
      newer = &r;
    }
    if (only_trusted) {
      const std::int64_t span = (newer ? newer->t_us : t) - (older ? older->t_us : t);
      if (!newer || !older || span > 200'000) continue;
    }
    // Without readings close around t (the module homing after a fault, a lost device) the
    // tilt is unknown: better none than a guess.
    constexpr std::int64_t kNear = 60'000, kSpan = 150'000;
    if (!older) {
      if (newer->t_us - t > kNear) return std::nullopt;
      return newer->pos;
    }
    if (!newer) {
      // After the last reading: known only if the arm was at rest.
      if (t - older->t_us > kNear || older->moving) return std::nullopt;
      return older->pos;
    }
    if (newer->t_us - older->t_us > kSpan) return std::nullopt;
    if (newer->t_us == older->t_us) return older->pos;
    const double a = static_cast<double>(t - older->t_us) / static_cast<double>(newer->t_us - older->t_us);
    return static_cast<float>(older->pos + a * (newer->pos - older->pos));
  }
  return std::nullopt;
}

float SweepController::target_after(float t) const {
  return std::fabs(t - cfg_.tilt_min_rad) < std::fabs(t - cfg_.tilt_max_rad) ? cfg_.tilt_max_rad
                                                                              : cfg_.tilt_min_rad;
}

void SweepController::on_scan(const sick::Scan& scan, const ScanTiming& timing,
                              std::int64_t now_us) {
  if (count_ == kScanQueue) {
    // Tilt readings stopped coming: publish the oldest with what is known.
    publish_slot(slots_[head_]);
    head_ = (head_ + 1) % kScanQueue;
    --count_;
  }
  Slot& s = slots_[(head_ + count_) % kScanQueue];
  ++count_;
  const auto& g = timing.geometry;
  auto& m = s.msg;
  m.utime = clock_.from_monotonic_us(timing.first_beam_mono_us);
  m.sweep_id = -1;
  m.start_angle_rad = static_cast<float>(g.start_angle_rad);
  m.angle_step_rad = static_cast<float>(g.step_rad);
  m.beam_dt_s = static_cast<float>(g.beam_dt_s);
  m.interlace = static_cast<std::int8_t>(g.interlace);
  m.revolution_s = static_cast<float>(g.revolution_s);
  m.measuring_mode = static_cast<std::int8_t>(cfg_.measuring_mode);
  m.units_mm = scan.units_mm ? 1 : 0;
  m.telegram_latency_us = timing.latency_us;
  m.nbeams = static_cast<std::int16_t>(scan.count);
  const auto n = static_cast<std::size_t>(scan.count);
  m.range_m.resize(n);
  m.reflectivity.resize(n);
  m.code.resize(n);
  for (std::size_t j = 0; j < n; ++j) {
    m.range_m[j] = scan.range_m[j];
    m.reflectivity[j] = static_cast<std::int8_t>(scan.flags[j]);
    m.code[j] = static_cast<std::int8_t>(scan.code[j]);
  }
  s.mid_mono_us = timing.first_beam_mono_us + static_cast<std::int64_t>(std::llround(g.mid_time_s() * 1e6));
  s.arrival_mono_us = timing.arrival_mono_us;
  process_scans(now_us, false);
}

void SweepController::publish_slot(Slot& s) {
  const auto tilt = tilt_at(s.mid_mono_us);
  s.msg.tilt_mid_rad = tilt ? *tilt : std::numeric_limits<float>::quiet_NaN();
  s.msg.sweep_id = -1;
  for (Sweep* w : {&sweep_, &closing_}) {
    if (w->valid && s.mid_mono_us >= w->start_us && s.mid_mono_us <= w->end_us) {
      s.msg.sweep_id = w->id;
      if (w->nscans++ == 0) w->first_seq = scan_seq_;
      break;
    }
  }
  s.msg.seq = scan_seq_++;
  sink_.publish_scan(s.msg);
}

bool SweepController::in_unfitted_move(const Slot& s) const {
  const Move& m = moves_[move_idx_];
  return m.valid && !m.usable(cfg_.model_spread_us) && s.mid_mono_us >= m.t_cmd_us &&
         phase_ != Phase::kDwelling;
}

void SweepController::process_scans(std::int64_t now_us, bool flush) {
  const std::int64_t last = last_reading_us();
  while (count_ > 0) {
    Slot& s = slots_[head_];
    const bool unfitted = in_unfitted_move(s);
    const std::int64_t age = now_us - s.arrival_mono_us;
    const bool ready = flush || age >= (unfitted ? cfg_.model_hold_us : cfg_.scan_hold_us) ||
                       (last >= s.mid_mono_us && !unfitted);
    if (!ready) break;
    publish_slot(s);
    const std::int64_t mid = s.mid_mono_us;
    head_ = (head_ + 1) % kScanQueue;
    --count_;
    maybe_close(now_us, mid);
  }
  maybe_close(now_us, std::numeric_limits<std::int64_t>::min());
}

void SweepController::maybe_close(std::int64_t now_us, std::int64_t processed_mid_us) {
  if (!closing_.valid) return;
  if (processed_mid_us <= closing_.end_us && now_us <= closing_.end_us + cfg_.sweep_close_us) return;
  sweep_msg_.sweep_id = closing_.id;
  sweep_msg_.start_utime = clock_.from_monotonic_us(closing_.start_us);
  sweep_msg_.end_utime = clock_.from_monotonic_us(closing_.end_us);
  sweep_msg_.start_tilt_rad = closing_.start_tilt;
  sweep_msg_.end_tilt_rad = closing_.end_tilt;
  sweep_msg_.nscans = closing_.nscans;
  sweep_msg_.first_scan_seq = closing_.first_seq;
  sweep_msg_.image_utime = closing_.image_utime;
  closing_.valid = false;
  ++sweeps_closed_;
  sink_.publish_sweep(sweep_msg_);
}

void SweepController::end_sweep(std::int64_t t_us, float tilt) {
  if (!sweep_.valid) return;
  if (closing_.valid) maybe_close(std::numeric_limits<std::int64_t>::max(), std::numeric_limits<std::int64_t>::max());
  sweep_.end_us = t_us;
  sweep_.end_tilt = tilt;
  // The arm left its start limit when the fitted model says, not when it was asked to.
  const Move& m = moves_[move_idx_];
  if (m.usable(cfg_.model_spread_us) && m.t_cmd_us == sweep_.start_us) {
    sweep_.start_us = std::llround(m.start_us());
  }
  closing_ = sweep_;
  sweep_.valid = false;
}

void SweepController::on_tilt(const TiltReading& r, std::int64_t now_us) {
  // An error state stops the arm: the move's model holds up to the reading before this one.
  if (r.state & lasercam::powercube::state::kError) cut_move(last_reading_us());
  hist_[hist_head_] = {r.mono_us, r.position_rad, r.round_trip_us,
                       (r.state & lasercam::powercube::state::kMotion) != 0};
  hist_head_ = (hist_head_ + 1) % kTiltHistory;
  if (hist_count_ < kTiltHistory) ++hist_count_;
  rt_floor_us_ = r.round_trip_us;
  for (std::size_t k = 0; k < hist_count_; ++k) rt_floor_us_ = std::min(rt_floor_us_, hist_[k].rt_us);
  fit_move(r);

  tilt_msg_.utime = clock_.from_monotonic_us(r.mono_us);
  tilt_msg_.seq = tilt_seq_++;
  tilt_msg_.position_rad = r.position_rad;
  tilt_msg_.velocity_rad_s = r.velocity_rad_s;
  tilt_msg_.state = static_cast<std::int32_t>(r.state);
  tilt_msg_.round_trip_us = r.round_trip_us;
  tilt_msg_.sweep_id = sweeping() ? sweep_.id : -1;
  sink_.publish_tilt(tilt_msg_);

  if (phase_ == Phase::kPositioning || phase_ == Phase::kSweeping) {
    const bool still = (r.state & lasercam::powercube::state::kMotion) == 0;
    if (still && std::fabs(r.position_rad - target_) < cfg_.arrive_tolerance_rad) {
      if (phase_ == Phase::kSweeping) {
        // The move's end from its model when it has one, else this reading.
        const Move& m = moves_[move_idx_];
        std::int64_t end = r.mono_us;
        if (m.usable(cfg_.model_spread_us)) end = std::min<std::int64_t>(end, std::llround(m.end_us()));
        end_sweep(end, r.position_rad);
      }
      phase_ = Phase::kDwelling;
      at_limit_us_ = r.mono_us;
      image_taken_ = false;
    }
  }
  process_scans(now_us, false);
}

void SweepController::on_tilt_fault(std::int64_t now_us) {
  cut_move(last_reading_us());
  if (sweeping()) {
    const auto t = tilt_at(last_reading_us());
    end_sweep(std::max(last_reading_us(), sweep_.start_us), t ? *t : 0.0f);
  }
  phase_ = Phase::kWaitingTilt;
  process_scans(now_us, false);
}

void SweepController::nod(std::int64_t now_us) {
  switch (phase_) {
    case Phase::kWaitingTilt:
      if (tilt_.tilt_ready()) {
        target_ = cfg_.start_at_min ? cfg_.tilt_min_rad : cfg_.tilt_max_rad;
        start_move(target_, now_us);
        phase_ = Phase::kPositioning;
      }
      break;
    case Phase::kDwelling: {
      if (!tilt_.tilt_ready()) break;
      const std::int64_t waited = now_us - at_limit_us_;
      if (waited < cfg_.dwell_us) break;
      if (cfg_.camera_enabled && !image_taken_ && waited < cfg_.image_timeout_us) break;
      if (cfg_.camera_enabled && !image_taken_) ++images_missed_;
      sweep_ = Sweep{};
      sweep_.valid = true;
      sweep_.id = next_sweep_id_++;
      sweep_.start_us = now_us;
      const auto t = tilt_at(now_us);
      sweep_.start_tilt = t ? *t : target_;
      sweep_.image_utime = image_taken_ ? next_image_utime_ : 0;
      target_ = target_after(target_);
      start_move(target_, now_us);
      phase_ = Phase::kSweeping;
      break;
    }
    default:
      break;
  }
}

void SweepController::tick(std::int64_t now_us) {
  process_scans(now_us, false);
  nod(now_us);
}

std::int64_t SweepController::next_due_us() const {
  std::int64_t due = std::numeric_limits<std::int64_t>::max();
  if (count_ > 0) {
    // A scan whose wait for its tilt is over goes out at the next event (the next telegram,
    // a reading) if one comes within kSlackUs, else then: a wake-up saved per scan when no
    // tilt comes (no tilt unit), for a scan that is already 250 ms late.
    constexpr std::int64_t kSlackUs = 30'000;
    const Slot& s = slots_[head_];
    due = s.arrival_mono_us + (in_unfitted_move(s) ? cfg_.model_hold_us : cfg_.scan_hold_us) + kSlackUs;
  }
  // maybe_close: "now > end + sweep_close_us".
  if (closing_.valid) due = std::min(due, closing_.end_us + cfg_.sweep_close_us + 1);
  if (phase_ == Phase::kDwelling && tilt_.tilt_ready()) {
    std::int64_t wait = cfg_.dwell_us;
    if (cfg_.camera_enabled && !image_taken_) wait = std::max(wait, cfg_.image_timeout_us);
    due = std::min(due, at_limit_us_ + wait);
  }
  return due;
}

std::optional<FrameUse> SweepController::offer_frame(std::int64_t exposure_start_mono_us,
                                                     std::int32_t exposure_us) {
  if (phase_ != Phase::kDwelling || image_taken_ ||
      exposure_start_mono_us < at_limit_us_ + cfg_.image_guard_us) {
    return std::nullopt;
  }
  FrameUse use;
  use.sweep_id = next_sweep_id_;
  const auto t = tilt_at(exposure_start_mono_us + exposure_us / 2);
  use.tilt_rad = t ? *t : target_;
  return use;
}

void SweepController::frame_used(lasercam::Utime image_utime) {
  image_taken_ = true;
  next_image_utime_ = image_utime;
}

}  // namespace lasercamd

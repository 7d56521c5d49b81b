// The sweep controller: pure logic between the drivers and the publisher. It
//   - nods the tilt unit (positioning move to the first limit, then FRAMP from limit to
//     limit; one move = one sweep, ids 0, 1, 2, ...), dwelling at each limit until a camera
//     frame whose exposure starts after the arm arrived has been taken as the next sweep's
//     image (or a timeout, or at once without a camera);
//   - keeps the recent tilt readings and gives each scan the tilt at its mid-scan time,
//     interpolated between the readings around it (a scan waits, briefly, for the reading
//     after its middle), and the id of the sweep whose move contains that time (-1 otherwise);
//   - closes each sweep with a sweep_t once every scan of it has been published.
// Times in are CLOCK_MONOTONIC microseconds; messages out carry daemon-clock utimes.
// No allocation per scan: the scan messages are a preallocated ring.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "lasercam/clock.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/sick.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"
#include "powercube_driver.hpp"
#include "sick_driver.hpp"
#include "trapezoid.hpp"

namespace lasercamd {

struct SweepConfig {
  float tilt_min_rad = -0.6f;
  float tilt_max_rad = 0.3f;
  bool start_at_min = true;             // the first sweep goes from min to max
  std::int64_t dwell_us = 250'000;      // at least this long at each limit
  std::int64_t image_timeout_us = 1'000'000;  // give up waiting for a frame
  // A frame is the next sweep's image only when its exposure starts at least this long after
  // the reading that showed the arm at the limit: a camera's stamps may lag its exposure by
  // tens of milliseconds, and the arm follows the module's profile (whose end clears the
  // motion bit) late, so an earlier frame may have been exposed before the arm, or the
  // robot, had stopped.
  std::int64_t image_guard_us = 50'000;
  bool camera_enabled = true;
  float arrive_tolerance_rad = 0.0052359877f;  // |position - target| for "arrived" (motion bit clear)
  std::int64_t scan_hold_us = 250'000;  // longest a scan waits for the reading after its middle
  std::int64_t model_hold_us = 500'000;  // ... or, early in a move, for the move's model
  std::int64_t sweep_close_us = 300'000;  // longest a SWEEP waits for late scans
  std::uint8_t measuring_mode = 0x03;
  // The FRAMP profile the module was given (0: no model, tilt by interpolation only). With
  // it, the tilt during a move is the trapezoid, started at the FRAMP request plus a delay
  // fitted to the readings (the upper envelope of what each reading allows: a reading is
  // sampled no earlier than its request has arrived, request_tx_us after it was sent).
  double ramp_velocity_rad_s = 0;
  double ramp_acceleration_rad_s2 = 0;
  std::int64_t request_tx_us = 1823;   // a 7-byte PowerCube request at 38400 baud
  std::int64_t model_spread_us = 6000;  // trusted readings disagreeing more: model rejected
};

// What the controller publishes (the LCM publisher in the daemon, a recorder in tests).
class SweepSink {
 public:
  virtual ~SweepSink() = default;
  virtual void publish_scan(const lasercam::laser_scan_t& m) = 0;
  virtual void publish_tilt(const lasercam::tilt_state_t& m) = 0;
  virtual void publish_sweep(const lasercam::sweep_t& m) = 0;
};

// The tilt unit as the controller commands it.
class TiltCommand {
 public:
  virtual ~TiltCommand() = default;
  [[nodiscard]] virtual bool tilt_ready() const = 0;
  virtual void tilt_move_to(float target_rad) = 0;
};

struct FrameUse {
  std::int32_t sweep_id = -1;
  float tilt_rad = 0;
};

class SweepController {
 public:
  static constexpr std::size_t kScanQueue = 32;
  static constexpr std::size_t kTiltHistory = 1024;

  SweepController(SweepConfig config, lasercam::DaemonClock clock, SweepSink& sink,
                  TiltCommand& tilt);

  void on_scan(const lasercam::sick::Scan& scan, const ScanTiming& timing, std::int64_t now_us);
  void on_tilt(const TiltReading& r, std::int64_t now_us);
  void on_tilt_fault(std::int64_t now_us);
  // Publishes the scans whose wait is over, closes a sweep whose late scans are in, starts the
  // next move when the dwell is over. Call after every event and at next_due_us().
  void tick(std::int64_t now_us);
  // When tick() next has something to do on its own (a scan's longest wait, up to 30 ms
  // late, a sweep's close, a dwell's end); INT64_MAX when only an event (a reading, a frame,
  // the tilt unit becoming ready) can move it on.
  [[nodiscard]] std::int64_t next_due_us() const;
  // A camera frame arrived: should it be published, and as what? (Then call frame_used.)
  std::optional<FrameUse> offer_frame(std::int64_t exposure_start_mono_us,
                                      std::int32_t exposure_us);
  void frame_used(lasercam::Utime image_utime);

  // Tilt at a time, interpolated (clamped to the readings held) between the nearest trusted
  // readings (round trip near the best seen) when they are at most 200 ms apart, else between
  // the nearest readings; nullopt without readings within 60 ms of t, or when the readings
  // around t are more than 150 ms apart (no guess across a gap).
  [[nodiscard]] std::optional<float> tilt_at(std::int64_t mono_us) const;

  enum class Phase : std::uint8_t { kWaitingTilt, kPositioning, kDwelling, kSweeping };
  [[nodiscard]] Phase phase() const { return phase_; }
  [[nodiscard]] std::int32_t current_sweep() const { return sweeping() ? sweep_.id : -1; }
  [[nodiscard]] std::int64_t scans_published() const { return scan_seq_; }
  [[nodiscard]] std::int64_t tilt_published() const { return tilt_seq_; }
  [[nodiscard]] std::int64_t sweeps_closed() const { return sweeps_closed_; }
  [[nodiscard]] std::int64_t scans_dropped() const { return scans_dropped_; }
  [[nodiscard]] std::int64_t images_missed() const { return images_missed_; }
  // Moves whose trapezoid model was used / rejected (diagnostics).
  [[nodiscard]] std::int64_t models_used() const { return models_used_; }

 private:
  struct Slot {
    lasercam::laser_scan_t msg;
    std::int64_t mid_mono_us = 0;
    std::int64_t arrival_mono_us = 0;
  };
  struct Sweep {
    std::int32_t id = -1;
    std::int64_t start_us = 0;
    std::int64_t end_us = INT64_MAX;  // open while moving
    float start_tilt = 0;
    float end_tilt = 0;
    std::int32_t nscans = 0;
    std::int64_t first_seq = -1;
    std::int64_t image_utime = 0;
    bool valid = false;
  };
  [[nodiscard]] bool sweeping() const { return phase_ == Phase::kSweeping; }
  // A queued scan in a move whose model is not fitted yet waits for the model (model_hold_us),
  // else for the reading after its middle (scan_hold_us at most).
  [[nodiscard]] bool in_unfitted_move(const Slot& s) const;
  void process_scans(std::int64_t now_us, bool flush);
  void publish_slot(Slot& s);
  void maybe_close(std::int64_t now_us, std::int64_t processed_mid_us);
  void end_sweep(std::int64_t t_us, float tilt);
  void nod(std::int64_t now_us);
  [[nodiscard]] std::int64_t last_reading_us() const;
  [[nodiscard]] float target_after(float t) const;

  struct Move {
    bool valid = false;
    std::int64_t t_cmd_us = 0;
    Trapezoid traj;
    double delay_us = -1e18;  // fitted start delay after t_cmd
    double trusted_min_us = 1e18, trusted_max_us = -1e18;
    int trusted = 0;
    double cut_us = 1e18;  // the module faulted: the model holds only up to here
    [[nodiscard]] bool usable(std::int64_t spread_us) const {
      return valid && trusted >= 5 && trusted_max_us - trusted_min_us <= static_cast<double>(spread_us);
    }
    [[nodiscard]] double start_us() const { return static_cast<double>(t_cmd_us) + delay_us; }
    [[nodiscard]] double end_us() const { return std::min(cut_us, start_us() + traj.duration() * 1e6); }
  };
  void start_move(float target, std::int64_t now_us);
  void cut_move(std::int64_t t_us);
  void fit_move(const TiltReading& r);
  [[nodiscard]] const Move* model_for(std::int64_t t_us) const;
  std::array<Move, 2> moves_{};
  std::size_t move_idx_ = 0;
  std::int64_t models_used_ = 0;

  SweepConfig cfg_;
  lasercam::DaemonClock clock_;
  SweepSink& sink_;
  TiltCommand& tilt_;

  std::array<Slot, kScanQueue> slots_;
  std::size_t head_ = 0, count_ = 0;
  struct Reading {
    std::int64_t t_us;
    float pos;
    std::int32_t rt_us;
    bool moving;  // the motion bit was set
  };
  // Readings whose round trip is well above the recent best are stamped less surely (the
  // module answered late): interpolation skips them when better ones are near.
  std::int32_t rt_floor_us_ = 0;
  [[nodiscard]] bool trusted(const Reading& r) const { return r.rt_us <= rt_floor_us_ + kRtSlackUs; }
  static constexpr std::int32_t kRtSlackUs = 4'000;
  std::array<Reading, kTiltHistory> hist_{};
  std::size_t hist_head_ = 0, hist_count_ = 0;

  Phase phase_ = Phase::kWaitingTilt;
  float target_ = 0;
  std::int64_t at_limit_us_ = 0;
  bool image_taken_ = false;
  std::int64_t next_image_utime_ = 0;
  std::int32_t next_sweep_id_ = 0;
  Sweep sweep_;     // in progress (phase kSweeping) or the last one
  Sweep closing_;   // ended, its sweep_t not yet published
  lasercam::tilt_state_t tilt_msg_;
  lasercam::sweep_t sweep_msg_;
  std::int64_t scan_seq_ = 0;
  std::int64_t tilt_seq_ = 0;
  std::int64_t sweeps_closed_ = 0;
  std::int64_t scans_dropped_ = 0;
  std::int64_t images_missed_ = 0;
};

}  // namespace lasercamd

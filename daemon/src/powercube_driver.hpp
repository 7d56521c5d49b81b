// The PowerCube tilt driver: a pure state machine over a Link, driven by the bytes read and
// the time (CLOCK_MONOTONIC microseconds). One request at a time (RS-232 is half duplex for
// this protocol). Bring-up: find the module (get version), read its state, reset if it
// reports an error, home (poll the state until "home ok"), set the ramp velocity and
// acceleration; then it is ready and moves with FRAMP when asked (move_to), polling the
// extended state (0x62: position and short state) at `poll_hz`, each reading stamped at the
// midpoint of its request and reply. An error bit, or `max_timeouts` requests in a row without
// a reply (a lost device): halt, reset, re-home, resume, counted.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "lasercam/powercube.hpp"
#include "link.hpp"

namespace lasercamd {

struct PowerCubeDriverConfig {
  std::uint8_t module_id = 11;
  double ramp_velocity_rad_s = 0.35;
  double ramp_acceleration_rad_s2 = 0.7;
  double poll_hz = 50.0;
  std::int64_t reply_timeout_us = 100'000;
  std::int64_t home_timeout_us = 30'000'000;
  int max_timeouts = 5;
};

struct TiltReading {
  std::int64_t mono_us = 0;       // midpoint of request and reply
  std::int32_t round_trip_us = 0;
  float position_rad = 0;
  float velocity_rad_s = 0;       // from consecutive readings
  std::uint32_t state = 0;        // 0x27 bit layout (built from the short state)
};

class TiltListener {
 public:
  virtual ~TiltListener() = default;
  virtual void on_tilt(const TiltReading& r) = 0;
  // The module faulted or vanished: any move in progress is void.
  virtual void on_tilt_fault() {}
};

struct PowerCubeCounters {
  std::uint64_t readings = 0;
  std::uint64_t errors = 0;      // error states seen
  std::uint64_t recoveries = 0;  // halt-reset-home cycles completed
  std::uint64_t timeouts = 0;
  std::uint64_t bad_frames = 0;  // bad BCC or malformed
};

class PowerCubeDriver {
 public:
  enum class State : std::uint8_t {
    kClosed, kFinding, kCheckingState, kHalting, kResetting, kHoming, kWaitingHome,
    kSettingRampVelocity, kSettingRampAcceleration, kReady,
  };

  PowerCubeDriver(PowerCubeDriverConfig config, Link& link, TiltListener& listener);

  void start(std::int64_t now_us);
  void stop();
  void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us);
  void tick(std::int64_t now_us);
  // When tick() next has something to do (a reply's deadline, the next poll, a move or retry
  // to send: 0); INT64_MAX when only bytes can move it on. The daemon sleeps until then.
  [[nodiscard]] std::int64_t next_due_us() const;
  // From when tick() is welcome if the daemon is awake anyway (at most next_due_us()): a
  // position poll may go out up to a quarter of its period either side of its slot, so that it
  // rides on a wake-up the daemon has for something else (a telegram, a frame) when one falls
  // in that window, and the daemon wakes for it at the window's end otherwise. The slots stay
  // `1 / poll_hz` apart, so the rate is poll_hz exactly; readings are 0.5 to 1.5 periods apart.
  [[nodiscard]] std::int64_t next_welcome_us() const;

  // Ready: homed and configured; readings flow.
  [[nodiscard]] bool ready() const { return state_ == State::kReady; }
  // A FRAMP to target (sent before the next poll). Ignored unless ready.
  void move_to(float target_rad);
  // Sends halt now (shutdown).
  void send_halt();

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] const char* state_name() const;
  [[nodiscard]] bool recovering() const { return recovering_; }
  [[nodiscard]] const PowerCubeCounters& counters() const { return counters_; }
  [[nodiscard]] const std::string& last_error() const { return last_error_; }
  // Wire bytes still to come, at the least, for the reply to the position poll in flight: its
  // frame cannot be shorter (escapes only add bytes), so a reader that sleeps for that many
  // byte times is never late for its end. 0 when no poll is awaited or its size is reached.
  [[nodiscard]] std::size_t poll_reply_bytes_missing() const {
    return pending_ == Pending::kPoll && reply_bytes_ < poll_reply_min_wire_ ? poll_reply_min_wire_ - reply_bytes_ : 0;
  }
  // Wire bytes still to cross the line before the poll's reply can be complete: the request
  // itself too while nothing of the reply has been read (it was written at
  // request_sent_us()). 0 as poll_reply_bytes_missing().
  [[nodiscard]] std::size_t poll_bytes_to_reply() const {
    const std::size_t m = poll_reply_bytes_missing();
    return m > 0 && reply_bytes_ == 0 ? m + request_wire_ : m;
  }
  [[nodiscard]] std::int64_t request_sent_us() const { return sent_us_; }
  // Time the last FRAMP request was written (its reply confirmed it).
  [[nodiscard]] std::int64_t last_move_sent_us() const { return move_sent_us_; }

 private:
  enum class Pending : std::uint8_t { kNone, kRequest, kPoll, kState, kMove };
  void enter(State s, std::int64_t now_us);
  void request(const lasercam::powercube::Message& m, Pending what, std::int64_t now_us);
  void handle(const lasercam::powercube::Message& m, std::int64_t now_us);
  void handle_reply(const lasercam::powercube::Reply& r, std::int64_t now_us);
  void fault(const std::string& why, std::int64_t now_us, bool count_error);
  [[nodiscard]] std::int64_t poll_period_us() const {
    return static_cast<std::int64_t>(1e6 / cfg_.poll_hz);
  }
  [[nodiscard]] std::int64_t poll_slack_us() const { return poll_period_us() / 4; }
  // Polling when ready with nothing else to send: the case where the slot's window applies.
  [[nodiscard]] bool polling_idle() const {
    return state_ == State::kReady && pending_ == Pending::kNone && !retry_ && !move_target_;
  }

  PowerCubeDriverConfig cfg_;
  Link& link_;
  TiltListener& listener_;
  lasercam::powercube::Decoder decoder_;
  State state_ = State::kClosed;
  Pending pending_ = Pending::kNone;
  std::int64_t sent_us_ = 0;
  std::size_t reply_bytes_ = 0;  // bytes read since the request in flight was sent
  std::size_t request_wire_ = 0;  // the request in flight's size on the wire
  std::size_t poll_reply_min_wire_ = 0;
  std::int64_t deadline_us_ = 0;
  std::int64_t next_poll_us_ = 0;
  std::int64_t home_deadline_us_ = 0;
  std::int64_t move_sent_us_ = 0;
  int consecutive_timeouts_ = 0;
  // After a timeout, replies are ignored for a while: a late reply to the old request must not
  // pass for the reply to a new one (a stale position with a fresh stamp).
  std::int64_t quiet_until_us_ = 0;
  bool retry_ = false;
  bool recovering_ = false;
  std::optional<float> move_target_;
  float last_move_target_ = 0;
  std::uint32_t state_bits_ = 0;
  bool have_last_ = false;
  TiltReading last_;
  PowerCubeCounters counters_;
  std::string last_error_;
};

}  // namespace lasercamd

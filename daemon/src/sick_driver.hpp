// The SICK LMS 2xx driver: a pure state machine over a Link, driven by the bytes read and the
// time (CLOCK_MONOTONIC microseconds). Bring-up, as the issue asks:
//   probe the scanner's baud (the configured rate first, then 9600, 38400, 19200, 500000:
//   a status request, or any telegram, answered), stop a stream in progress (0x20 0x25),
//   switch to the configured baud (0x20 0x4x, the reply at the old rate, then the port),
//   set the variant (0x3B), read the configuration (0x74) and write it (installation mode
//   0x20 0x00 + password, then 0x77) only when the measuring mode or units differ (EEPROM),
//   start streaming (0x20 0x24).
// Streaming: every B0 telegram is decoded and handed to the listener with its timing:
//   last beam = arrival of the telegram's last byte - its transmission time at the current
//   baud - the configured host latency; first beam = last beam - the scan's sweep duration.
// The estimate is then put on the mirror's grid (scan_clock.hpp): transmission delays on
// the host (a loaded machine, a busy line) only ever make telegrams late.
// Telegrams with a bad CRC never reach the listener (the framer drops them); they are counted.
// No valid scan for `stall_periods` scan periods: re-initialise (from probing).
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "lasercam/rig.hpp"
#include "lasercam/sick.hpp"
#include "link.hpp"
#include "scan_clock.hpp"

namespace lasercamd {

struct SickDriverConfig {
  int baud = 500000;
  int fov_deg = 180;
  int resolution_cdeg = 50;
  std::uint8_t measuring_mode = 0x03;
  bool units_mm = true;
  std::string password = "SICK_LMS";
  std::int64_t latency_us = 0;          // fixed host-side latency (USB adapters)
  std::int64_t reply_timeout_us = 500'000;
  std::int64_t mode_timeout_us = 3'000'000;     // mode changes (reference: up to ~3 s)
  std::int64_t config_timeout_us = 15'000'000;  // EEPROM writes
  int retries = 3;
  int stall_periods = 10;               // scan periods without a valid scan -> re-initialise
  bool grid_timing = true;              // put scans on the mirror's grid (ScanClock)
  int warmup_scans = 16;                // after (re)starting a stream: lock the grid, publish none
  bool realtime_index = true;           // ask for the real-time index in scans (config byte 4)
  std::int64_t baud_settle_us = 40'000;  // after switching the port's rate
};

// When a scan's beams were swept, on CLOCK_MONOTONIC.
struct ScanTiming {
  std::int64_t arrival_mono_us = 0;     // the telegram's last byte
  std::int64_t first_beam_mono_us = 0;
  std::int64_t last_beam_mono_us = 0;
  lasercam::ScanGeometry geometry;
  std::int32_t latency_us = 0;          // arrival - last beam
};

class SickListener {
 public:
  virtual ~SickListener() = default;
  virtual void on_scan(const lasercam::sick::Scan& scan, const ScanTiming& timing) = 0;
};

struct SickCounters {
  std::uint64_t scans = 0;
  std::uint64_t warmup_scans = 0;  // decoded but held back while the grid locks
  std::uint64_t bad_scans = 0;  // good CRC but undecodable (count word, units)
  std::uint64_t reinits = 0;
  std::uint64_t eeprom_writes = 0;
  std::uint64_t timeouts = 0;
  std::uint64_t naks = 0;
};

class SickDriver {
 public:
  enum class State : std::uint8_t {
    kClosed, kProbing, kStopping, kSwitchingBaud, kConfirmingBaud, kSettingVariant,
    kReadingConfig, kInstallMode, kWritingConfig, kStarting, kStreaming,
  };

  SickDriver(SickDriverConfig config, Link& link, SickListener& listener);

  // The port was (re)opened at `port_baud`: start the bring-up.
  void start(std::int64_t now_us, int port_baud);
  // The port is gone.
  void stop();
  void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us);
  void tick(std::int64_t now_us);
  // When tick() next has something to do (a reply's deadline, the baud settling, the stall
  // check of a stream); INT64_MAX when only bytes can move it on. The daemon sleeps until then.
  [[nodiscard]] std::int64_t next_due_us() const;
  // Streaming on the grid: the earliest time the next telegram can be complete (the last
  // scan's last beam on the grid + a scan period + the telegram's transmission + the host
  // latency); 0 when not known. Never later than the telegram's real end, as the grid is a
  // lower envelope of the arrivals, so a reader that sleeps until then misses nothing.
  [[nodiscard]] std::int64_t next_telegram_end_us() const {
    return state_ == State::kStreaming && framer_.buffered() == 0 ? next_end_us_ : 0;
  }
  // Whether the next telegram's end should be seen as it arrives (its arrival then bounds the
  // scan's time closely) rather than read whole once it is surely complete (one wake-up, but
  // an arrival later than the real one). The grid is the lower envelope of the arrivals, so
  // late ones never move it as long as each window holds close ones: every kExactEvery-th
  // telegram is seen exactly, and every one until the grid is locked and the warm-up is over.
  static constexpr std::uint64_t kExactEvery = 8;
  [[nodiscard]] bool next_telegram_exact() const {
    return !scan_clock_.locked() || warmup_left_ > 0 || telegrams_ % kExactEvery == 0;
  }
  // Sends "stop streaming" (0x20 0x25), for shutdown.
  void send_stop_stream();

  [[nodiscard]] State state() const { return state_; }
  [[nodiscard]] static const char* state_name(State s);
  [[nodiscard]] int baud() const { return baud_; }
  // Bytes still to come for the telegram being received, and how long they take.
  // Only for what looks like the next scan (streaming, the size of the last good one), so
  // that a false start in garbage never delays reading.
  [[nodiscard]] std::size_t bytes_missing() const {
    const std::size_t m = framer_.missing();
    if (state_ != State::kStreaming || m == 0 || framer_.buffered() + m != last_scan_size_) return 0;
    return m;
  }
  [[nodiscard]] std::int64_t tx_time_us(std::size_t bytes) const { return tx_us(bytes); }
  [[nodiscard]] const SickCounters& counters() const { return counters_; }
  [[nodiscard]] const lasercam::sick::FramerCounters& framer_counters() const {
    return framer_.counters();
  }
  [[nodiscard]] const std::string& last_error() const { return last_error_; }
  [[nodiscard]] std::int32_t last_latency_us() const { return last_latency_us_; }

 private:
  void handle(const lasercam::sick::Event& ev, std::int64_t now_us, std::int64_t chunk_end_offset);
  void handle_frame(const lasercam::sick::Frame& f, std::int64_t arrival_us, std::int64_t now_us);
  void handle_scan(const lasercam::sick::Frame& f, std::int64_t arrival_us);
  void enter(State s, std::int64_t now_us);
  void send(const lasercam::sick::Telegram& t, std::uint8_t reply_cmd, std::int64_t timeout_us,
            std::int64_t now_us);
  void resend(std::int64_t now_us);
  void next_probe(std::int64_t now_us);
  void fail(const std::string& why, std::int64_t now_us);
  [[nodiscard]] std::int64_t tx_us(std::size_t bytes) const;
  [[nodiscard]] std::int64_t stall_us() const;

  SickDriverConfig cfg_;
  Link& link_;
  SickListener& listener_;
  lasercam::sick::Framer framer_{lasercam::sick::Framer::Accept::kScanner};
  lasercam::sick::Scan scan_;  // decoded into in place: no allocation per scan
  State state_ = State::kClosed;
  int baud_ = 0;
  std::vector<int> probe_order_;
  std::size_t probe_index_ = 0;
  lasercam::sick::Telegram outstanding_;
  std::uint8_t expect_cmd_ = 0;
  std::int64_t deadline_us_ = 0;
  std::int64_t timeout_us_ = 0;
  int tries_left_ = 0;
  std::int64_t settle_until_us_ = 0;
  std::int64_t last_valid_scan_us_ = 0;
  std::int64_t stream_started_us_ = 0;
  lasercam::sick::Config config_;
  ScanClock scan_clock_;
  int warmup_left_ = 0;
  std::size_t last_scan_size_ = 0;
  std::int64_t next_end_us_ = 0;
  std::uint64_t telegrams_ = 0;  // valid scan telegrams decoded
  SickCounters counters_;
  std::string last_error_;
  std::int32_t last_latency_us_ = 0;
};

// The scan geometry of a telegram with `count` values (the variant that has that many).
[[nodiscard]] std::optional<lasercam::ScanGeometry> geometry_for_count(int count);

}  // namespace lasercamd

// The SICK LMS-200 as seen from its serial port (../shared/reference/sick-lms2xx-protocol.md):
// power-up at 9600 baud, ACK/NAK, baud switching, installation mode, variants, configuration
// with EEPROM write counting, status, type, errors, reset with the 0x90 power-on telegram,
// single scans and continuous streaming paced by the line and the 75 Hz mirror. Each beam is
// cast at the instant the mirror sweeps it. Time is passed in (seconds, CLOCK_MONOTONIC), so
// it runs in tests without a pty. Framing uses lasercam/sick.hpp.
#pragma once

#include <cstdint>
#include <functional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "lasercam/sick.hpp"
#include "lasercam/sim/beam_geometry.hpp"
#include "lasercam/sim/serial_line.hpp"
#include "lasercam/sim/world.hpp"

namespace lasercam::sim {

struct SickOptions {
  std::string type_text = "LMS200;30106;V02.10 ";
  std::string software_version = "V02.10";
  double boot_s = 2.0;           // reset until the 0x90 telegram
  double ack_delay_s = 0.002;    // request received -> ACK
  double reply_delay_s = 0.010;  // ACK -> reply (ordinary requests)
  double mode_change_s = 0.150;  // ACK -> reply for 0x20 mode changes
  double eeprom_write_s = 0.35;  // ACK -> reply for 0x77 (MRPT allows 600 ms)
  bool strict_baud = true;       // bytes at a host baud other than the scanner's are garbage
  std::uint64_t seed = 1;
};

// What the truth writer records for each scan sent.
struct ScanTruth {
  double first_beam_time = 0.0;  // seconds, CLOCK_MONOTONIC
  double mid_time = 0.0;
  double tilt_mid = 0.0;         // rad, the encoder's reading at mid_time (what a daemon knows)
  double true_tilt_mid = 0.0;    // rad, the arm's true angle then (RigError)
  int sweep = -1;
  int nbeams = 0;
  std::vector<double> true_range_m;  // centre ray, 0 where nothing was hit
  std::vector<double> beam_time;     // seconds, per beam
  std::vector<std::uint8_t> mixed;   // 1 where the beam straddled a depth edge
  std::vector<std::uint8_t> reflect; // the reflectivity level sent (0 ordinary)
  std::uint8_t measuring_mode = 0;
  bool units_mm = false;
};

// One scan as the scanner measures it: beam j cast at t0 + g.time_s(j) from the laser's
// true pose then (footprint, range bias, noise, reflectivity of the scene's laser), quantised
// to the units and coded for the measuring mode; returns the raw values (sick::scan_value
// each) and fills `truth`. The emulator's scans and the offline recorder's both come from here.
std::vector<std::uint16_t> cast_scan(const World& world, const SickSweep& g, std::uint8_t mode,
                                     bool units_mm, double t0, std::mt19937_64& rng,
                                     ScanTruth& truth);

struct SickCounters {
  std::uint64_t scans_sent = 0;
  std::uint64_t scans_skipped = 0;  // completed while the line was busy
  std::uint64_t eeprom_writes = 0;
  std::uint64_t naks = 0;
  std::uint64_t requests = 0;
  std::uint64_t garbled_bytes = 0;  // received at the wrong baud
};

class SickEmulator {
 public:
  SickEmulator(World& world, SickOptions options);

  // The unit powers up at t (9600 baud, values on request, configuration kept).
  void power_up(double t, bool send_power_on_telegram);
  // Bytes from the host, received at t; host_baud is the host port's rate (0: unknown).
  void receive(double t, std::span<const std::uint8_t> bytes, int host_baud);
  // Advances time: boot completion, streaming.
  void tick(double t);
  // When tick() next has work (the next scan completes, the boot ends).
  [[nodiscard]] double next_event(double t) const;

  PacedLine& line() { return line_; }
  [[nodiscard]] int baud() const { return baud_; }
  [[nodiscard]] bool streaming() const { return streaming_; }
  [[nodiscard]] const SickCounters& counters() const { return counters_; }
  [[nodiscard]] const sick::Config& config() const { return config_; }
  [[nodiscard]] const SickSweep& geometry() const { return geometry_; }

  std::function<void(const ScanTruth&)> on_scan;  // each scan telegram queued

 private:
  void handle(double t, const sick::Frame& f);
  void send_reply(double t, const sick::Telegram& tg, double delay);
  void send_ack(double t, std::uint8_t byte);
  // Scan i of the mirror: its first beam's time.
  [[nodiscard]] double scan_start(std::int64_t i) const;
  [[nodiscard]] std::int64_t latest_complete(double t) const;
  sick::Telegram build_scan(std::int64_t i);
  [[nodiscard]] std::uint8_t status_byte() const { return 0x10; }
  void set_variant(int angle, int res);

  World& world_;
  SickOptions opt_;
  PacedLine line_;
  sick::Framer framer_{sick::Framer::Accept::kHost};
  std::mt19937_64 rng_;

  int baud_ = 9600;
  int pending_baud_ = 0;       // switch after the reply has gone
  double pending_baud_at_ = 0;
  bool installation_ = false;
  bool streaming_ = false;
  double booting_until_ = -1;  // reset in progress
  double mirror_t0_ = 0;
  std::int64_t last_sent_ = -1;
  std::int64_t single_request_ = -1;  // scan index promised to a 0x30 request
  int angle_deg_ = 180;
  int res_cdeg_ = 50;
  SickSweep geometry_ = *SickSweep::make(180, 50);
  sick::Config config_;
  double busy_reply_until_ = 0;  // replies are sequential
  SickCounters counters_;
};

}  // namespace lasercam::sim

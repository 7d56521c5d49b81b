// Scan time correction on the mirror's grid. The LMS sweeps scan i at t0 + i * P (P = the
// scan period: interlace revolutions of the 75 Hz mirror) and sends each telegram once its
// last beam is swept. The time a telegram is seen on the host, less its transmission time,
// is that instant plus a delay that is never negative (a busy line at low baud rates, the
// kernel, a loaded host): an upper bound. The lower envelope of those bounds over a window,
// on the grid of P, is the mirror's phase; each scan is then put on the grid:
//   k = floor((raw - phase + slack) / P), at least the previous k + 1 (each telegram is a new
//   scan), first beam = phase + k * P.
// Pure; the window is a fixed ring (no allocation).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <optional>

namespace lasercamd {

class ScanClock {
 public:
  static constexpr std::size_t kWindow = 256;  // ~7 s at 37.5 scans/s

  void reset() {
    have_ = false;
    n_ = 0;
    head_ = 0;
    have_index_ = false;
  }
  // The stream restarted (a reconnect, a re-initialisation): the mirror kept turning, so the
  // phase is kept, but scan indices start afresh. A scanner that was power-cycled has a new
  // phase: the first telegram earlier than the old grid allows re-locks (see correct()).
  // A scanner restarted later than the old grid shows as 16 telegrams all late by more than
  // 1 ms: then the grid is dropped and locked afresh on those 16 (the driver publishes none
  // of them: its warm-up).
  void restart() {
    have_index_ = false;
    restarted_ = true;
    probe_left_ = static_cast<int>(kProbe);
    probe_min_us_ = 1e18;
  }
  [[nodiscard]] bool locked() const { return have_ && n_ >= 16; }

  // raw_us: the arrival-based first-beam estimate. Returns the first beam on the grid.
  // index: the telegram's real-time index (LMS availability bit 0x02), when it has one: the
  // scanner's own scan counter (16 bits), which removes any doubt about k.
  std::int64_t correct(std::int64_t raw_us, double period_us,
                       std::optional<std::uint16_t> index = std::nullopt,
                       double slack_us = 2000.0) {
    if (!have_ || period_us != period_us_) {
      reset();
      have_ = true;
      phase_us_ = static_cast<double>(raw_us);
      period_us_ = period_us;
      k_ = 0;
    }
    if (n_ == 0) k_ = -1;
    double rel = static_cast<double>(raw_us) - phase_us_;
    if (restarted_) {
      restarted_ = false;
      // Index afresh from the grid; earlier than the grid by more than the slack is
      // impossible with the old phase: start over.
      const double r = rel - std::floor((rel + slack_us) / period_us_) * period_us_;
      if (r < -slack_us) {
        reset();
        return correct(raw_us, period_us, index, slack_us);
      }
      k_ = static_cast<std::int64_t>(std::floor((rel + slack_us) / period_us_)) - 1;
    }
    // Telegrams are distinct scans in order: the index only goes up.
    std::int64_t k = 0;
    if (index && n_ > 0 && have_index_) {
      k = k_ + static_cast<std::uint16_t>(*index - last_index_);
    } else if (!(index && n_ == 0)) {
      k = static_cast<std::int64_t>(std::floor((rel + slack_us) / period_us_));
      if (n_ > 0 && k <= k_) k = k_ + 1;
    }
    have_index_ = index.has_value();
    if (index) last_index_ = *index;
    const double residual = rel - static_cast<double>(k) * period_us_;
    if (probe_left_ > 0) {
      probe_min_us_ = std::min(probe_min_us_, residual);
      probe_raw_[kProbe - probe_left_] = raw_us;
      probe_index_[kProbe - probe_left_] = index;
      if (--probe_left_ == 0 && probe_min_us_ > 1000.0) {
        // All late by more than 1 ms: a new phase. Lock afresh on what came since the restart.
        reset();
        std::int64_t out = 0;
        for (std::size_t i = 0; i < kProbe; ++i) {
          out = correct(probe_raw_[i], period_us, probe_index_[i], slack_us);
        }
        return out;
      }
    }
    res_[head_] = residual;
    head_ = (head_ + 1) % kWindow;
    if (n_ < kWindow) ++n_;
    double m = res_[0];
    for (std::size_t i = 1; i < n_; ++i) m = std::min(m, res_[i]);
    // Move the grid onto the envelope; keep residuals relative to it.
    phase_us_ += m;
    for (std::size_t i = 0; i < n_; ++i) res_[i] -= m;
    k_ = k;
    return static_cast<std::int64_t>(std::llround(phase_us_ + static_cast<double>(k) * period_us_));
  }

  // The last raw estimate's delay above the grid (microseconds).
  [[nodiscard]] double last_delay_us() const {
    return n_ == 0 ? 0.0 : res_[(head_ + kWindow - 1) % kWindow];
  }

 private:
  bool have_ = false;
  bool have_index_ = false;
  bool restarted_ = false;
  static constexpr std::size_t kProbe = 16;
  std::array<std::int64_t, kProbe> probe_raw_{};
  std::array<std::optional<std::uint16_t>, kProbe> probe_index_{};
  int probe_left_ = 0;
  double probe_min_us_ = 0;
  std::uint16_t last_index_ = 0;
  double phase_us_ = 0;
  double period_us_ = 0;
  std::int64_t k_ = 0;
  std::array<double, kWindow> res_{};
  std::size_t n_ = 0, head_ = 0;
};

}  // namespace lasercamd

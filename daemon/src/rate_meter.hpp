// The rate of a stream of stamped messages (scans, tilt readings) over each status period, by
// the messages' own timestamps rather than by when the loop got to publish them. A loaded host
// delays a burst of scans across a status boundary; counted by publish time, one period then
// shows 40 Hz and the next 35 for a laser that ran at 37.5 throughout. By stamps: the period's
// messages, over the time from the last stamp of the period before to the last stamp of this
// one, which chains period to period without counting any interval twice.
#pragma once

#include <cstdint>

namespace lasercamd {

class RateMeter {
 public:
  // One message stamped utime (microseconds, any clock that only moves forward).
  void add(std::int64_t utime) {
    if (count_ == 0) first_ = utime;
    last_ = utime;
    ++count_;
  }

  // The rate since the previous period() (or since the first message), in Hz, and a new period.
  // 0 when the period had no message, unless the silence so far (this period and any silent
  // ones kept before it) is shorter than two of the intervals last measured: then no message
  // was yet due (the shutdown's status, a few milliseconds after the last periodic one,
  // between two 25 Hz tilt readings) and the last rate stands. With one message and no
  // earlier stamp to measure from, count / period_s (the period the caller measured).
  double period(double period_s) {
    double hz = 0.0;
    if (count_ > 0) {
      const std::int64_t from = have_previous_ ? previous_last_ : first_;
      const std::int64_t intervals = have_previous_ ? count_ : count_ - 1;
      const double span_s = static_cast<double>(last_ - from) * 1e-6;
      if (intervals > 0 && span_s > 0.0) hz = static_cast<double>(intervals) / span_s;
      else if (period_s > 0.0) hz = static_cast<double>(count_) / period_s;
      previous_last_ = last_;
      have_previous_ = true;
      silent_s_ = 0.0;
    } else if (have_previous_ && last_hz_ > 0.0 && (silent_s_ + period_s) * last_hz_ < 2.0) {
      silent_s_ += period_s;
      return last_hz_;
    } else {
      // A silent period: the next rate is measured afresh (a gap is not a slow rate).
      have_previous_ = false;
    }
    count_ = 0;
    last_hz_ = hz;
    return hz;
  }

 private:
  std::int64_t first_ = 0, last_ = 0, previous_last_ = 0;
  std::int64_t count_ = 0;
  double last_hz_ = 0.0;
  double silent_s_ = 0.0;  // kept silent periods since the last message
  bool have_previous_ = false;
};

}  // namespace lasercamd

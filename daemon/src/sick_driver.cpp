#include "sick_driver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lasercamd {
namespace sick = lasercam::sick;

std::optional<lasercam::ScanGeometry> geometry_for_count(int count) {
  // The variants of the reference and their value counts.
  static constexpr int kVariants[][2] = {{180, 50}, {180, 100}, {100, 25}, {100, 50}, {100, 100}};
  for (const auto& v : kVariants) {
    auto g = lasercam::scan_geometry(v[0], v[1]);
    if (g && g->nbeams == count) return *g;
  }
  return std::nullopt;
}

const char* SickDriver::state_name(State s) {
  switch (s) {
    case State::kClosed: return "absent";
    case State::kProbing: return "probing";
    case State::kStopping: return "stopping";
    case State::kSwitchingBaud: return "switching-baud";
    case State::kConfirmingBaud: return "confirming-baud";
    case State::kSettingVariant: return "setting-variant";
    case State::kReadingConfig: return "reading-config";
    case State::kInstallMode: return "installation-mode";
    case State::kWritingConfig: return "writing-config";
    case State::kStarting: return "starting";
    case State::kStreaming: return "streaming";
  }
  return "?";
}

SickDriver::SickDriver(SickDriverConfig config, Link& link, SickListener& listener)
    : cfg_(std::move(config)), link_(link), listener_(listener) {
  for (int b : {cfg_.baud, 9600, 38400, 19200, 500000}) {
    if (std::find(probe_order_.begin(), probe_order_.end(), b) == probe_order_.end()) {
      probe_order_.push_back(b);
    }
  }
}

std::int64_t SickDriver::tx_us(std::size_t bytes) const {
  const int b = baud_ > 0 ? baud_ : 9600;
  return static_cast<std::int64_t>(std::llround(static_cast<double>(bytes) * 10.0e6 / b));
}

void SickDriver::start(std::int64_t now_us, int port_baud) {
  baud_ = port_baud;
  framer_.reset();
  const auto it = std::find(probe_order_.begin(), probe_order_.end(), port_baud);
  probe_index_ = it == probe_order_.end() ? 0 : static_cast<std::size_t>(it - probe_order_.begin());
  enter(State::kProbing, now_us);
}

void SickDriver::stop() {
  state_ = State::kClosed;
  expect_cmd_ = 0;
  framer_.reset();
}

void SickDriver::send(const sick::Telegram& t, std::uint8_t reply_cmd, std::int64_t timeout_us,
                      std::int64_t now_us) {
  outstanding_ = t;
  expect_cmd_ = reply_cmd;
  timeout_us_ = timeout_us;
  tries_left_ = cfg_.retries;
  // Allow for the request and a long reply (the 0xB1 status) on a slow line.
  deadline_us_ = now_us + timeout_us_ + tx_us(t.size + 200);
  link_.write(t.bytes());
}

void SickDriver::resend(std::int64_t now_us) {
  deadline_us_ = now_us + timeout_us_ + tx_us(outstanding_.size + 200);
  link_.write(outstanding_.bytes());
}

void SickDriver::send_stop_stream() { link_.write(sick::request_stop_stream().bytes()); }

void SickDriver::enter(State s, std::int64_t now_us) {
  state_ = s;
  expect_cmd_ = 0;
  switch (s) {
    case State::kClosed:
      break;
    case State::kProbing:
      link_.set_baud(probe_order_[probe_index_]);
      baud_ = probe_order_[probe_index_];
      framer_.reset();
      // A scanner at this rate answers a status request within ~60 ms plus the reply's
      // transmission; no need to wait the full reply timeout before trying the next rate.
      send(sick::request_status(), sick::cmd::kStatus | 0x80,
           std::min<std::int64_t>(cfg_.reply_timeout_us, 100'000), now_us);
      tries_left_ = 1;
      break;
    case State::kStopping:
      send(sick::request_stop_stream(), 0xA0, cfg_.mode_timeout_us, now_us);
      break;
    case State::kSwitchingBaud:
      send(sick::request_baud(cfg_.baud), 0xA0, cfg_.mode_timeout_us, now_us);
      break;
    case State::kConfirmingBaud:
      settle_until_us_ = now_us + cfg_.baud_settle_us;  // the request goes out in tick()
      break;
    case State::kSettingVariant:
      send(sick::request_variant(cfg_.fov_deg, cfg_.resolution_cdeg), 0xBB, cfg_.mode_timeout_us,
           now_us);
      break;
    case State::kReadingConfig:
      send(sick::request_read_config(), 0xF4, cfg_.reply_timeout_us, now_us);
      break;
    case State::kInstallMode:
      send(sick::request_installation_mode(cfg_.password), 0xA0, cfg_.mode_timeout_us, now_us);
      break;
    case State::kWritingConfig: {
      sick::Config c = config_;
      c.set_measuring_mode(cfg_.measuring_mode);
      c.set_units_mm(cfg_.units_mm);
      if (cfg_.realtime_index) c.bytes[4] |= sick::kAvailabilityRealTimeIndex;
      send(sick::request_write_config(c), 0xF7, cfg_.config_timeout_us, now_us);
      break;
    }
    case State::kStarting:
      send(sick::request_stream_continuous(), 0xA0, cfg_.mode_timeout_us, now_us);
      break;
    case State::kStreaming:
      last_valid_scan_us_ = now_us;
      stream_started_us_ = now_us;
      next_end_us_ = 0;
      // Keep the mirror's phase across a restart; lock it (and publish nothing) only when
      // there is none yet.
      warmup_left_ = cfg_.grid_timing ? cfg_.warmup_scans : 0;
      scan_clock_.restart();
      break;
  }
}

void SickDriver::next_probe(std::int64_t now_us) {
  probe_index_ = (probe_index_ + 1) % probe_order_.size();
  enter(State::kProbing, now_us);
}

void SickDriver::fail(const std::string& why, std::int64_t now_us) {
  last_error_ = why;
  enter(State::kProbing, now_us);
}

void SickDriver::on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us) {
  if (state_ == State::kClosed) return;
  const auto chunk_end = static_cast<std::int64_t>(framer_.offset() + bytes.size());
  framer_.feed(bytes, [&](const sick::Event& ev) { handle(ev, now_us, chunk_end); });
}

void SickDriver::handle(const sick::Event& ev, std::int64_t now_us, std::int64_t chunk_end) {
  switch (ev.kind) {
    case sick::Event::kFrame: {
      // The frame's last byte arrived before the bytes that followed it in this chunk.
      const double byte_us = 10.0e6 / (baud_ > 0 ? baud_ : 9600);
      const auto behind = static_cast<double>(chunk_end - static_cast<std::int64_t>(ev.frame.end_offset));
      const auto arrival = now_us - static_cast<std::int64_t>(std::llround(behind * byte_us));
      handle_frame(ev.frame, arrival, now_us);
      break;
    }
    case sick::Event::kNak:
      ++counters_.naks;
      if (expect_cmd_ != 0) resend(now_us);
      break;
    case sick::Event::kCrcError:
      // A reply spoilt on the line: ask again now rather than after the timeout (not for
      // a baud change, which the scanner may already have made).
      if (expect_cmd_ != 0 && state_ != State::kSwitchingBaud && state_ != State::kStreaming) {
        ++counters_.timeouts;
        resend(now_us);
      }
      break;
    default:
      break;
  }
}

void SickDriver::handle_frame(const sick::Frame& f, std::int64_t arrival_us, std::int64_t now_us) {
  if (state_ == State::kProbing) {
    enter(State::kStopping, now_us);  // the scanner answers at this rate
    return;
  }
  if (f.command == sick::cmd::kScan) {
    if (state_ == State::kStarting) enter(State::kStreaming, now_us);
    if (state_ == State::kStreaming) handle_scan(f, arrival_us);
    return;
  }
  if (sick::is_incorrect_command(f) && expect_cmd_ != 0) {
    fail("scanner refused a command (0x92)", now_us);
    return;
  }
  if (expect_cmd_ == 0 || f.command != expect_cmd_) return;
  expect_cmd_ = 0;
  switch (state_) {
    case State::kStopping: {
      const auto r = sick::decode_mode_reply(f);
      if (!r || !r->ok()) return fail("scanner refused to stop its stream", now_us);
      enter(baud_ == cfg_.baud ? State::kSettingVariant : State::kSwitchingBaud, now_us);
      break;
    }
    case State::kSwitchingBaud: {
      const auto r = sick::decode_mode_reply(f);
      if (!r || !r->ok()) return fail("scanner refused the baud rate change", now_us);
      link_.set_baud(cfg_.baud);
      baud_ = cfg_.baud;
      framer_.reset();
      enter(State::kConfirmingBaud, now_us);
      break;
    }
    case State::kConfirmingBaud:
      enter(State::kSettingVariant, now_us);
      break;
    case State::kSettingVariant: {
      const auto r = sick::decode_variant_reply(f);
      if (!r || !r->accepted) {
        last_error_ = "scanner refused the variant " + std::to_string(cfg_.fov_deg) + " deg / " +
                      std::to_string(cfg_.resolution_cdeg) + " cdeg";
      }
      enter(State::kReadingConfig, now_us);
      break;
    }
    case State::kReadingConfig: {
      const auto c = sick::decode_config_reply(f);
      if (!c) return fail("bad configuration reply", now_us);
      config_ = *c;
      const bool same = c->measuring_mode() == cfg_.measuring_mode && c->units_mm() == cfg_.units_mm &&
                        (!cfg_.realtime_index || (c->availability() & sick::kAvailabilityRealTimeIndex));
      enter(same ? State::kStarting : State::kInstallMode, now_us);
      break;
    }
    case State::kInstallMode: {
      const auto r = sick::decode_mode_reply(f);
      if (!r || !r->ok()) return fail("installation mode refused (wrong password?)", now_us);
      enter(State::kWritingConfig, now_us);
      break;
    }
    case State::kWritingConfig: {
      const auto r = sick::decode_write_config_reply(f);
      if (!r || !r->accepted) return fail("scanner refused the configuration", now_us);
      ++counters_.eeprom_writes;
      config_ = r->config;
      enter(State::kStarting, now_us);
      break;
    }
    case State::kStarting: {
      const auto r = sick::decode_mode_reply(f);
      if (!r || !r->ok()) return fail("scanner refused to stream", now_us);
      enter(State::kStreaming, now_us);
      break;
    }
    default:
      break;
  }
}

void SickDriver::handle_scan(const sick::Frame& f, std::int64_t arrival_us) {
  if (sick::decode_scan(f, cfg_.measuring_mode, scan_)) {
    ++counters_.bad_scans;
    return;
  }
  last_scan_size_ = f.raw.size();
  const auto g = geometry_for_count(scan_.count);
  if (!g || scan_.partial) {
    ++counters_.bad_scans;
    return;
  }
  ScanTiming t;
  t.arrival_mono_us = arrival_us;
  t.geometry = *g;
  // The telegram leaves once the last beam is swept; its last byte arrives a transmission
  // time later (10 bits a byte), plus what the host adds.
  t.last_beam_mono_us = arrival_us - tx_us(f.raw.size()) - cfg_.latency_us;
  const auto duration_us = static_cast<std::int64_t>(std::llround(g->duration_s() * 1e6));
  t.first_beam_mono_us = t.last_beam_mono_us - duration_us;
  if (cfg_.grid_timing) {
    std::optional<std::uint16_t> index;
    if (scan_.has_realtime_index) index = scan_.realtime_index;
    t.first_beam_mono_us =
        scan_clock_.correct(t.first_beam_mono_us, g->scan_period_s() * 1e6, index);
    t.last_beam_mono_us = t.first_beam_mono_us + duration_us;
  }
  t.latency_us = static_cast<std::int32_t>(arrival_us - t.last_beam_mono_us);
  ++telegrams_;
  next_end_us_ = 0;
  if (cfg_.grid_timing) {
    next_end_us_ = t.last_beam_mono_us + static_cast<std::int64_t>(std::llround(g->scan_period_s() * 1e6)) +
                   tx_us(f.raw.size()) + cfg_.latency_us;
  }
  last_latency_us_ = t.latency_us;
  last_valid_scan_us_ = arrival_us;
  if (warmup_left_ > 0) {
    --warmup_left_;
    ++counters_.warmup_scans;
    return;
  }
  ++counters_.scans;
  listener_.on_scan(scan_, t);
}

std::int64_t SickDriver::stall_us() const {
  // A scan period, or a telegram's transmission when the line is the limit.
  auto g = lasercam::scan_geometry(cfg_.fov_deg, cfg_.resolution_cdeg);
  const double period_us = std::max(g ? g->scan_period_s() * 1e6 : 26'667.0,
                                    static_cast<double>(tx_us(812)));
  return static_cast<std::int64_t>(cfg_.stall_periods * period_us);
}

std::int64_t SickDriver::next_due_us() const {
  constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::max();
  switch (state_) {
    case State::kClosed:
      return kNever;
    case State::kStreaming:
      return last_valid_scan_us_ + stall_us() + 1;  // tick() re-initialises after "more than"
    case State::kConfirmingBaud:
      if (expect_cmd_ == 0) return settle_until_us_;
      break;
    default:
      break;
  }
  return expect_cmd_ != 0 ? deadline_us_ : kNever;
}

void SickDriver::tick(std::int64_t now_us) {
  switch (state_) {
    case State::kClosed:
      return;
    case State::kConfirmingBaud:
      if (expect_cmd_ == 0 && now_us >= settle_until_us_) {
        send(sick::request_status(), sick::cmd::kStatus | 0x80, cfg_.reply_timeout_us, now_us);
      }
      break;
    case State::kStreaming: {
      if (now_us - last_valid_scan_us_ > stall_us()) {
        ++counters_.reinits;
        last_error_ = "no valid scan for " + std::to_string(cfg_.stall_periods) +
                      " scan periods: re-initialising";
        enter(State::kProbing, now_us);
      }
      return;
    }
    default:
      break;
  }
  if (framer_.buffered() > 0 && expect_cmd_ != 0 && now_us >= deadline_us_) {
    framer_.idle([&](const sick::Event& ev) {
      handle(ev, now_us, static_cast<std::int64_t>(framer_.offset()));
    });
  }
  if (expect_cmd_ != 0 && now_us >= deadline_us_) {
    ++counters_.timeouts;
    if (state_ == State::kProbing) {
      next_probe(now_us);
    } else if (--tries_left_ > 0) {
      resend(now_us);
    } else {
      fail(std::string("no reply in state ") + state_name(state_), now_us);
    }
  }
}

}  // namespace lasercamd

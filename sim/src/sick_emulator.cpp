#include "lasercam/sim/sick_emulator.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace lasercam::sim {

SickEmulator::SickEmulator(World& world, SickOptions options)
    : world_(world), opt_(std::move(options)), rng_(opt_.seed), config_(sick::Config::factory_default()) {
  set_variant(180, 50);
}

void SickEmulator::set_variant(int angle, int res) {
  angle_deg_ = angle;
  res_cdeg_ = res;
  geometry_ = *SickSweep::make(angle, res);
}

void SickEmulator::power_up(double t, bool send_power_on_telegram) {
  line_.clear(t);
  framer_.reset();
  baud_ = 9600;
  pending_baud_ = 0;
  installation_ = false;
  streaming_ = false;
  booting_until_ = -1;
  single_request_ = -1;
  busy_reply_until_ = t;
  mirror_t0_ = t;
  last_sent_ = latest_complete(t);
  if (send_power_on_telegram) {
    send_reply(t, sick::power_on_telegram(opt_.type_text, status_byte()), 0.0);
  }
}

double SickEmulator::scan_start(std::int64_t i) const {
  return mirror_t0_ + static_cast<double>(i) * geometry_.period_s();
}

std::int64_t SickEmulator::latest_complete(double t) const {
  const double x = (t - mirror_t0_ - geometry_.duration_s()) / geometry_.period_s();
  return static_cast<std::int64_t>(std::floor(x));
}

void SickEmulator::send_ack(double t, std::uint8_t byte) {
  const std::uint8_t b[1] = {byte};
  line_.send(b, baud_, t + opt_.ack_delay_s);
}

void SickEmulator::send_reply(double t, const sick::Telegram& tg, double delay) {
  const double start = std::max(t, busy_reply_until_) + delay;
  busy_reply_until_ = line_.send(tg.bytes(), baud_, start);
}

void SickEmulator::receive(double t, std::span<const std::uint8_t> bytes, int host_baud) {
  if (booting_until_ >= 0 && t < booting_until_) return;  // rebooting: deaf
  if (opt_.strict_baud && host_baud > 0 && host_baud != baud_) {
    counters_.garbled_bytes += bytes.size();
    framer_.reset();
    return;
  }
  framer_.feed(bytes, [&](const sick::Event& ev) {
    if (ev.kind == sick::Event::kFrame) {
      handle(t, ev.frame);
    } else if (ev.kind == sick::Event::kCrcError) {
      ++counters_.naks;
      send_ack(t, sick::kNak);
    }
  });
}

void SickEmulator::handle(double t, const sick::Frame& f) {
  ++counters_.requests;
  const sick::Request r = sick::decode_request(f);
  send_ack(t, sick::kAck);
  const double ack_t = t + opt_.ack_delay_s;
  const std::uint8_t st = status_byte();
  switch (r.kind) {
    case sick::Request::kOperatingMode: {
      std::uint8_t result = 0x00;
      const std::uint8_t m = r.mode_byte;
      if (m == sick::mode::kInstallation) {
        if (r.password_view() == sick::kDefaultPassword) {
          installation_ = true;
        } else {
          result = 0x01;
        }
      } else if (m == sick::mode::kStreamContinuous) {
        installation_ = false;
        streaming_ = true;
        last_sent_ = latest_complete(ack_t + opt_.mode_change_s);
      } else if (m == sick::mode::kOnRequest) {
        installation_ = false;
        streaming_ = false;
      } else if (auto b = sick::baud_from_code(m)) {
        pending_baud_ = *b;
      } else {
        result = 0x02;
      }
      send_reply(ack_t, sick::mode_reply(result, st), opt_.mode_change_s);
      if (pending_baud_ != 0) pending_baud_at_ = busy_reply_until_;
      break;
    }
    case sick::Request::kVariant: {
      bool ok = false;
      if (SickSweep::make(r.angle_deg, r.resolution_cdeg)) {
        ok = true;
        set_variant(r.angle_deg, r.resolution_cdeg);
        // The mirror keeps turning; scans are counted afresh from the next revolution.
        const double rev = SickSweep::revolution_s();
        mirror_t0_ = mirror_t0_ + std::ceil((t - mirror_t0_) / rev) * rev;
        last_sent_ = latest_complete(t + opt_.mode_change_s);
      }
      send_reply(ack_t, sick::variant_reply(ok, angle_deg_, res_cdeg_, st), opt_.mode_change_s);
      break;
    }
    case sick::Request::kReadConfig:
      send_reply(ack_t, sick::config_reply(config_, st), opt_.reply_delay_s);
      break;
    case sick::Request::kWriteConfig: {
      const bool valid = r.config.measuring_mode() <= 0x06 && r.config.bytes[6] <= 0x01;
      if (installation_ && valid) {
        const bool changed = !(r.config == config_);
        if (changed) {
          ++counters_.eeprom_writes;
          config_ = r.config;
        }
        send_reply(ack_t, sick::write_config_reply(true, config_, st),
                   changed ? opt_.eeprom_write_s : opt_.reply_delay_s);
      } else {
        send_reply(ack_t, sick::write_config_reply(false, config_, st), opt_.reply_delay_s);
      }
      break;
    }
    case sick::Request::kStatus: {
      sick::StatusReply s;
      std::memcpy(s.software_version.data(), opt_.software_version.data(),
                  std::min<std::size_t>(7, opt_.software_version.size()));
      s.operating_mode = installation_ ? 0x00 : (streaming_ ? 0x24 : 0x25);
      s.error_flag = 0;
      s.measuring_mode = config_.measuring_mode();
      s.angle_deg = angle_deg_;
      s.resolution_cdeg = res_cdeg_;
      s.baud_field = *sick::baud_code(baud_);
      s.units_mm = config_.units_mm();
      s.status = st;
      send_reply(ack_t, sick::status_reply(s), opt_.reply_delay_s);
      break;
    }
    case sick::Request::kType:
      send_reply(ack_t, sick::type_reply(opt_.type_text, st), opt_.reply_delay_s);
      break;
    case sick::Request::kErrors:
      send_reply(ack_t, sick::errors_reply({}, st), opt_.reply_delay_s);
      break;
    case sick::Request::kReset:
      send_reply(ack_t, sick::reset_reply(st), opt_.reply_delay_s);
      booting_until_ = busy_reply_until_ + opt_.boot_s;
      streaming_ = false;
      installation_ = false;
      break;
    case sick::Request::kRequestValues:
      if (r.mode_byte == 0x01) {
        // The next scan the mirror completes.
        single_request_ = latest_complete(ack_t) + 1;
      } else {
        send_reply(ack_t, sick::incorrect_command_reply(st), opt_.reply_delay_s);
      }
      break;
    case sick::Request::kUnknown:
    case sick::Request::kMalformed:
      send_reply(ack_t, sick::incorrect_command_reply(st), opt_.reply_delay_s);
      break;
  }
}

std::vector<std::uint16_t> cast_scan(const World& world, const SickSweep& g, std::uint8_t mode,
                                     bool mm, double t0, std::mt19937_64& rng, ScanTruth& truth) {
  const double unit = mm ? 0.001 : 0.01;
  const double max_range = sick::max_range_m(mode, mm);
  const std::uint16_t first_code = sick::special_range(sick::BeamCode::kAboveMaximum, mode);
  truth = ScanTruth{};
  truth.first_beam_time = t0;
  truth.mid_time = t0 + g.mid_time_s();
  truth.tilt_mid = world.encoder_tilt(truth.mid_time);
  truth.true_tilt_mid = world.true_tilt(truth.mid_time);
  truth.sweep = world.sweep_at(truth.mid_time);
  const int n = g.nbeams();
  truth.nbeams = n;
  truth.true_range_m.resize(static_cast<std::size_t>(n));
  truth.beam_time.resize(static_cast<std::size_t>(n));
  truth.mixed.resize(static_cast<std::size_t>(n));
  truth.reflect.resize(static_cast<std::size_t>(n));
  truth.measuring_mode = mode;
  truth.units_mm = mm;
  std::vector<std::uint16_t> values(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) {
    const double tj = t0 + g.time_s(j);
    const BeamSample b = world.cast_beam(tj, g.angle_rad(j), max_range, rng);
    truth.true_range_m[static_cast<std::size_t>(j)] = b.true_range_m;
    truth.beam_time[static_cast<std::size_t>(j)] = tj;
    truth.mixed[static_cast<std::size_t>(j)] = b.mixed ? 1 : 0;
    std::uint16_t range = 0;
    std::uint8_t high = 0;
    switch (b.kind) {
      case BeamSample::Kind::Valid: {
        const double raw = std::round(b.range_m / unit);
        range = raw >= first_code ? first_code : static_cast<std::uint16_t>(std::max(1.0, raw));
        if (b.reflect > 0.0 && range < first_code) {
          if (mode == 0x01) high = static_cast<std::uint8_t>(std::clamp(std::ceil(b.reflect * 7), 1.0, 7.0));
          if (mode == 0x03) high = static_cast<std::uint8_t>(std::clamp(std::ceil(b.reflect * 3), 1.0, 3.0));
          if (mode == 0x05) high = 1;
        }
        break;
      }
      case BeamSample::Kind::NoReturn:
      case BeamSample::Kind::TooFar:
        range = first_code;
        break;
      case BeamSample::Kind::Weak:
        range = sick::special_range(sick::BeamCode::kSnrTooLow, mode);
        break;
    }
    truth.reflect[static_cast<std::size_t>(j)] = high;
    values[static_cast<std::size_t>(j)] = sick::scan_value(range, high, mode);
  }
  return values;
}

sick::Telegram SickEmulator::build_scan(std::int64_t i) {
  ScanTruth truth;
  const auto values = cast_scan(world_, geometry_, config_.measuring_mode(), config_.units_mm(),
                                scan_start(i), rng_, truth);
  std::optional<std::uint16_t> rti;
  if (config_.availability() & sick::kAvailabilityRealTimeIndex) {
    rti = static_cast<std::uint16_t>(i & 0xFFFF);
  }
  if (on_scan) on_scan(truth);
  return sick::scan_reply(values, config_.units_mm(), status_byte(), false, 0, rti);
}

void SickEmulator::tick(double t) {
  if (pending_baud_ != 0 && t >= pending_baud_at_) {
    baud_ = pending_baud_;
    pending_baud_ = 0;
    framer_.reset();
  }
  if (booting_until_ >= 0 && t >= booting_until_) {
    const double at = booting_until_;
    power_up(at, true);
    return;
  }
  if (booting_until_ >= 0) return;
  if (single_request_ >= 0) {
    const double done = scan_start(single_request_) + geometry_.duration_s();
    if (t >= done) {
      const auto tg = build_scan(single_request_);
      ++counters_.scans_sent;
      send_reply(done, tg, 0.0);
      last_sent_ = std::max(last_sent_, single_request_);
      single_request_ = -1;
    }
  }
  if (!streaming_) return;
  // Each time the line is free, the newest complete scan goes out.
  for (int guard = 0; guard < 64; ++guard) {
    const double free_at = std::max(line_.busy_until(), busy_reply_until_);
    if (free_at > t) break;
    std::int64_t i = latest_complete(free_at);
    double start = free_at;
    if (i <= last_sent_) {
      i = last_sent_ + 1;
      start = scan_start(i) + geometry_.duration_s();
      if (start > t) break;
    }
    if (i > last_sent_ + 1) counters_.scans_skipped += static_cast<std::uint64_t>(i - last_sent_ - 1);
    const auto tg = build_scan(i);
    line_.send(tg.bytes(), baud_, start);
    busy_reply_until_ = line_.busy_until();
    last_sent_ = i;
    ++counters_.scans_sent;
  }
}

double SickEmulator::next_event(double t) const {
  double next = t + 0.05;
  if (pending_baud_ != 0) next = std::min(next, pending_baud_at_);
  if (booting_until_ >= 0) next = std::min(next, booting_until_);
  if (streaming_ || single_request_ >= 0) {
    const std::int64_t i = std::max(last_sent_ + 1, latest_complete(t) + 1);
    next = std::min(next, std::max(line_.busy_until(), scan_start(i) + geometry_.duration_s()));
  }
  return std::max(next, t);
}

}  // namespace lasercam::sim

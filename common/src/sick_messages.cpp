// SICK LMS 2xx: request and reply encoders and decoders, and the B0 scan decoder.
#include <cstring>

#include "lasercam/sick.hpp"

namespace lasercam::sick {
namespace {

std::uint16_t u16_at(std::span<const std::uint8_t> d, std::size_t i) {
  return static_cast<std::uint16_t>(d[i] | (d[i + 1] << 8));
}

void put_u16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v & 0xff);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}

Telegram make(std::uint8_t address, std::uint8_t command, std::span<const std::uint8_t> data,
              std::optional<std::uint8_t> status) {
  Telegram t;
  t.size = encode_frame(address, command, data, status, t.buf);
  return t;
}

Telegram host(std::uint8_t command, std::span<const std::uint8_t> data = {}) {
  return make(kAddrHost, command, data, std::nullopt);
}

bool is_reply(const Frame& f, std::uint8_t command) {
  return f.from_scanner() && f.command == command && !f.body.empty();
}

}  // namespace

std::optional<std::uint8_t> baud_code(int baud) {
  switch (baud) {
    case 9600:
      return mode::kBaud9600;
    case 19200:
      return mode::kBaud19200;
    case 38400:
      return mode::kBaud38400;
    case 500000:
      return mode::kBaud500000;
    default:
      return std::nullopt;
  }
}

std::optional<int> baud_from_code(std::uint8_t code) {
  switch (code) {
    case mode::kBaud9600:
      return 9600;
    case mode::kBaud19200:
      return 19200;
    case mode::kBaud38400:
      return 38400;
    case mode::kBaud500000:
      return 500000;
    default:
      return std::nullopt;
  }
}

std::optional<int> baud_from_status_field(std::uint16_t field) {
  if (field <= 0xff) return baud_from_code(static_cast<std::uint8_t>(field));
  if (field == 9600 || field == 19200 || field == 38400) return field;
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------
// Requests

Telegram request_operating_mode(std::uint8_t mode_byte) {
  const std::uint8_t d[] = {mode_byte};
  return host(cmd::kOperatingMode, d);
}

Telegram request_installation_mode(std::string_view password) {
  std::array<std::uint8_t, 9> d{};
  d[0] = mode::kInstallation;
  const std::size_t n = std::min<std::size_t>(password.size(), 8);
  std::memcpy(d.data() + 1, password.data(), n);
  return host(cmd::kOperatingMode, std::span<const std::uint8_t>(d.data(), 1 + n));
}

Telegram request_stream_continuous() { return request_operating_mode(mode::kStreamContinuous); }
Telegram request_stop_stream() { return request_operating_mode(mode::kOnRequest); }

Telegram request_baud(int baud) {
  const auto code = baud_code(baud);
  if (!code) return {};
  return request_operating_mode(*code);
}

Telegram request_variant(int angle_deg, int resolution_cdeg) {
  std::uint8_t d[4];
  put_u16(d, static_cast<std::uint16_t>(angle_deg));
  put_u16(d + 2, static_cast<std::uint16_t>(resolution_cdeg));
  return host(cmd::kVariant, d);
}

Telegram request_read_config() { return host(cmd::kReadConfig); }
Telegram request_write_config(const Config& config) {
  return host(cmd::kWriteConfig, config.bytes);
}
Telegram request_status() { return host(cmd::kStatus); }
Telegram request_type() { return host(cmd::kType); }
Telegram request_errors() { return host(cmd::kErrors); }
Telegram request_reset() { return host(cmd::kReset); }
Telegram request_values(std::uint8_t sub_mode) {
  const std::uint8_t d[] = {sub_mode};
  return host(cmd::kRequestValues, d);
}

Config Config::factory_default() {
  Config c;
  c.bytes[0] = 0x00;  // blanking
  c.bytes[1] = 0x00;
  c.bytes[2] = 0x46;  // stop threshold
  c.bytes[3] = 0x00;  // peak threshold
  c.bytes[4] = 0x00;  // availability
  c.bytes[5] = 0x00;  // measuring mode: 8 m / 80 m, fields A, B, dazzle
  c.bytes[6] = 0x00;  // cm
  return c;
}

// ---------------------------------------------------------------------------------------
// Reply decoders

std::optional<ModeReply> decode_mode_reply(const Frame& f) {
  if (!is_reply(f, cmd::kOperatingMode | 0x80) || f.reply_data().size() < 1) return std::nullopt;
  return ModeReply{f.reply_data()[0], f.reply_status()};
}

std::optional<VariantReply> decode_variant_reply(const Frame& f) {
  if (!is_reply(f, cmd::kVariant | 0x80)) return std::nullopt;
  const auto d = f.reply_data();
  if (d.size() < 5) return std::nullopt;
  VariantReply r;
  r.accepted = d[0] == 0x01;
  r.angle_deg = u16_at(d, 1);
  r.resolution_cdeg = u16_at(d, 3);
  r.status = f.reply_status();
  return r;
}

std::optional<Config> decode_config_reply(const Frame& f) {
  if (!is_reply(f, cmd::kReadConfig | 0x80)) return std::nullopt;
  const auto d = f.reply_data();
  if (d.size() < Config::kSize) return std::nullopt;
  Config c;
  std::memcpy(c.bytes.data(), d.data(), Config::kSize);
  return c;
}

std::optional<WriteConfigReply> decode_write_config_reply(const Frame& f) {
  if (!is_reply(f, cmd::kWriteConfig | 0x80)) return std::nullopt;
  const auto d = f.reply_data();
  if (d.size() < 1) return std::nullopt;
  WriteConfigReply r;
  r.accepted = d[0] == 0x01;
  if (d.size() >= 1 + Config::kSize) std::memcpy(r.config.bytes.data(), d.data() + 1, Config::kSize);
  return r;
}

std::optional<StatusReply> decode_status_reply(const Frame& f) {
  if (!is_reply(f, cmd::kStatus | 0x80)) return std::nullopt;
  const auto d = f.reply_data();
  // Offsets count CMD as [0]; d[i - 1] is offset i. Everything up to [122] is needed.
  if (d.size() < 122) return std::nullopt;
  StatusReply s;
  for (std::size_t i = 0; i < 7; ++i) s.software_version[i] = static_cast<char>(d[i]);
  s.operating_mode = d[7];
  s.error_flag = d[8];
  s.measuring_mode = d[101];
  s.angle_deg = u16_at(d, 106);
  s.resolution_cdeg = u16_at(d, 108);
  s.baud_field = u16_at(d, 115);
  s.units_mm = d[121] == 0x01;
  s.status = f.reply_status();
  return s;
}

std::optional<TypeReply> decode_type_reply(const Frame& f) {
  if (!is_reply(f, cmd::kType | 0x80)) return std::nullopt;
  auto d = f.reply_data();
  while (!d.empty() && d.back() == 0) d = d.first(d.size() - 1);
  TypeReply r;
  r.size = std::min(d.size(), r.text.size());
  for (std::size_t i = 0; i < r.size; ++i) r.text[i] = static_cast<char>(d[i]);
  return r;
}

std::optional<ErrorsReply> decode_errors_reply(const Frame& f) {
  if (!is_reply(f, cmd::kErrors | 0x80)) return std::nullopt;
  const auto d = f.reply_data();
  if (d.size() % 2 != 0) return std::nullopt;
  ErrorsReply r;
  for (std::size_t i = 0; i + 1 < d.size() && r.count < r.entries.size(); i += 2) {
    r.entries[r.count++] = {d[i], d[i + 1]};
  }
  return r;
}

bool is_reset_reply(const Frame& f) { return is_reply(f, cmd::kResetAck); }
bool is_power_on(const Frame& f) { return is_reply(f, cmd::kPowerOn); }
bool is_incorrect_command(const Frame& f) { return is_reply(f, cmd::kIncorrect); }

// ---------------------------------------------------------------------------------------
// Scans

int range_bits(std::uint8_t measuring_mode) {
  switch (measuring_mode) {
    case 0x00:
    case 0x01:
    case 0x02:
      return 13;
    case 0x03:
    case 0x04:
      return 14;
    case 0x05:
    case 0x06:
      return 15;
    default:
      return 0;
  }
}

double max_range_m(std::uint8_t measuring_mode, bool units_mm) {
  if (!units_mm) return 80.0;
  switch (range_bits(measuring_mode)) {
    case 13:
      return 8.0;
    case 14:
      return 16.0;
    case 15:
      return 32.0;
    default:
      return 0.0;
  }
}

namespace {
// Special codes sit at the top of the range field: 8191, 8190, 8189, 8187, 8186, 8183 in
// the 13-bit modes (telegram listing); the wider modes keep the same offsets from all-ones.
constexpr std::uint16_t kOffInvalid = 0, kOffDazzle = 1, kOffOverflow = 2, kOffSnr = 4,
                        kOffChannel = 5, kOffAboveMax = 8;
}  // namespace

BeamCode classify_range(std::uint16_t range, std::uint8_t measuring_mode, bool units_mm) {
  const int bits = range_bits(measuring_mode);
  if (bits == 0) return BeamCode::kInvalid;
  const std::uint16_t top = static_cast<std::uint16_t>((1u << bits) - 1);
  if (range == 0) return BeamCode::kNoReturn;
  if (range >= top - kOffAboveMax) {
    switch (top - range) {
      case kOffInvalid:
        return BeamCode::kInvalid;
      case kOffDazzle:
        return BeamCode::kDazzle;
      case kOffOverflow:
        return BeamCode::kOverflow;
      case kOffSnr:
        return BeamCode::kSnrTooLow;
      case kOffChannel:
        return BeamCode::kChannelError;
      case kOffAboveMax:
        return BeamCode::kAboveMaximum;
      default:
        return BeamCode::kInvalid;  // reserved codes
    }
  }
  const double unit = units_mm ? 0.001 : 0.01;
  if (range * unit > max_range_m(measuring_mode, units_mm) + 1e-9) return BeamCode::kNoReturn;
  return BeamCode::kValid;
}

std::uint16_t special_range(BeamCode code, std::uint8_t measuring_mode) {
  const int bits = range_bits(measuring_mode);
  if (bits == 0) return 0;
  const std::uint16_t top = static_cast<std::uint16_t>((1u << bits) - 1);
  switch (code) {
    case BeamCode::kValid:
    case BeamCode::kNoReturn:
      return 0;
    case BeamCode::kInvalid:
      return top - kOffInvalid;
    case BeamCode::kDazzle:
      return top - kOffDazzle;
    case BeamCode::kOverflow:
      return top - kOffOverflow;
    case BeamCode::kSnrTooLow:
      return top - kOffSnr;
    case BeamCode::kChannelError:
      return top - kOffChannel;
    case BeamCode::kAboveMaximum:
      return top - kOffAboveMax;
  }
  return 0;
}

std::string_view to_string(ScanError e) {
  switch (e) {
    case ScanError::kNotAScan:
      return "not a B0 scan telegram";
    case ScanError::kTooShort:
      return "scan telegram too short";
    case ScanError::kBadCount:
      return "scan count word disagrees with the telegram length";
    case ScanError::kBadUnits:
      return "scan units bits are neither cm nor mm";
    case ScanError::kBadMode:
      return "measuring mode outside 0x00-0x06";
  }
  return "?";
}

std::optional<ScanError> decode_scan(const Frame& f, std::uint8_t measuring_mode, Scan& out) {
  if (f.command != cmd::kScan || !f.from_scanner()) return ScanError::kNotAScan;
  const int bits = range_bits(measuring_mode);
  if (bits == 0) return ScanError::kBadMode;
  const auto d = f.reply_data();
  if (d.size() < 2) return ScanError::kTooShort;
  // Telegram listing: count word bits 0-9 values, 11-12 partial index, 13 partial,
  // 14-15 units (00 cm, 01 mm).
  const std::uint16_t cw = u16_at(d, 0);
  const std::size_t n = cw & 0x3ff;
  const unsigned units = (cw >> 14) & 0x3;
  if (n > kMaxValues) return ScanError::kBadCount;
  if (d.size() != 2 + 2 * n && d.size() != 4 + 2 * n) return ScanError::kBadCount;
  if (units > 1) return ScanError::kBadUnits;
  out.count = static_cast<int>(n);
  out.units_mm = units == 1;
  out.partial = (cw & 0x2000) != 0;
  out.partial_index = (cw >> 11) & 0x3;
  out.has_realtime_index = d.size() == 4 + 2 * n;
  out.realtime_index = out.has_realtime_index ? u16_at(d, 2 + 2 * n) : 0;
  out.status = f.reply_status();
  const std::uint16_t mask = static_cast<std::uint16_t>((1u << bits) - 1);
  const float unit = out.units_mm ? 0.001f : 0.01f;
  for (std::size_t j = 0; j < n; ++j) {
    const std::uint16_t v = u16_at(d, 2 + 2 * j);
    const std::uint16_t range = v & mask;
    const BeamCode code = classify_range(range, measuring_mode, out.units_mm);
    out.raw[j] = v;
    out.flags[j] = static_cast<std::uint8_t>(v >> bits);
    out.code[j] = code;
    out.range_m[j] = code == BeamCode::kValid ? static_cast<float>(range) * unit : 0.0f;
  }
  return std::nullopt;
}

std::uint16_t scan_count_word(int count, bool units_mm, bool partial, int partial_index) {
  return static_cast<std::uint16_t>((count & 0x3ff) | ((partial_index & 0x3) << 11) |
                                    (partial ? 0x2000 : 0) | (units_mm ? 0x4000 : 0));
}

std::uint16_t scan_value(std::uint16_t range, std::uint8_t high_bits, std::uint8_t measuring_mode) {
  const int bits = range_bits(measuring_mode);
  if (bits == 0) return range;
  const std::uint16_t mask = static_cast<std::uint16_t>((1u << bits) - 1);
  return static_cast<std::uint16_t>(std::min(range, mask) | (high_bits << bits));
}

// ---------------------------------------------------------------------------------------
// Requests as the scanner sees them

Request decode_request(const Frame& f) {
  Request r;
  r.command = f.command;
  const auto d = f.body;  // requests carry no status byte
  auto need = [&](bool ok, Request::Kind kind) {
    r.kind = ok ? kind : Request::kMalformed;
    return r;
  };
  switch (f.command) {
    case cmd::kOperatingMode:
      if (d.empty()) return need(false, Request::kOperatingMode);
      r.mode_byte = d[0];
      if (d[0] == mode::kInstallation) {
        r.password_size = std::min<std::size_t>(d.size() - 1, r.password.size());
        for (std::size_t i = 0; i < r.password_size; ++i) {
          r.password[i] = static_cast<char>(d[1 + i]);
        }
        return need(d.size() >= 2 && d.size() <= 9, Request::kOperatingMode);
      }
      return need(d.size() == 1, Request::kOperatingMode);
    case cmd::kVariant:
      if (d.size() == 4) {
        r.angle_deg = u16_at(d, 0);
        r.resolution_cdeg = u16_at(d, 2);
      }
      return need(d.size() == 4, Request::kVariant);
    case cmd::kReadConfig:
      return need(d.empty(), Request::kReadConfig);
    case cmd::kWriteConfig:
      if (d.size() == Config::kSize) std::memcpy(r.config.bytes.data(), d.data(), Config::kSize);
      return need(d.size() == Config::kSize, Request::kWriteConfig);
    case cmd::kStatus:
      return need(d.empty(), Request::kStatus);
    case cmd::kType:
      return need(d.empty(), Request::kType);
    case cmd::kErrors:
      return need(d.empty(), Request::kErrors);
    case cmd::kReset:
      return need(d.empty(), Request::kReset);
    case cmd::kRequestValues:
      if (!d.empty()) r.mode_byte = d[0];
      return need(!d.empty(), Request::kRequestValues);
    default:
      r.kind = Request::kUnknown;
      return r;
  }
}

// ---------------------------------------------------------------------------------------
// Scanner replies

Telegram reply(std::uint8_t command, std::span<const std::uint8_t> data, std::uint8_t status,
               std::uint8_t address) {
  return make(address, command, data, status);
}

Telegram mode_reply(std::uint8_t result, std::uint8_t status) {
  const std::uint8_t d[] = {result};
  return reply(cmd::kOperatingMode | 0x80, d, status);
}

Telegram variant_reply(bool accepted, int angle_deg, int resolution_cdeg, std::uint8_t status) {
  std::uint8_t d[5];
  d[0] = accepted ? 0x01 : 0x00;
  put_u16(d + 1, static_cast<std::uint16_t>(angle_deg));
  put_u16(d + 3, static_cast<std::uint16_t>(resolution_cdeg));
  return reply(cmd::kVariant | 0x80, d, status);
}

Telegram config_reply(const Config& c, std::uint8_t status) {
  return reply(cmd::kReadConfig | 0x80, c.bytes, status);
}

Telegram write_config_reply(bool accepted, const Config& c, std::uint8_t status) {
  std::array<std::uint8_t, 1 + Config::kSize> d{};
  d[0] = accepted ? 0x01 : 0x00;
  std::memcpy(d.data() + 1, c.bytes.data(), Config::kSize);
  return reply(cmd::kWriteConfig | 0x80, d, status);
}

Telegram status_reply(const StatusReply& s) {
  std::array<std::uint8_t, StatusReply::kDataSize> d{};
  for (std::size_t i = 0; i < 7; ++i) d[i] = static_cast<std::uint8_t>(s.software_version[i]);
  d[7] = s.operating_mode;
  d[8] = s.error_flag;
  d[101] = s.measuring_mode;
  put_u16(d.data() + 106, static_cast<std::uint16_t>(s.angle_deg));
  put_u16(d.data() + 108, static_cast<std::uint16_t>(s.resolution_cdeg));
  put_u16(d.data() + 115, s.baud_field);
  d[121] = s.units_mm ? 0x01 : 0x00;
  return reply(cmd::kStatus | 0x80, d, s.status);
}

Telegram type_reply(std::string_view text, std::uint8_t status) {
  const std::size_t n = std::min<std::size_t>(text.size(), 64);
  return reply(cmd::kType | 0x80,
               {reinterpret_cast<const std::uint8_t*>(text.data()), n}, status);
}

Telegram errors_reply(std::span<const ErrorsReply::Entry> entries, std::uint8_t status) {
  std::array<std::uint8_t, 64> d{};
  std::size_t n = 0;
  for (const auto& e : entries) {
    if (n + 2 > d.size()) break;
    d[n++] = e.type;
    d[n++] = e.code;
  }
  return reply(cmd::kErrors | 0x80, {d.data(), n}, status);
}

Telegram reset_reply(std::uint8_t status) { return reply(cmd::kResetAck, {}, status); }

Telegram power_on_telegram(std::string_view text, std::uint8_t status) {
  const std::size_t n = std::min<std::size_t>(text.size(), 64);
  return reply(cmd::kPowerOn, {reinterpret_cast<const std::uint8_t*>(text.data()), n}, status);
}

Telegram incorrect_command_reply(std::uint8_t status) {
  return reply(cmd::kIncorrect, {}, status);
}

Telegram scan_reply(std::span<const std::uint16_t> values, bool units_mm, std::uint8_t status,
                    bool partial, int partial_index,
                    std::optional<std::uint16_t> realtime_index) {
  if (values.size() > kMaxValues) return {};
  std::array<std::uint8_t, 4 + 2 * kMaxValues> d{};
  put_u16(d.data(), scan_count_word(static_cast<int>(values.size()), units_mm, partial,
                                    partial_index));
  std::size_t n = 2;
  for (const std::uint16_t v : values) {
    put_u16(d.data() + n, v);
    n += 2;
  }
  if (realtime_index) {
    put_u16(d.data() + n, *realtime_index);
    n += 2;
  }
  return reply(cmd::kScan, {d.data(), n}, status);
}

}  // namespace lasercam::sick

// PowerCube RS-232: framing with DLE escaping and BCC, commands and replies.
#include "lasercam/powercube.hpp"

#include <algorithm>
#include <cstring>

namespace lasercam::powercube {
namespace {

bool needs_escape(std::uint8_t b) { return b == kStx || b == kEtx || b == kDle; }

Message make(Direction dir, std::uint8_t id, std::initializer_list<std::uint8_t> d) {
  Message m;
  m.direction = dir;
  m.module_id = id;
  m.size = static_cast<std::uint8_t>(std::min<std::size_t>(d.size(), kMaxData));
  std::copy_n(d.begin(), m.size, m.data.begin());
  return m;
}

void put_f32(std::uint8_t* p, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(u >> (8 * i));
}

float get_f32(const std::uint8_t* p) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i) u |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t u = 0;
  for (int i = 0; i < 4; ++i) u |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return u;
}

}  // namespace

std::uint8_t bcc(std::uint8_t h0, std::uint8_t h1, std::span<const std::uint8_t> d) {
  std::uint16_t s = static_cast<std::uint16_t>(h0 + h1);
  for (const std::uint8_t b : d) s = static_cast<std::uint16_t>(s + b);
  return static_cast<std::uint8_t>((s + (s >> 8)) & 0xff);
}

Wire encode(const Message& m) {
  Wire w;
  if (m.module_id > 31 || m.size > kMaxData) return w;
  const std::uint8_t h0 = static_cast<std::uint8_t>(
      (m.direction == Direction::kToModule ? 0x04 : 0x08) | (m.module_id >> 3));
  const std::uint8_t h1 = static_cast<std::uint8_t>(((m.module_id & 7) << 5) | m.size);
  auto put = [&](std::uint8_t b) {
    if (needs_escape(b)) {
      w.buf[w.size++] = kDle;
      w.buf[w.size++] = static_cast<std::uint8_t>(b + 0x80);
    } else {
      w.buf[w.size++] = b;
    }
  };
  w.buf[w.size++] = kStx;
  put(h0);
  put(h1);
  for (std::size_t i = 0; i < m.size; ++i) put(m.data[i]);
  put(bcc(h0, h1, m.bytes()));
  w.buf[w.size++] = kEtx;
  return w;
}

// ---------------------------------------------------------------------------------------
// Decoder

void Decoder::reset() {
  in_frame_ = false;
  escape_ = false;
  overflow_ = false;
  bad_escape_ = false;
  n_ = 0;
  garbage_ = 0;
}

const DecodeEvent* Decoder::flush_garbage() {
  if (garbage_ == 0) return nullptr;
  event_ = DecodeEvent{};
  event_.kind = DecodeEvent::kGarbage;
  event_.skipped = garbage_;
  event_.offset = offset_;
  garbage_ = 0;
  return &event_;
}

const DecodeEvent* Decoder::step(std::uint8_t b) {
  if (b == kStx) {
    const DecodeEvent* ev = nullptr;
    if (in_frame_) {
      // A frame cut short by the next STX.
      ++counters_.malformed;
      event_ = DecodeEvent{};
      event_.kind = DecodeEvent::kMalformed;
      event_.offset = offset_ - 1;
      ev = &event_;
    } else {
      ev = flush_garbage();
      if (ev) event_.offset = offset_ - 1;
    }
    in_frame_ = true;
    escape_ = overflow_ = bad_escape_ = false;
    n_ = 0;
    return ev;
  }
  if (!in_frame_) {
    ++garbage_;
    ++counters_.garbage_bytes;
    return nullptr;
  }
  if (b == kEtx) {
    in_frame_ = false;
    return finish();
  }
  if (escape_) {
    escape_ = false;
    if (b == kStx + 0x80 || b == kEtx + 0x80 || b == kDle + 0x80) {
      b = static_cast<std::uint8_t>(b - 0x80);
    } else {
      bad_escape_ = true;
    }
  } else if (b == kDle) {
    escape_ = true;
    return nullptr;
  }
  if (n_ < raw_.size()) {
    raw_[n_++] = b;
  } else {
    overflow_ = true;
  }
  return nullptr;
}

const DecodeEvent* Decoder::finish() {
  event_ = DecodeEvent{};
  event_.offset = offset_;
  const bool shape_ok = !overflow_ && !bad_escape_ && !escape_ && n_ >= 3;
  const std::uint8_t h0 = shape_ok ? raw_[0] : 0;
  const std::uint8_t h1 = shape_ok ? raw_[1] : 0;
  const std::size_t dlc = h1 & 0x1f;
  const bool to_module = (h0 & 0xfc) == 0x04;
  const bool from_module = (h0 & 0xfc) == 0x08;
  if (!shape_ok || dlc > kMaxData || n_ != 3 + dlc || !(to_module || from_module)) {
    ++counters_.malformed;
    event_.kind = DecodeEvent::kMalformed;
    return &event_;
  }
  const std::span<const std::uint8_t> d(raw_.data() + 2, dlc);
  if (check_bcc_ && bcc(h0, h1, d) != raw_[2 + dlc]) {
    ++counters_.bad_bcc;
    event_.kind = DecodeEvent::kBadBcc;
    return &event_;
  }
  ++counters_.messages;
  event_.kind = DecodeEvent::kMessage;
  Message& m = event_.message;
  m.direction = to_module ? Direction::kToModule : Direction::kFromModule;
  m.module_id = static_cast<std::uint8_t>(((h0 & 0x3) << 3) | (h1 >> 5));
  m.size = static_cast<std::uint8_t>(dlc);
  std::copy(d.begin(), d.end(), m.data.begin());
  return &event_;
}

// ---------------------------------------------------------------------------------------
// Commands

std::size_t parameter_size(std::uint8_t parameter) {
  switch (parameter) {
    case par::kVersion:
      return 2;
    case par::kExtendedState:
      return 6;
    default:
      return 4;
  }
}

bool motion_with_ack(std::uint8_t mode) { return mode >= motion::kFrampAck; }

Message reset(std::uint8_t id) { return make(Direction::kToModule, id, {cmd::kReset}); }
Message home(std::uint8_t id) { return make(Direction::kToModule, id, {cmd::kHome}); }
Message halt(std::uint8_t id) { return make(Direction::kToModule, id, {cmd::kHalt}); }

Message get_extended(std::uint8_t id, std::uint8_t parameter) {
  return make(Direction::kToModule, id, {cmd::kGetExtended, parameter});
}

Message set_extended_u32(std::uint8_t id, std::uint8_t parameter, std::uint32_t v) {
  return make(Direction::kToModule, id,
              {cmd::kSetExtended, parameter, static_cast<std::uint8_t>(v),
               static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v >> 16),
               static_cast<std::uint8_t>(v >> 24)});
}

Message set_extended_f32(std::uint8_t id, std::uint8_t parameter, float v) {
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  return set_extended_u32(id, parameter, u);
}

Message set_motion_framp(std::uint8_t id, float position_rad, bool with_ack) {
  Message m = make(Direction::kToModule, id,
                   {cmd::kSetMotion, with_ack ? motion::kFrampAck : motion::kFramp, 0, 0, 0, 0});
  put_f32(m.data.data() + 2, position_rad);
  return m;
}

Message set_motion_fstep(std::uint8_t id, float position_rad, std::uint16_t time_ms,
                         bool with_ack) {
  Message m = make(Direction::kToModule, id,
                   {cmd::kSetMotion, with_ack ? motion::kFstepAck : motion::kFstep, 0, 0, 0, 0,
                    static_cast<std::uint8_t>(time_ms), static_cast<std::uint8_t>(time_ms >> 8)});
  put_f32(m.data.data() + 2, position_rad);
  return m;
}

float Request::value_f32() const { return get_f32(value.data()); }
std::uint32_t Request::value_u32() const { return get_u32(value.data()); }

Request decode_request(const Message& m) {
  Request r;
  r.module_id = m.module_id;
  if (m.direction != Direction::kToModule || m.size == 0) {
    r.kind = Request::kMalformed;
    return r;
  }
  const auto* d = m.data.data();
  switch (d[0]) {
    case cmd::kReset:
      r.kind = Request::kReset;
      return r;
    case cmd::kHome:
      r.kind = Request::kHome;
      return r;
    case cmd::kHalt:
      r.kind = Request::kHalt;
      return r;
    case cmd::kGetExtended:
      r.kind = m.size >= 2 ? Request::kGetExtended : Request::kMalformed;
      r.parameter = m.size >= 2 ? d[1] : 0;
      return r;
    case cmd::kSetExtended:
      if (m.size < 3) {
        r.kind = Request::kMalformed;
        return r;
      }
      r.kind = Request::kSetExtended;
      r.parameter = d[1];
      std::copy(d + 2, d + std::min<std::size_t>(m.size, 6), r.value.begin());
      return r;
    case cmd::kSetMotion: {
      if (m.size < 2) {
        r.kind = Request::kMalformed;
        return r;
      }
      r.kind = Request::kSetMotion;
      r.motion_mode = d[1];
      const bool step = r.motion_mode == motion::kFstep || r.motion_mode == motion::kFstepAck;
      const std::size_t need = step ? 8 : 6;
      if (m.size < need) {
        r.kind = Request::kMalformed;
        return r;
      }
      r.position_rad = get_f32(d + 2);
      std::copy(d + 2, d + 6, r.value.begin());
      if (step) r.time_ms = static_cast<std::uint16_t>(d[6] | (d[7] << 8));
      return r;
    }
    default:
      r.kind = Request::kUnknown;
      return r;
  }
}

// ---------------------------------------------------------------------------------------
// Replies

Message echo_reply(std::uint8_t id, std::uint8_t command) {
  return make(Direction::kFromModule, id, {command});
}

Message set_extended_reply(std::uint8_t id, std::uint8_t parameter, std::uint8_t status) {
  return make(Direction::kFromModule, id, {cmd::kSetExtended, parameter, status});
}

Message get_extended_reply(std::uint8_t id, std::uint8_t parameter,
                           std::span<const std::uint8_t> value) {
  Message m = make(Direction::kFromModule, id, {cmd::kGetExtended, parameter});
  const std::size_t n = std::min<std::size_t>(value.size(), kMaxData - 2);
  std::copy_n(value.begin(), n, m.data.begin() + 2);
  m.size = static_cast<std::uint8_t>(2 + n);
  return m;
}

Message get_extended_reply_u16(std::uint8_t id, std::uint8_t parameter, std::uint16_t v) {
  const std::uint8_t b[] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8)};
  return get_extended_reply(id, parameter, b);
}

Message get_extended_reply_u32(std::uint8_t id, std::uint8_t parameter, std::uint32_t v) {
  const std::uint8_t b[] = {static_cast<std::uint8_t>(v), static_cast<std::uint8_t>(v >> 8),
                            static_cast<std::uint8_t>(v >> 16), static_cast<std::uint8_t>(v >> 24)};
  return get_extended_reply(id, parameter, b);
}

Message get_extended_reply_f32(std::uint8_t id, std::uint8_t parameter, float v) {
  std::uint8_t b[4];
  put_f32(b, v);
  return get_extended_reply(id, parameter, b);
}

Message extended_state_reply(std::uint8_t id, float position_rad, std::uint8_t short_state,
                             std::uint8_t dio) {
  std::uint8_t b[6];
  put_f32(b, position_rad);
  b[4] = short_state;
  b[5] = dio;
  return get_extended_reply(id, par::kExtendedState, b);
}

Message set_motion_reply(std::uint8_t id, std::uint8_t mode) {
  return make(Direction::kFromModule, id, {cmd::kSetMotion, mode, 0x64});
}

Message set_motion_ack_reply(std::uint8_t id, std::uint8_t mode, float position_rad,
                             std::uint8_t short_state, std::uint8_t dio) {
  Message m = make(Direction::kFromModule, id, {cmd::kSetMotion, mode, 0, 0, 0, 0, short_state, dio});
  put_f32(m.data.data() + 2, position_rad);
  return m;
}

std::optional<float> Reply::as_f32() const {
  if (value_size < 4) return std::nullopt;
  return get_f32(value.data());
}
std::optional<std::uint32_t> Reply::as_u32() const {
  if (value_size < 4) return std::nullopt;
  return get_u32(value.data());
}
std::optional<std::uint16_t> Reply::as_u16() const {
  if (value_size < 2) return std::nullopt;
  return static_cast<std::uint16_t>(value[0] | (value[1] << 8));
}

std::optional<Reply> decode_reply(const Message& m) {
  if (m.direction != Direction::kFromModule || m.size == 0) return std::nullopt;
  Reply r;
  r.module_id = m.module_id;
  r.command = m.data[0];
  const auto* d = m.data.data();
  switch (r.command) {
    case cmd::kReset:
    case cmd::kHome:
    case cmd::kHalt:
      r.kind = Reply::kEcho;
      return r;
    case cmd::kSetExtended:
      if (m.size < 2) return std::nullopt;
      r.kind = Reply::kSetExtended;
      r.parameter = d[1];
      r.status = m.size >= 3 ? d[2] : 0;
      return r;
    case cmd::kGetExtended:
      if (m.size < 4) return std::nullopt;  // par + at least a u16
      r.kind = Reply::kGetExtended;
      r.parameter = d[1];
      r.value_size = static_cast<std::uint8_t>(m.size - 2);
      std::copy(d + 2, d + m.size, r.value.begin());
      if (r.parameter == par::kExtendedState) {
        if (r.value_size < 6) return std::nullopt;
        r.has_motion_state = true;
        r.position_rad = get_f32(d + 2);
        r.short_state = d[6];
        r.dio = d[7];
      }
      return r;
    case cmd::kSetMotion:
      if (m.size < 2) return std::nullopt;
      r.kind = Reply::kSetMotion;
      r.motion_mode = d[1];
      if (m.size >= 8) {
        r.has_motion_state = true;
        r.position_rad = get_f32(d + 2);
        r.short_state = d[6];
        r.dio = d[7];
      } else {
        r.status = m.size >= 3 ? d[2] : 0;
      }
      return r;
    default:
      r.kind = Reply::kUnknown;
      return r;
  }
}

}  // namespace lasercam::powercube

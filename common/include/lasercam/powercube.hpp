// Amtec / Schunk PowerCube RS-232 codec: pure (no I/O, no allocation), shared by the daemon
// (host side) and the simulator (module side). Facts from
// ../shared/reference/powercube-protocol.md.
//
// Frame: STX(02) | H0 | H1 | D0 .. D(n-1) | BCC | ETX(03), where
//   H0 = 0x04 | (id >> 3) host -> module, 0x08 | (id >> 3) module -> host,
//   H1 = ((id & 7) << 5) | DLC (DLC <= 8), BCC = (S + (S >> 8)) & 0xff with S the 16-bit sum
//   of H0, H1 and D; 0x02, 0x03, 0x10 among H0 .. BCC are sent as 10, b + 0x80.
//
// API:
//   Message m = powercube::get_extended(11, powercube::par::kActualPosition);
//   Wire w = powercube::encode(m);            // escaped bytes to write: w.bytes()
//   powercube::Decoder dec;                    // feed arbitrary chunks
//   dec.feed(chunk, [&](const powercube::DecodeEvent& ev) {
//     if (ev.kind == DecodeEvent::kMessage) { auto r = powercube::decode_reply(ev.message); }
//   });
//   The simulator decodes requests with decode_request() and answers with the reply encoders.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>

namespace lasercam::powercube {

inline constexpr std::uint8_t kStx = 0x02;
inline constexpr std::uint8_t kEtx = 0x03;
inline constexpr std::uint8_t kDle = 0x10;
inline constexpr std::size_t kMaxData = 8;
// STX + escaped (H0 H1 D0..D7 BCC) + ETX.
inline constexpr std::size_t kMaxWire = 2 + 2 * (2 + kMaxData + 1);

enum class Direction : std::uint8_t { kToModule, kFromModule };

struct Message {
  Direction direction = Direction::kToModule;
  std::uint8_t module_id = 0;  // 0..31
  std::uint8_t size = 0;       // DLC
  std::array<std::uint8_t, kMaxData> data{};
  [[nodiscard]] std::span<const std::uint8_t> bytes() const { return {data.data(), size}; }
  [[nodiscard]] std::uint8_t command() const { return size > 0 ? data[0] : 0xff; }
};

struct Wire {
  std::array<std::uint8_t, kMaxWire> buf{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::uint8_t> bytes() const { return {buf.data(), size}; }
};

// The BCC of the reference over H0, H1 and D.
[[nodiscard]] std::uint8_t bcc(std::uint8_t h0, std::uint8_t h1, std::span<const std::uint8_t> d);
// The frame on the wire (escaped). Empty if the id is above 31 or size above 8.
[[nodiscard]] Wire encode(const Message& m);

struct DecodeEvent {
  enum Kind : std::uint8_t {
    kMessage,    // `message` holds a frame with a good BCC
    kBadBcc,     // a complete frame whose BCC failed (dropped)
    kMalformed,  // a bad header, DLC, escape or size (dropped)
    kGarbage,    // `skipped` bytes outside any frame
  };
  Kind kind = kMessage;
  Message message;
  std::size_t skipped = 0;
  std::uint64_t offset = 0;  // stream offset just past the event's last byte
};

struct DecoderCounters {
  std::uint64_t messages = 0;
  std::uint64_t bad_bcc = 0;
  std::uint64_t malformed = 0;
  std::uint64_t garbage_bytes = 0;
};

// Byte-at-a-time decoder; STX restarts a frame, ETX ends it (neither is ever escaped, so the
// stream resynchronises on its own). check_bcc = false accepts any BCC (as libm5api does,
// for the simulator's leniency).
class Decoder {
 public:
  explicit Decoder(bool check_bcc = true) : check_bcc_(check_bcc) {}

  template <typename OnEvent>
  void feed(std::span<const std::uint8_t> bytes, OnEvent&& on_event) {
    for (const std::uint8_t b : bytes) {
      ++offset_;
      if (const DecodeEvent* ev = step(b)) on_event(*ev);
    }
  }
  // End of input: report garbage not yet reported.
  template <typename OnEvent>
  void flush(OnEvent&& on_event) {
    if (const DecodeEvent* ev = flush_garbage()) on_event(*ev);
  }
  void reset();
  [[nodiscard]] const DecoderCounters& counters() const { return counters_; }

 private:
  const DecodeEvent* step(std::uint8_t b);
  const DecodeEvent* finish();
  const DecodeEvent* flush_garbage();

  bool check_bcc_;
  bool in_frame_ = false;
  bool escape_ = false;
  bool overflow_ = false;
  bool bad_escape_ = false;
  std::array<std::uint8_t, 2 + kMaxData + 1> raw_{};
  std::size_t n_ = 0;
  std::size_t garbage_ = 0;
  std::uint64_t offset_ = 0;
  DecodeEvent event_;
  DecoderCounters counters_;
};

// ---------------------------------------------------------------------------------------
// Commands, parameters, modes, state bits

namespace cmd {
inline constexpr std::uint8_t kReset = 0x00;
inline constexpr std::uint8_t kHome = 0x01;
inline constexpr std::uint8_t kHalt = 0x02;
inline constexpr std::uint8_t kSetExtended = 0x08;
inline constexpr std::uint8_t kGetExtended = 0x0A;
inline constexpr std::uint8_t kSetMotion = 0x0B;
}  // namespace cmd

namespace par {
inline constexpr std::uint8_t kVersion = 0x1D;         // u16
inline constexpr std::uint8_t kState = 0x27;           // u32 bits
inline constexpr std::uint8_t kActualPosition = 0x3C;  // f32 rad
inline constexpr std::uint8_t kActualVelocity = 0x41;  // f32 rad/s
inline constexpr std::uint8_t kMinPosition = 0x45;
inline constexpr std::uint8_t kMaxPosition = 0x46;
inline constexpr std::uint8_t kMaxVelocity = 0x48;
inline constexpr std::uint8_t kMaxAcceleration = 0x4A;
inline constexpr std::uint8_t kMaxCurrent = 0x4C;
inline constexpr std::uint8_t kRampVelocity = 0x4F;
inline constexpr std::uint8_t kRampAcceleration = 0x50;
inline constexpr std::uint8_t kExtendedState = 0x62;   // f32 position, u8 short state, u8 dio
}  // namespace par

// Value size in bytes of a parameter's get-extended reply (4 for unknown ones).
[[nodiscard]] std::size_t parameter_size(std::uint8_t parameter);

namespace motion {
inline constexpr std::uint8_t kFramp = 0x04;  // f32 position
inline constexpr std::uint8_t kFstep = 0x06;  // f32 position, u16 time ms
inline constexpr std::uint8_t kFvel = 0x07;
inline constexpr std::uint8_t kFcur = 0x08;
inline constexpr std::uint8_t kIramp = 0x09;
inline constexpr std::uint8_t kIstep = 0x0B;
inline constexpr std::uint8_t kIvel = 0x0C;
inline constexpr std::uint8_t kIcur = 0x0D;
inline constexpr std::uint8_t kFrampAck = 0x0E;
inline constexpr std::uint8_t kFstepAck = 0x10;
inline constexpr std::uint8_t kFvelAck = 0x11;
}  // namespace motion
// Modes whose reply carries position, short state and dio.
[[nodiscard]] bool motion_with_ack(std::uint8_t mode);

namespace state {
inline constexpr std::uint32_t kError = 0x1;
inline constexpr std::uint32_t kHomeOk = 0x2;
inline constexpr std::uint32_t kHalted = 0x4;
inline constexpr std::uint32_t kPowerFault = 0x8;
inline constexpr std::uint32_t kTowError = 0x10;
inline constexpr std::uint32_t kCommError = 0x20;
inline constexpr std::uint32_t kHomeSwitch = 0x40;
inline constexpr std::uint32_t kLimitSwitch1 = 0x80;
inline constexpr std::uint32_t kLimitSwitch2 = 0x100;
inline constexpr std::uint32_t kMotion = 0x800;
inline constexpr std::uint32_t kRampEnd = 0x8000;
inline constexpr std::uint32_t kStepInProgress = 0x10000;
}  // namespace state

namespace short_state {
inline constexpr std::uint8_t kNotOk = 0x01;
inline constexpr std::uint8_t kSwitch1 = 0x02;
inline constexpr std::uint8_t kSwitch2 = 0x04;
inline constexpr std::uint8_t kSwitch3 = 0x08;
inline constexpr std::uint8_t kMotion = 0x10;
inline constexpr std::uint8_t kRampEnd = 0x20;
inline constexpr std::uint8_t kInProgress = 0x40;
inline constexpr std::uint8_t kBufferFull = 0x80;
}  // namespace short_state

// ---------------------------------------------------------------------------------------
// Host requests
[[nodiscard]] Message reset(std::uint8_t id);
[[nodiscard]] Message home(std::uint8_t id);
[[nodiscard]] Message halt(std::uint8_t id);
[[nodiscard]] Message get_extended(std::uint8_t id, std::uint8_t parameter);
[[nodiscard]] Message set_extended_u32(std::uint8_t id, std::uint8_t parameter, std::uint32_t v);
[[nodiscard]] Message set_extended_f32(std::uint8_t id, std::uint8_t parameter, float v);
[[nodiscard]] Message set_motion_framp(std::uint8_t id, float position_rad, bool with_ack = false);
[[nodiscard]] Message set_motion_fstep(std::uint8_t id, float position_rad, std::uint16_t time_ms,
                                       bool with_ack = false);

struct Request {
  enum Kind : std::uint8_t { kUnknown, kMalformed, kReset, kHome, kHalt, kSetExtended,
                             kGetExtended, kSetMotion };
  Kind kind = kUnknown;
  std::uint8_t module_id = 0;
  std::uint8_t parameter = 0;     // get/set extended
  std::array<std::uint8_t, 4> value{};  // set extended: raw LE
  std::uint8_t motion_mode = 0;   // set motion
  float position_rad = 0;         // FRAMP / FSTEP (and their ack variants)
  std::uint16_t time_ms = 0;      // FSTEP
  [[nodiscard]] float value_f32() const;
  [[nodiscard]] std::uint32_t value_u32() const;
};
// A host -> module message as the module sees it.
[[nodiscard]] Request decode_request(const Message& m);

// ---------------------------------------------------------------------------------------
// Module replies
[[nodiscard]] Message echo_reply(std::uint8_t id, std::uint8_t command);  // reset/home/halt
[[nodiscard]] Message set_extended_reply(std::uint8_t id, std::uint8_t parameter,
                                         std::uint8_t status = 0x64);
[[nodiscard]] Message get_extended_reply(std::uint8_t id, std::uint8_t parameter,
                                         std::span<const std::uint8_t> value);
[[nodiscard]] Message get_extended_reply_u16(std::uint8_t id, std::uint8_t parameter,
                                             std::uint16_t v);
[[nodiscard]] Message get_extended_reply_u32(std::uint8_t id, std::uint8_t parameter,
                                             std::uint32_t v);
[[nodiscard]] Message get_extended_reply_f32(std::uint8_t id, std::uint8_t parameter, float v);
[[nodiscard]] Message extended_state_reply(std::uint8_t id, float position_rad,
                                           std::uint8_t short_state, std::uint8_t dio);
[[nodiscard]] Message set_motion_reply(std::uint8_t id, std::uint8_t mode);  // 0B mode 64
[[nodiscard]] Message set_motion_ack_reply(std::uint8_t id, std::uint8_t mode, float position_rad,
                                           std::uint8_t short_state, std::uint8_t dio);

struct Reply {
  enum Kind : std::uint8_t { kUnknown, kEcho, kSetExtended, kGetExtended, kSetMotion };
  Kind kind = kUnknown;
  std::uint8_t module_id = 0;
  std::uint8_t command = 0;
  std::uint8_t parameter = 0;  // get/set extended
  std::uint8_t status = 0;     // set extended / set motion status byte (0x64 'd' = done)
  std::array<std::uint8_t, 6> value{};  // get extended: raw LE value
  std::uint8_t value_size = 0;
  std::uint8_t motion_mode = 0;
  bool has_motion_state = false;  // ack modes
  float position_rad = 0;         // ack modes, extended state
  std::uint8_t short_state = 0;
  std::uint8_t dio = 0;
  [[nodiscard]] std::optional<float> as_f32() const;
  [[nodiscard]] std::optional<std::uint32_t> as_u32() const;
  [[nodiscard]] std::optional<std::uint16_t> as_u16() const;
};
// A module -> host message; nullopt if it is not from a module or is malformed.
[[nodiscard]] std::optional<Reply> decode_reply(const Message& m);

}  // namespace lasercam::powercube

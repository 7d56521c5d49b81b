// SICK LMS 2xx serial protocol codec: pure (no I/O, no clock, no allocation per byte), shared
// by the daemon (host side) and the simulator (scanner side). Facts from
// ../shared/reference/sick-lms2xx-protocol.md.
//
// Frame: STX(02) | ADR | LEN (u16 LE) | CMD | DATA ... | [STATUS: replies] | CRC (u16 LE);
// LEN counts CMD .. STATUS. ADR 0x00 host -> scanner, 0x80 / 0x81 scanner -> host.
//
// API in four parts:
//   1. crc16(bytes) and encode_frame(...) build any telegram into a caller's buffer.
//   2. Framer: feed it arbitrary chunks; it calls back with Events (a whole frame with a good
//      CRC, an ACK or NAK byte outside a frame, a bad CRC, bytes skipped to resynchronise).
//      Frame views point into the framer's buffer and are valid only during the callback.
//        sick::Framer framer(sick::Framer::Accept::kScanner);
//        framer.feed(chunk, [&](const sick::Event& ev) { if (ev.kind == kFrame) ... });
//   3. Host side: encode a request (Telegram t = sick::request_status(); write t.bytes()),
//      decode a reply frame (decode_mode_reply(frame), decode_scan(frame, mode, scan), ...).
//   4. Scanner side (the simulator): decode_request(frame) -> Request, then encode replies
//      (mode_reply(...), scan_reply(...), ...).
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <type_traits>

namespace lasercam::sick {

inline constexpr std::uint8_t kStx = 0x02;
inline constexpr std::uint8_t kAck = 0x06;
inline constexpr std::uint8_t kNak = 0x15;
inline constexpr std::uint8_t kAddrHost = 0x00;     // host -> scanner
inline constexpr std::uint8_t kAddrScanner = 0x80;  // scanner -> host (0x81 also seen)

// LEN bounds. The largest telegram of the reference is a 401-value scan with the real-time
// index: CMD + count + 802 + index + STATUS = 808.
inline constexpr std::size_t kMaxLength = 812;
inline constexpr std::size_t kMaxFrame = kMaxLength + 6;  // STX ADR LEN(2) ... CRC(2)
inline constexpr std::size_t kMaxValues = 401;

// Commands (host requests). A reply's CMD is the request's + 0x80.
namespace cmd {
inline constexpr std::uint8_t kReset = 0x10;
inline constexpr std::uint8_t kOperatingMode = 0x20;
inline constexpr std::uint8_t kRequestValues = 0x30;
inline constexpr std::uint8_t kStatus = 0x31;
inline constexpr std::uint8_t kErrors = 0x32;
inline constexpr std::uint8_t kType = 0x3A;
inline constexpr std::uint8_t kVariant = 0x3B;
inline constexpr std::uint8_t kReadConfig = 0x74;
inline constexpr std::uint8_t kWriteConfig = 0x77;
// Replies without a request of their own.
inline constexpr std::uint8_t kPowerOn = 0x90;
inline constexpr std::uint8_t kResetAck = 0x91;
inline constexpr std::uint8_t kIncorrect = 0x92;
inline constexpr std::uint8_t kScan = 0xB0;
}  // namespace cmd

// Operating-mode bytes of 0x20.
namespace mode {
inline constexpr std::uint8_t kInstallation = 0x00;  // + password
inline constexpr std::uint8_t kStreamContinuous = 0x24;
inline constexpr std::uint8_t kOnRequest = 0x25;
inline constexpr std::uint8_t kBaud38400 = 0x40;
inline constexpr std::uint8_t kBaud19200 = 0x41;
inline constexpr std::uint8_t kBaud9600 = 0x42;
inline constexpr std::uint8_t kBaud500000 = 0x48;
}  // namespace mode

inline constexpr std::string_view kDefaultPassword = "SICK_LMS";

// Baud rate <-> 0x20 mode byte; nullopt for rates the LMS does not have.
[[nodiscard]] std::optional<std::uint8_t> baud_code(int baud);
[[nodiscard]] std::optional<int> baud_from_code(std::uint8_t code);
// The status block's baud field (offset 116-117) holds the same code; some firmwares
// put the rate divisor there. Accepts both forms, nullopt when neither.
[[nodiscard]] std::optional<int> baud_from_status_field(std::uint16_t field);

// The CRC-16 of the reference, over STX .. the byte before the CRC.
[[nodiscard]] std::uint16_t crc16(std::span<const std::uint8_t> bytes);

// Writes STX ADR LEN CMD data [status] CRC into out. Returns the frame size, 0 when the
// frame does not fit out or LEN would exceed kMaxLength.
std::size_t encode_frame(std::uint8_t address, std::uint8_t command,
                         std::span<const std::uint8_t> data, std::optional<std::uint8_t> status,
                         std::span<std::uint8_t> out);

// A telegram held by value (requests and the small replies).
struct Telegram {
  std::array<std::uint8_t, kMaxFrame> buf{};
  std::size_t size = 0;
  [[nodiscard]] std::span<const std::uint8_t> bytes() const { return {buf.data(), size}; }
  [[nodiscard]] bool empty() const { return size == 0; }
};

// A frame as the framer delivers it (CRC already checked).
struct Frame {
  std::uint8_t address = 0;
  std::uint8_t command = 0;
  // CMD+1 .. the byte before the CRC: for replies this ends with the STATUS byte.
  std::span<const std::uint8_t> body;
  std::span<const std::uint8_t> raw;  // the whole frame, STX .. CRC
  // Stream offset (bytes fed so far, counting from 0) just past the frame's last byte: maps
  // the frame to the time its last byte arrived, whatever the framer held back.
  std::uint64_t end_offset = 0;

  [[nodiscard]] bool from_scanner() const { return (address & 0x80) != 0; }
  // Replies: the data without the status byte, and the status byte.
  [[nodiscard]] std::span<const std::uint8_t> reply_data() const {
    return body.empty() ? body : body.first(body.size() - 1);
  }
  [[nodiscard]] std::uint8_t reply_status() const { return body.empty() ? 0 : body.back(); }
};

struct Event {
  enum Kind : std::uint8_t {
    kFrame,     // `frame` is valid
    kAck,       // an 0x06 byte outside a frame
    kNak,       // an 0x15 byte outside a frame
    kCrcError,  // a complete candidate frame whose CRC failed (dropped)
    kResync,    // `skipped` bytes dropped (garbage, a bad header or length, a cut frame)
  };
  Kind kind = kFrame;
  Frame frame;
  std::size_t skipped = 0;
  std::uint64_t offset = 0;  // stream offset of the event's last byte + 1
};

struct FramerCounters {
  std::uint64_t frames = 0;
  std::uint64_t acks = 0;
  std::uint64_t naks = 0;
  std::uint64_t crc_errors = 0;
  std::uint64_t resyncs = 0;        // runs of skipped bytes
  std::uint64_t skipped_bytes = 0;
};

// Incremental framer. Holds at most one frame's worth of bytes; a candidate frame that
// fails (bad length, bad CRC) gives up its STX only, and scanning resumes at the next byte,
// so a real frame that follows garbage (or is hidden behind a false start) is still found.
class Framer {
 public:
  enum class Accept : std::uint8_t {
    kScanner,  // ADR 0x80 / 0x81: the host's view
    kHost,     // ADR 0x00: the scanner's view
    kAny,
  };
  explicit Framer(Accept accept = Accept::kScanner) : accept_(accept) {}

  // Feeds bytes; calls on_event(const Event&) for each event, in stream order.
  template <typename OnEvent>
  void feed(std::span<const std::uint8_t> bytes, OnEvent&& on_event) {
    while (!bytes.empty()) {
      const std::size_t n = std::min(bytes.size(), buf_.size() - size_);
      std::copy_n(bytes.data(), n, buf_.data() + size_);
      size_ += n;
      offset_ += n;
      bytes = bytes.subspan(n);
      parse(Sink{&on_event, &invoke<std::remove_reference_t<OnEvent>>});
    }
  }
  // The line went quiet: give up a pending incomplete frame (its STX is skipped and the
  // rest rescanned). Call after a silence longer than a frame takes to arrive.
  template <typename OnEvent>
  void idle(OnEvent&& on_event) {
    flush_pending(Sink{&on_event, &invoke<std::remove_reference_t<OnEvent>>});
  }
  // Forget everything buffered (the port was reopened or its baud rate changed).
  void reset();

  [[nodiscard]] const FramerCounters& counters() const { return counters_; }
  [[nodiscard]] std::size_t buffered() const { return size_; }
  // Bytes still to come for the frame being received (0 when none is pending or its header
  // is not complete yet): lets a reader sleep until the frame can be whole.
  [[nodiscard]] std::size_t missing() const;
  [[nodiscard]] std::uint64_t offset() const { return offset_; }

 private:
  struct Sink {
    void* ctx;
    void (*fn)(void*, const Event&);
    void operator()(const Event& e) const { fn(ctx, e); }
  };
  template <typename F>
  static void invoke(void* ctx, const Event& e) {
    (*static_cast<F*>(ctx))(e);
  }
  void parse(Sink sink);
  void flush_pending(Sink sink);
  void skip(std::size_t n, Sink sink);
  void emit_skipped(Sink sink);
  [[nodiscard]] bool address_ok(std::uint8_t adr) const;

  Accept accept_;
  std::array<std::uint8_t, 2 * kMaxFrame> buf_{};
  std::size_t size_ = 0;
  std::size_t pos_ = 0;            // parse position within buf_
  std::uint64_t offset_ = 0;       // stream offset of buf_[size_]
  std::size_t pending_skip_ = 0;   // skipped bytes not yet reported
  std::uint64_t rescan_end_ = 0;   // stream offset up to which bytes are being rescanned
  FramerCounters counters_;
};

// ---------------------------------------------------------------------------------------
// Host requests (encoders)

[[nodiscard]] Telegram request_operating_mode(std::uint8_t mode_byte);
[[nodiscard]] Telegram request_installation_mode(std::string_view password = kDefaultPassword);
[[nodiscard]] Telegram request_stream_continuous();   // 0x20 0x24
[[nodiscard]] Telegram request_stop_stream();         // 0x20 0x25 (values on request)
// Empty telegram for a rate the LMS does not have.
[[nodiscard]] Telegram request_baud(int baud);
[[nodiscard]] Telegram request_variant(int angle_deg, int resolution_cdeg);
[[nodiscard]] Telegram request_read_config();
struct Config;
[[nodiscard]] Telegram request_write_config(const Config& config);
[[nodiscard]] Telegram request_status();
[[nodiscard]] Telegram request_type();
[[nodiscard]] Telegram request_errors();
[[nodiscard]] Telegram request_reset();
// 0x30 + sub-mode; 0x01 = one scan with all values.
[[nodiscard]] Telegram request_values(std::uint8_t sub_mode = 0x01);

// ---------------------------------------------------------------------------------------
// The 34 configuration bytes of 0x74 / 0x77.
struct Config {
  static constexpr std::size_t kSize = 34;
  std::array<std::uint8_t, kSize> bytes{};

  [[nodiscard]] std::uint8_t availability() const { return bytes[4]; }
  [[nodiscard]] std::uint8_t measuring_mode() const { return bytes[5]; }
  [[nodiscard]] bool units_mm() const { return bytes[6] == 0x01; }
  void set_measuring_mode(std::uint8_t m) { bytes[5] = m; }
  void set_units_mm(bool mm) { bytes[6] = mm ? 0x01 : 0x00; }
  // A plausible factory configuration (mode 0x00, cm), for the simulator.
  [[nodiscard]] static Config factory_default();
  bool operator==(const Config&) const = default;
};

// Availability bits (config byte 4).
inline constexpr std::uint8_t kAvailabilityHigh = 0x01;
inline constexpr std::uint8_t kAvailabilityRealTimeIndex = 0x02;
inline constexpr std::uint8_t kAvailabilityNoDazzle = 0x04;

// ---------------------------------------------------------------------------------------
// Replies (host side decoders; nullopt when the frame is not that reply or is malformed)

// A0: result 0x00 ok, 0x01 wrong password, 0x02 fault.
struct ModeReply {
  std::uint8_t result = 0;
  std::uint8_t status = 0;
  [[nodiscard]] bool ok() const { return result == 0x00; }
};
[[nodiscard]] std::optional<ModeReply> decode_mode_reply(const Frame& f);

// BB: accepted flag, the variant now in force.
struct VariantReply {
  bool accepted = false;
  int angle_deg = 0;
  int resolution_cdeg = 0;
  std::uint8_t status = 0;
};
[[nodiscard]] std::optional<VariantReply> decode_variant_reply(const Frame& f);

// F4: the configuration.
[[nodiscard]] std::optional<Config> decode_config_reply(const Frame& f);

// F7: accepted flag and the echoed configuration.
struct WriteConfigReply {
  bool accepted = false;
  Config config;
};
[[nodiscard]] std::optional<WriteConfigReply> decode_write_config_reply(const Frame& f);

// B1: the fields drivers use (offsets counting CMD as [0]).
struct StatusReply {
  static constexpr std::size_t kDataSize = 152;  // data bytes after CMD, before STATUS
  std::array<char, 8> software_version{};  // [1-7], NUL-terminated
  std::uint8_t operating_mode = 0;         // [8]
  std::uint8_t error_flag = 0;             // [9]
  std::uint8_t measuring_mode = 0;         // [102]
  int angle_deg = 0;                       // [107-108]
  int resolution_cdeg = 0;                 // [109-110]
  std::uint16_t baud_field = 0;            // [116-117]
  bool units_mm = false;                   // [122]
  std::uint8_t status = 0;
};
[[nodiscard]] std::optional<StatusReply> decode_status_reply(const Frame& f);

// BA: the type string (e.g. "LMS200;30106;V02.10"), without trailing NULs.
struct TypeReply {
  std::array<char, 64> text{};
  std::size_t size = 0;
  [[nodiscard]] std::string_view view() const { return {text.data(), size}; }
};
[[nodiscard]] std::optional<TypeReply> decode_type_reply(const Frame& f);

// B2: (type, code) pairs.
struct ErrorsReply {
  struct Entry {
    std::uint8_t type = 0;
    std::uint8_t code = 0;
  };
  std::array<Entry, 32> entries{};
  std::size_t count = 0;
};
[[nodiscard]] std::optional<ErrorsReply> decode_errors_reply(const Frame& f);

// 91 (reset acknowledged) / 90 (power-on telegram, ASCII text).
[[nodiscard]] bool is_reset_reply(const Frame& f);
[[nodiscard]] bool is_power_on(const Frame& f);
[[nodiscard]] bool is_incorrect_command(const Frame& f);

// ---------------------------------------------------------------------------------------
// B0 scans

// Per-beam codes; the values equal laser_scan_t's CODE_* constants (a test checks).
enum class BeamCode : std::int8_t {
  kValid = 0,
  kInvalid = 1,       // 8191 (13-bit modes); all ones in wider modes
  kDazzle = 2,        // 8190
  kOverflow = 3,      // 8189
  kSnrTooLow = 4,     // 8187
  kChannelError = 5,  // 8186
  kAboveMaximum = 6,  // 8183
  kNoReturn = 7,      // 0, or beyond the mode's maximum range
};

// Range bits of a measuring mode (0x00-0x02: 13, 0x03-0x04: 14, 0x05-0x06: 15); 0 if unknown.
[[nodiscard]] int range_bits(std::uint8_t measuring_mode);
// The mode's maximum range in metres (8/16/32 m in mm; 80 m in cm).
[[nodiscard]] double max_range_m(std::uint8_t measuring_mode, bool units_mm);
// The code of a raw range (the value with its high bits removed).
[[nodiscard]] BeamCode classify_range(std::uint16_t range, std::uint8_t measuring_mode,
                                      bool units_mm);
// Raw range field for a special code (the inverse of classify_range for codes != kValid,
// kNoReturn -> 0).
[[nodiscard]] std::uint16_t special_range(BeamCode code, std::uint8_t measuring_mode);

struct Scan {
  int count = 0;               // values
  bool units_mm = false;       // count word bits 14-15
  bool partial = false;        // bit 13
  int partial_index = 0;       // bits 11-12
  bool has_realtime_index = false;
  std::uint16_t realtime_index = 0;
  std::uint8_t status = 0;
  std::array<std::uint16_t, kMaxValues> raw{};      // the values as sent
  std::array<float, kMaxValues> range_m{};          // 0 where code != kValid
  std::array<std::uint8_t, kMaxValues> flags{};     // the bits above the range bits
  std::array<BeamCode, kMaxValues> code{};
};

enum class ScanError : std::uint8_t {
  kNotAScan,      // CMD is not B0
  kTooShort,
  kBadCount,      // the count word disagrees with the telegram's length, or > kMaxValues
  kBadUnits,      // units bits 10 or 11
  kBadMode,       // measuring mode outside 0x00-0x06
};
[[nodiscard]] std::string_view to_string(ScanError e);

// Decodes a B0 frame for the configured measuring mode into `out` (no allocation).
// Returns nullopt on success.
[[nodiscard]] std::optional<ScanError> decode_scan(const Frame& f, std::uint8_t measuring_mode,
                                                   Scan& out);

// Count word for a B0 telegram.
[[nodiscard]] std::uint16_t scan_count_word(int count, bool units_mm, bool partial = false,
                                            int partial_index = 0);
// A raw value: range field (clamped to the mode's bits) plus the high bits.
[[nodiscard]] std::uint16_t scan_value(std::uint16_t range, std::uint8_t high_bits,
                                       std::uint8_t measuring_mode);

// ---------------------------------------------------------------------------------------
// Host requests as the scanner sees them (the simulator's decoder)

struct Request {
  enum Kind : std::uint8_t {
    kUnknown,          // a command not in the reference (answer 0x92)
    kMalformed,        // a known command with the wrong data length
    kOperatingMode,    // mode_byte; password for installation mode
    kVariant,          // angle_deg, resolution_cdeg
    kReadConfig,
    kWriteConfig,      // config
    kStatus,
    kType,
    kErrors,
    kReset,
    kRequestValues,    // mode_byte = sub-mode
  };
  Kind kind = kUnknown;
  std::uint8_t command = 0;
  std::uint8_t mode_byte = 0;
  std::array<char, 8> password{};
  std::size_t password_size = 0;
  int angle_deg = 0;
  int resolution_cdeg = 0;
  Config config;
  [[nodiscard]] std::string_view password_view() const { return {password.data(), password_size}; }
};
[[nodiscard]] Request decode_request(const Frame& f);

// ---------------------------------------------------------------------------------------
// Scanner replies (the simulator's encoders). `status` is the trailing status byte.

[[nodiscard]] Telegram reply(std::uint8_t command, std::span<const std::uint8_t> data,
                             std::uint8_t status, std::uint8_t address = kAddrScanner);
[[nodiscard]] Telegram mode_reply(std::uint8_t result, std::uint8_t status);
[[nodiscard]] Telegram variant_reply(bool accepted, int angle_deg, int resolution_cdeg,
                                     std::uint8_t status);
[[nodiscard]] Telegram config_reply(const Config& c, std::uint8_t status);
[[nodiscard]] Telegram write_config_reply(bool accepted, const Config& c, std::uint8_t status);
[[nodiscard]] Telegram status_reply(const StatusReply& s);
[[nodiscard]] Telegram type_reply(std::string_view text, std::uint8_t status);
[[nodiscard]] Telegram errors_reply(std::span<const ErrorsReply::Entry> entries,
                                    std::uint8_t status);
[[nodiscard]] Telegram reset_reply(std::uint8_t status);
[[nodiscard]] Telegram power_on_telegram(std::string_view text, std::uint8_t status);
[[nodiscard]] Telegram incorrect_command_reply(std::uint8_t status);
// A B0 telegram from raw values (scan_value(...) each); empty if more than kMaxValues.
[[nodiscard]] Telegram scan_reply(std::span<const std::uint16_t> values, bool units_mm,
                                  std::uint8_t status, bool partial = false,
                                  int partial_index = 0,
                                  std::optional<std::uint16_t> realtime_index = std::nullopt);

}  // namespace lasercam::sick

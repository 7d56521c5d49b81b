// In-process fakes of the devices, written on the protocol codecs: a SICK LMS that answers
// the host's requests (ACK, reply; baud switching; configuration; streaming on demand) and a
// PowerCube module (state bits, homing, FRAMP as an instant move when asked). Both are Links
// the drivers write to; what they answer is queued for the test to feed back.
#pragma once

#include <cstdint>
#include <deque>
#include <vector>

#include "lasercam/powercube.hpp"
#include "lasercam/sick.hpp"
#include "link.hpp"

namespace fakes {

namespace sick = lasercam::sick;
namespace pc = lasercam::powercube;
using Bytes = std::vector<std::uint8_t>;

class FakeSick final : public lasercamd::Link {
 public:
  int scanner_baud = 9600;  // what the scanner talks at
  int host_baud = 0;        // what the host port is set to
  sick::Config config = sick::Config::factory_default();
  bool streaming = false;
  bool installation = false;
  int eeprom_writes = 0;
  int requests = 0;
  Bytes out;  // bytes for the host (only when the rates match)
  std::vector<std::uint8_t> commands;

  void set_baud(int baud) override { host_baud = baud; }
  void write(std::span<const std::uint8_t> bytes) override {
    if (host_baud != scanner_baud) return;  // garbage to the scanner: no answer
    framer_.feed(bytes, [&](const sick::Event& e) {
      if (e.kind == sick::Event::kFrame) handle(e.frame);
    });
  }
  Bytes take() { return std::exchange(out, {}); }
  // One B0 telegram (361 values, mode 3 mm) with the real-time index if configured.
  Bytes scan(std::uint16_t index, std::uint16_t range_mm = 2000) const {
    std::vector<std::uint16_t> v(361);
    for (std::size_t j = 0; j < v.size(); ++j) {
      v[j] = sick::scan_value(static_cast<std::uint16_t>(range_mm + j), j % 4, 0x03);
    }
    std::optional<std::uint16_t> rti;
    if (config.availability() & sick::kAvailabilityRealTimeIndex) rti = index;
    const auto t = sick::scan_reply(v, config.units_mm(), 0x10, false, 0, rti);
    return Bytes(t.bytes().begin(), t.bytes().end());
  }

 private:
  void reply(const sick::Telegram& t) {
    out.push_back(sick::kAck);
    out.insert(out.end(), t.bytes().begin(), t.bytes().end());
  }
  void handle(const sick::Frame& f) {
    ++requests;
    const auto r = sick::decode_request(f);
    commands.push_back(f.command);
    switch (r.kind) {
      case sick::Request::kStatus: {
        sick::StatusReply s;
        s.operating_mode = streaming ? 0x24 : 0x25;
        s.measuring_mode = config.measuring_mode();
        s.units_mm = config.units_mm();
        s.angle_deg = 180;
        s.resolution_cdeg = 50;
        s.baud_field = *sick::baud_code(scanner_baud);
        s.status = 0x10;
        reply(sick::status_reply(s));
        break;
      }
      case sick::Request::kOperatingMode:
        if (r.mode_byte == sick::mode::kInstallation) {
          installation = r.password_view() == "SICK_LMS";
          reply(sick::mode_reply(installation ? 0 : 1, 0x10));
        } else if (auto b = sick::baud_from_code(r.mode_byte)) {
          reply(sick::mode_reply(0, 0x10));
          scanner_baud = *b;  // after the reply, at the old rate
        } else {
          streaming = r.mode_byte == sick::mode::kStreamContinuous;
          reply(sick::mode_reply(0, 0x10));
        }
        break;
      case sick::Request::kVariant:
        reply(sick::variant_reply(true, r.angle_deg, r.resolution_cdeg, 0x10));
        break;
      case sick::Request::kReadConfig:
        reply(sick::config_reply(config, 0x10));
        break;
      case sick::Request::kWriteConfig:
        if (installation) {
          config = r.config;
          ++eeprom_writes;
        }
        reply(sick::write_config_reply(installation, config, 0x10));
        break;
      default:
        reply(sick::incorrect_command_reply(0x10));
        break;
    }
  }
  sick::Framer framer_{sick::Framer::Accept::kHost};
};

class FakeCube final : public lasercamd::Link {
 public:
  std::uint8_t id = 11;
  std::uint32_t state = 0;  // 0x27 bits
  float position = 0;
  float target = 0;
  bool moving = false;
  int homes = 0, resets = 0, halts = 0, moves = 0;
  bool silent = false;  // the device vanished
  Bytes out;

  void set_baud(int) override {}
  void write(std::span<const std::uint8_t> bytes) override {
    dec_.feed(bytes, [&](const pc::DecodeEvent& e) {
      if (e.kind == pc::DecodeEvent::kMessage) handle(e.message);
    });
  }
  Bytes take() { return std::exchange(out, {}); }
  // The move completes.
  void arrive() {
    position = target;
    moving = false;
  }

 private:
  void send(const pc::Message& m) {
    if (silent) return;
    const auto w = pc::encode(m);
    out.insert(out.end(), w.bytes().begin(), w.bytes().end());
  }
  void handle(const pc::Message& m) {
    if (m.module_id != id) return;
    const auto r = pc::decode_request(m);
    switch (r.kind) {
      case pc::Request::kReset:
        ++resets;
        state &= ~pc::state::kError;
        send(pc::echo_reply(id, pc::cmd::kReset));
        break;
      case pc::Request::kHome:
        ++homes;
        state |= pc::state::kHomeOk;
        position = 0;
        send(pc::echo_reply(id, pc::cmd::kHome));
        break;
      case pc::Request::kHalt:
        ++halts;
        moving = false;
        send(pc::echo_reply(id, pc::cmd::kHalt));
        break;
      case pc::Request::kGetExtended:
        if (r.parameter == pc::par::kVersion) send(pc::get_extended_reply_u16(id, r.parameter, 0x3518));
        if (r.parameter == pc::par::kState) send(pc::get_extended_reply_u32(id, r.parameter, state));
        if (r.parameter == pc::par::kExtendedState) {
          std::uint8_t ss = 0;
          if (state & pc::state::kError) ss |= pc::short_state::kNotOk;
          if (moving) ss |= pc::short_state::kMotion;
          else ss |= pc::short_state::kRampEnd;
          send(pc::extended_state_reply(id, position, ss, 0));
        }
        break;
      case pc::Request::kSetExtended:
        send(pc::set_extended_reply(id, r.parameter));
        break;
      case pc::Request::kSetMotion:
        ++moves;
        target = r.position_rad;
        moving = true;
        send(pc::set_motion_reply(id, r.motion_mode));
        break;
      default:
        break;
    }
  }
  pc::Decoder dec_;
};

}  // namespace fakes

// PowerCube codec: the reference's example, escaping, BCC, resynchronisation, every command
// and reply through encode and decode.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "lasercam/powercube.hpp"

namespace pc = lasercam::powercube;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes wire(const pc::Message& m) {
  const auto w = pc::encode(m);
  return Bytes(w.bytes().begin(), w.bytes().end());
}

struct Decoded {
  std::vector<pc::Message> messages;
  int bad_bcc = 0, malformed = 0;
  std::size_t garbage = 0;
};

Decoded decode(const Bytes& in, std::size_t chunk = 0, bool check_bcc = true) {
  pc::Decoder dec(check_bcc);
  Decoded d;
  auto on = [&](const pc::DecodeEvent& e) {
    switch (e.kind) {
      case pc::DecodeEvent::kMessage:
        d.messages.push_back(e.message);
        break;
      case pc::DecodeEvent::kBadBcc:
        ++d.bad_bcc;
        break;
      case pc::DecodeEvent::kMalformed:
        ++d.malformed;
        break;
      case pc::DecodeEvent::kGarbage:
        d.garbage += e.skipped;
        break;
    }
  };
  if (chunk == 0) chunk = std::max<std::size_t>(in.size(), 1);
  for (std::size_t i = 0; i < in.size(); i += chunk) {
    dec.feed(std::span<const std::uint8_t>(in.data() + i, std::min(chunk, in.size() - i)), on);
  }
  dec.flush(on);
  return d;
}

pc::Message one(const Bytes& in) {
  const auto d = decode(in);
  EXPECT_EQ(d.messages.size(), 1u);
  return d.messages.empty() ? pc::Message{} : d.messages[0];
}

}  // namespace

TEST(PowerCube, ReferenceGetVersionExample) {
  const Bytes request = {0x02, 0x05, 0x62, 0x0A, 0x1D, 0x8E, 0x03};
  EXPECT_EQ(wire(pc::get_extended(11, pc::par::kVersion)), request);
  const Bytes reply = {0x02, 0x09, 0x64, 0x0A, 0x1D, 0x18, 0x35, 0xE1, 0x03};
  EXPECT_EQ(wire(pc::get_extended_reply_u16(11, pc::par::kVersion, 0x3518)), reply);

  const auto m = one(reply);
  EXPECT_EQ(m.direction, pc::Direction::kFromModule);
  EXPECT_EQ(m.module_id, 11);
  const auto r = pc::decode_reply(m);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, pc::Reply::kGetExtended);
  EXPECT_EQ(r->parameter, pc::par::kVersion);
  EXPECT_EQ(r->as_u16(), 0x3518);

  const auto q = pc::decode_request(one(request));
  EXPECT_EQ(q.kind, pc::Request::kGetExtended);
  EXPECT_EQ(q.module_id, 11);
  EXPECT_EQ(q.parameter, pc::par::kVersion);
}

TEST(PowerCube, BccAndHeaderForEveryId) {
  for (std::uint8_t id = 0; id < 32; ++id) {
    for (auto dir : {pc::Direction::kToModule, pc::Direction::kFromModule}) {
      pc::Message m = pc::get_extended(id, pc::par::kActualPosition);
      m.direction = dir;
      const auto back = one(wire(m));
      EXPECT_EQ(back.module_id, id);
      EXPECT_EQ(back.direction, dir);
      EXPECT_EQ(back.size, 2);
    }
  }
  pc::Message bad;
  bad.module_id = 32;
  EXPECT_EQ(pc::encode(bad).size, 0u);
}

TEST(PowerCube, EscapingOfStxEtxDle) {
  // A value full of 02, 03 and 10 bytes, and id 2 / 16 whose headers need escaping.
  const Bytes raw = {0x02, 0x03, 0x10, 0x10};
  for (std::uint8_t id : {2, 16, 11}) {
    pc::Message m = pc::get_extended_reply(id, 0x10, raw);
    const Bytes w = wire(m);
    // STX and ETX only at the ends.
    for (std::size_t i = 1; i + 1 < w.size(); ++i) {
      EXPECT_NE(w[i], 0x02);
      EXPECT_NE(w[i], 0x03);
      if (w[i] == 0x10) {
        ASSERT_LT(i + 2, w.size());
        EXPECT_TRUE(w[i + 1] == 0x82 || w[i + 1] == 0x83 || w[i + 1] == 0x90);
        ++i;
      }
    }
    const auto back = one(w);
    EXPECT_EQ(back.module_id, id);
    EXPECT_EQ(Bytes(back.bytes().begin(), back.bytes().end()),
              Bytes({0x0A, 0x10, 0x02, 0x03, 0x10, 0x10}));
  }
}

TEST(PowerCube, BadBccRejectedUnlessLenient) {
  Bytes w = wire(pc::reset(11));
  w[w.size() - 2] ^= 0x01;  // BCC (not an escape here)
  auto d = decode(w);
  EXPECT_EQ(d.messages.size(), 0u);
  EXPECT_EQ(d.bad_bcc, 1);
  d = decode(w, 0, false);
  EXPECT_EQ(d.messages.size(), 1u);
}

TEST(PowerCube, GarbageCutFramesAndBadLengths) {
  const Bytes a = wire(pc::get_extended_reply_f32(11, pc::par::kActualPosition, 0.5f));
  const Bytes b = wire(pc::echo_reply(11, pc::cmd::kHome));
  Bytes in = {0x55, 0x66, 0x03, 0x10};            // garbage, a stray ETX and DLE
  in.insert(in.end(), a.begin(), a.begin() + 5);  // cut: the next STX restarts
  in.insert(in.end(), b.begin(), b.end());
  in.insert(in.end(), {0x02, 0x09, 0x6F, 0x00, 0x03});  // DLC 15 > 8
  in.insert(in.end(), {0x02, 0x09, 0x62, 0x00, 0x6B, 0x03});  // DLC 2 but 1 data byte
  in.insert(in.end(), {0x02, 0x09, 0x61, 0x10, 0x41, 0x00, 0x03});  // bad escape
  in.insert(in.end(), {0x02, 0x19, 0x61, 0x00, 0x7A, 0x03});  // H0 0x19: no direction
  Bytes long_frame = {0x02};
  for (int i = 0; i < 20; ++i) long_frame.push_back(0x44);
  long_frame.push_back(0x03);
  in.insert(in.end(), long_frame.begin(), long_frame.end());
  in.insert(in.end(), a.begin(), a.end());
  for (std::size_t chunk : {0, 1, 3}) {
    const auto d = decode(in, chunk);
    ASSERT_EQ(d.messages.size(), 2u) << chunk;
    EXPECT_EQ(d.messages[0].command(), pc::cmd::kHome);
    EXPECT_EQ(pc::decode_reply(d.messages[1])->as_f32(), 0.5f);
    EXPECT_EQ(d.malformed, 6);
    EXPECT_EQ(d.garbage, 4u);
  }
}

TEST(PowerCube, RandomNoiseNeverYieldsAMessageWithBadBcc) {
  std::mt19937 rng(7);
  Bytes in;
  std::vector<Bytes> sent;
  for (int k = 0; k < 300; ++k) {
    Bytes w = wire(pc::extended_state_reply(11, 0.001f * k, 0x10, 0));
    sent.push_back(w);
    if (k % 4 == 1) w[1 + rng() % (w.size() - 2)] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    if (k % 9 == 2) {
      for (int g = 0; g < 10; ++g) in.push_back(static_cast<std::uint8_t>(rng()));
    }
    in.insert(in.end(), w.begin(), w.end());
  }
  const auto d = decode(in, 17);
  for (const auto& m : d.messages) {
    const Bytes back = wire(m);
    bool found = false;
    for (const auto& s : sent) found = found || s == back;
    EXPECT_TRUE(found);
  }
  EXPECT_GE(d.messages.size(), 300u - 75u - 34u);
}

TEST(PowerCube, RequestsRoundTrip) {
  using R = pc::Request;
  EXPECT_EQ(pc::decode_request(one(wire(pc::reset(11)))).kind, R::kReset);
  EXPECT_EQ(pc::decode_request(one(wire(pc::home(11)))).kind, R::kHome);
  EXPECT_EQ(pc::decode_request(one(wire(pc::halt(11)))).kind, R::kHalt);

  auto r = pc::decode_request(one(wire(pc::set_extended_f32(11, pc::par::kRampVelocity, 0.75f))));
  EXPECT_EQ(r.kind, R::kSetExtended);
  EXPECT_EQ(r.parameter, pc::par::kRampVelocity);
  EXPECT_EQ(r.value_f32(), 0.75f);
  r = pc::decode_request(one(wire(pc::set_extended_u32(11, pc::par::kState, 0xDEADBEEF))));
  EXPECT_EQ(r.value_u32(), 0xDEADBEEFu);

  for (bool ack : {false, true}) {
    r = pc::decode_request(one(wire(pc::set_motion_framp(11, -0.6f, ack))));
    EXPECT_EQ(r.kind, R::kSetMotion);
    EXPECT_EQ(r.motion_mode, ack ? pc::motion::kFrampAck : pc::motion::kFramp);
    EXPECT_EQ(r.position_rad, -0.6f);
    EXPECT_EQ(pc::motion_with_ack(r.motion_mode), ack);
    r = pc::decode_request(one(wire(pc::set_motion_fstep(11, 0.3f, 1500, ack))));
    EXPECT_EQ(r.motion_mode, ack ? pc::motion::kFstepAck : pc::motion::kFstep);
    EXPECT_EQ(r.position_rad, 0.3f);
    EXPECT_EQ(r.time_ms, 1500);
  }
  // Malformed: set motion FSTEP without its time; unknown command.
  pc::Message m = pc::set_motion_fstep(11, 0.3f, 10);
  m.size = 6;
  EXPECT_EQ(pc::decode_request(m).kind, R::kMalformed);
  m.data[0] = 0x77;
  EXPECT_EQ(pc::decode_request(m).kind, R::kUnknown);
  // A reply is not a request.
  EXPECT_EQ(pc::decode_request(pc::echo_reply(11, 0)).kind, R::kMalformed);
}

TEST(PowerCube, RepliesRoundTrip) {
  using R = pc::Reply;
  for (std::uint8_t c : {pc::cmd::kReset, pc::cmd::kHome, pc::cmd::kHalt}) {
    auto r = pc::decode_reply(one(wire(pc::echo_reply(11, c))));
    ASSERT_TRUE(r);
    EXPECT_EQ(r->kind, R::kEcho);
    EXPECT_EQ(r->command, c);
  }
  auto r = pc::decode_reply(one(wire(pc::set_extended_reply(11, pc::par::kRampAcceleration))));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, R::kSetExtended);
  EXPECT_EQ(r->parameter, pc::par::kRampAcceleration);
  EXPECT_EQ(r->status, 0x64);

  const std::uint32_t bits = pc::state::kHomeOk | pc::state::kMotion | pc::state::kError;
  r = pc::decode_reply(one(wire(pc::get_extended_reply_u32(11, pc::par::kState, bits))));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->as_u32(), bits);
  EXPECT_EQ(pc::parameter_size(pc::par::kState), 4u);
  EXPECT_EQ(pc::parameter_size(pc::par::kVersion), 2u);
  EXPECT_EQ(pc::parameter_size(pc::par::kExtendedState), 6u);

  r = pc::decode_reply(one(wire(pc::extended_state_reply(11, -0.42f, 0x30, 0x01))));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->has_motion_state);
  EXPECT_EQ(r->position_rad, -0.42f);
  EXPECT_EQ(r->short_state, 0x30);
  EXPECT_EQ(r->dio, 0x01);

  r = pc::decode_reply(one(wire(pc::set_motion_reply(11, pc::motion::kFramp))));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->kind, R::kSetMotion);
  EXPECT_EQ(r->motion_mode, pc::motion::kFramp);
  EXPECT_EQ(r->status, 0x64);
  EXPECT_FALSE(r->has_motion_state);

  r = pc::decode_reply(one(wire(pc::set_motion_ack_reply(11, pc::motion::kFstepAck, 0.2f,
                                                         pc::short_state::kMotion, 0))));
  ASSERT_TRUE(r);
  EXPECT_TRUE(r->has_motion_state);
  EXPECT_EQ(r->position_rad, 0.2f);
  EXPECT_EQ(r->short_state, pc::short_state::kMotion);

  // A request is not a reply; a get-extended reply without a value is malformed.
  EXPECT_FALSE(pc::decode_reply(pc::reset(11)));
  pc::Message m = pc::get_extended_reply(11, pc::par::kActualPosition, {});
  EXPECT_FALSE(pc::decode_reply(m));
}

TEST(PowerCube, GoldenStream) {
  std::ifstream in(std::string(LASERCAM_SOURCE_DIR) + "/tests/data/powercube_stream_golden.bin",
                   std::ios::binary);
  ASSERT_TRUE(in);
  const Bytes data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto d = decode(data, 5);
  ASSERT_EQ(d.messages.size(), 8u);
  EXPECT_EQ(d.bad_bcc, 1);
  EXPECT_EQ(d.malformed, 1);
  for (const auto& m : d.messages) EXPECT_EQ(m.module_id, 11);
  const auto state = pc::decode_reply(d.messages[2]);
  EXPECT_EQ(state->as_u32(), pc::state::kHomeOk | pc::state::kRampEnd);
  const auto ext = pc::decode_reply(d.messages[6]);
  EXPECT_EQ(ext->position_rad, -0.25f);
  EXPECT_EQ(ext->short_state, pc::short_state::kMotion);
  EXPECT_EQ(pc::decode_reply(d.messages[7])->as_f32(), 0.125f);
}

// SICK LMS 2xx codec: the reference's test vectors, the framer's resynchronisation (garbage,
// bad lengths, bad CRCs, cut frames, ACK/NAK), encoders against decoders, the B0 decoder.
#include <gtest/gtest.h>

#include <cstdint>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "lasercam/laser_scan_t.hpp"
#include "lasercam/sick.hpp"

namespace sick = lasercam::sick;
using Bytes = std::vector<std::uint8_t>;

namespace {

Bytes bytes(const sick::Telegram& t) { return Bytes(t.bytes().begin(), t.bytes().end()); }

struct Collected {
  std::vector<Bytes> frames;  // raw
  std::vector<std::uint64_t> end_offsets;
  int acks = 0, naks = 0, crc_errors = 0, resyncs = 0;
  std::size_t skipped = 0;
  std::string order;  // F A N C R per event
};

Collected run(sick::Framer& fr, const Bytes& in, std::size_t chunk = 0) {
  Collected c;
  auto on = [&](const sick::Event& e) {
    switch (e.kind) {
      case sick::Event::kFrame:
        c.frames.emplace_back(e.frame.raw.begin(), e.frame.raw.end());
        c.end_offsets.push_back(e.frame.end_offset);
        c.order += 'F';
        break;
      case sick::Event::kAck:
        ++c.acks;
        c.order += 'A';
        break;
      case sick::Event::kNak:
        ++c.naks;
        c.order += 'N';
        break;
      case sick::Event::kCrcError:
        ++c.crc_errors;
        c.order += 'C';
        break;
      case sick::Event::kResync:
        ++c.resyncs;
        c.skipped += e.skipped;
        c.order += 'R';
        break;
    }
  };
  if (chunk == 0) chunk = in.size();
  for (std::size_t i = 0; i < in.size(); i += chunk) {
    const std::size_t n = std::min(chunk, in.size() - i);
    fr.feed(std::span<const std::uint8_t>(in.data() + i, n), on);
  }
  return c;
}

Collected run(const Bytes& in, sick::Framer::Accept a = sick::Framer::Accept::kAny,
              std::size_t chunk = 0) {
  sick::Framer fr(a);
  return run(fr, in, chunk);
}

Bytes cat(std::initializer_list<Bytes> parts) {
  Bytes out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

// The reference's vectors (each a whole frame).
const std::vector<Bytes> kVectors = {
    {0x02, 0x00, 0x01, 0x00, 0x31, 0x15, 0x12},
    {0x02, 0x00, 0x02, 0x00, 0x20, 0x24, 0x34, 0x08},
    {0x02, 0x00, 0x02, 0x00, 0x20, 0x25, 0x35, 0x08},
    {0x02, 0x00, 0x02, 0x00, 0x20, 0x40, 0x50, 0x08},
    {0x02, 0x00, 0x02, 0x00, 0x30, 0x01, 0x31, 0x18},
    {0x02, 0x00, 0x01, 0x00, 0x74, 0x50, 0x12},
    {0x02, 0x00, 0x05, 0x00, 0x3B, 0xB4, 0x00, 0x32, 0x00, 0x3B, 0x1F},
    {0x02, 0x00, 0x0A, 0x00, 0x20, 0x00, 0x53, 0x49, 0x43, 0x4B, 0x5F, 0x4C, 0x4D, 0x53, 0xBE,
     0xC5},
    {0x02, 0x80, 0x03, 0x00, 0xA0, 0x00, 0x10, 0x16, 0x0A},
    {0x02, 0x81, 0x03, 0x00, 0xA0, 0x00, 0x10, 0x36, 0x1A},
};

}  // namespace

TEST(SickCrc, ReferenceVectors) {
  for (const auto& v : kVectors) {
    const std::uint16_t crc = sick::crc16({v.data(), v.size() - 2});
    EXPECT_EQ(crc & 0xff, v[v.size() - 2]);
    EXPECT_EQ(crc >> 8, v[v.size() - 1]);
  }
}

TEST(SickEncode, RequestsMatchReferenceVectors) {
  EXPECT_EQ(bytes(sick::request_status()), kVectors[0]);
  EXPECT_EQ(bytes(sick::request_stream_continuous()), kVectors[1]);
  EXPECT_EQ(bytes(sick::request_stop_stream()), kVectors[2]);
  EXPECT_EQ(bytes(sick::request_baud(38400)), kVectors[3]);
  EXPECT_EQ(bytes(sick::request_values()), kVectors[4]);
  EXPECT_EQ(bytes(sick::request_read_config()), kVectors[5]);
  EXPECT_EQ(bytes(sick::request_variant(180, 50)), kVectors[6]);
  EXPECT_EQ(bytes(sick::request_installation_mode()), kVectors[7]);
  EXPECT_EQ(bytes(sick::mode_reply(0x00, 0x10)), kVectors[8]);
  EXPECT_EQ(bytes(sick::reply(0xA0, std::vector<std::uint8_t>{0x00}, 0x10, 0x81)), kVectors[9]);
}

TEST(SickEncode, BaudCodes) {
  const std::pair<int, std::uint8_t> table[] = {
      {9600, 0x42}, {19200, 0x41}, {38400, 0x40}, {500000, 0x48}};
  for (const auto& [rate, code] : table) {
    ASSERT_EQ(sick::baud_code(rate), code);
    EXPECT_EQ(sick::baud_from_code(code), rate);
    const auto t = sick::request_baud(rate);
    ASSERT_EQ(t.size, 8u);
    EXPECT_EQ(t.buf[4], 0x20);
    EXPECT_EQ(t.buf[5], code);
    EXPECT_EQ(sick::baud_from_status_field(code), rate);
  }
  EXPECT_FALSE(sick::baud_code(115200));
  EXPECT_TRUE(sick::request_baud(115200).empty());
  EXPECT_FALSE(sick::baud_from_code(0x24));
}

TEST(SickFramer, EveryVectorWholeAndByteByByte) {
  for (std::size_t chunk : {0, 1, 2, 3, 5}) {
    Bytes all;
    for (const auto& v : kVectors) all.insert(all.end(), v.begin(), v.end());
    const auto c = run(all, sick::Framer::Accept::kAny, chunk);
    ASSERT_EQ(c.frames.size(), kVectors.size()) << "chunk " << chunk;
    for (std::size_t i = 0; i < kVectors.size(); ++i) EXPECT_EQ(c.frames[i], kVectors[i]);
    EXPECT_EQ(c.crc_errors, 0);
    EXPECT_EQ(c.resyncs, 0);
    EXPECT_EQ(c.end_offsets.back(), all.size());
  }
}

TEST(SickFramer, AddressFilter) {
  Bytes all;
  for (const auto& v : kVectors) all.insert(all.end(), v.begin(), v.end());
  EXPECT_EQ(run(all, sick::Framer::Accept::kScanner).frames.size(), 2u);
  EXPECT_EQ(run(all, sick::Framer::Accept::kHost).frames.size(), 8u);
}

TEST(SickFramer, AckNakReportedInOrder) {
  const Bytes reply = kVectors[8];
  const auto c = run(cat({{0x06}, reply, {0x15}, {0x06}, reply}), sick::Framer::Accept::kScanner);
  EXPECT_EQ(c.order, "AFNAF");
  EXPECT_EQ(c.acks, 2);
  EXPECT_EQ(c.naks, 1);
}

TEST(SickFramer, GarbageBeforeBetweenAndAfter) {
  const Bytes reply = kVectors[8];
  const Bytes garbage = {0x00, 0xFF, 0x02, 0x13, 0x02, 0x80, 0xFF, 0xFF, 0x55};
  for (std::size_t chunk : {0, 1, 4}) {
    sick::Framer fr(sick::Framer::Accept::kScanner);
    const auto c = run(fr, cat({garbage, reply, garbage, reply, garbage}), chunk);
    ASSERT_EQ(c.frames.size(), 2u) << chunk;
    EXPECT_EQ(c.frames[0], reply);
    EXPECT_EQ(c.frames[1], reply);
    EXPECT_GE(c.resyncs, 2);
    // "02 80 FF FF" announces a 65535-byte frame: rejected at once as a bad length.
    EXPECT_EQ(fr.buffered(), 0u);
  }
}

TEST(SickFramer, FalseStartHidingARealFrame) {
  // A plausible header (02 80 10 00: 16 bytes) whose CRC fails; the real frame inside it
  // must still be found once the false start is given up.
  const Bytes reply = kVectors[8];
  const Bytes input = cat({{0x02, 0x80, 0x10, 0x00, 0x11}, reply, {0x06}, reply, {0x33, 0x44}});
  const auto c = run(input, sick::Framer::Accept::kScanner, 1);
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.crc_errors, 1);  // the false start, at a clean boundary
}

TEST(SickFramer, BadCrcDroppedAndCounted) {
  Bytes bad = kVectors[8];
  bad[5] ^= 0x01;
  Bytes bad_crc = kVectors[8];
  bad_crc.back() ^= 0x80;
  const Bytes good = kVectors[8];
  const auto c = run(cat({bad, good, bad_crc, good}), sick::Framer::Accept::kScanner);
  ASSERT_EQ(c.frames.size(), 2u);
  EXPECT_EQ(c.crc_errors, 2);
}

TEST(SickFramer, BadLengths) {
  const Bytes good = kVectors[8];
  // LEN 0, LEN 1 (a reply needs CMD + STATUS), LEN beyond the maximum.
  const Bytes input = cat({{0x02, 0x80, 0x00, 0x00}, good, {0x02, 0x80, 0x01, 0x00, 0xA0}, good,
                           {0x02, 0x80, 0x2D, 0x03}, good});
  const auto c = run(input, sick::Framer::Accept::kScanner);
  EXPECT_EQ(c.frames.size(), 3u);
  EXPECT_EQ(c.crc_errors, 0);
  EXPECT_GE(c.resyncs, 3);
}

TEST(SickFramer, CutFrameThenWholeOne) {
  // A scan cut after 100 bytes (bytes lost on the line), then a whole scan.
  std::vector<std::uint16_t> values(361, 1000);
  const Bytes scan = bytes(sick::scan_reply(values, true, 0x10));
  ASSERT_EQ(scan.size(), 732u);
  const Bytes input = cat({Bytes(scan.begin(), scan.begin() + 100), scan, scan});
  for (std::size_t chunk : {0, 1, 7, 64, 733}) {
    const auto c = run(input, sick::Framer::Accept::kScanner, chunk);
    ASSERT_EQ(c.frames.size(), 2u) << chunk;
    EXPECT_EQ(c.frames[0], scan);
    EXPECT_EQ(c.crc_errors, 1);
  }
}

TEST(SickFramer, PendingFrameGivenUpOnIdle) {
  const Bytes good = kVectors[8];
  sick::Framer fr(sick::Framer::Accept::kScanner);
  // A header announcing 700 bytes, followed by a real reply, then silence.
  auto c = run(fr, cat({{0x02, 0x80, 0xBC, 0x02}, good}));
  EXPECT_EQ(c.frames.size(), 0u);
  EXPECT_GT(fr.buffered(), 0u);
  int frames = 0;
  fr.idle([&](const sick::Event& e) { frames += e.kind == sick::Event::kFrame; });
  EXPECT_EQ(frames, 1);
  EXPECT_EQ(fr.buffered(), 0u);
}

TEST(SickFramer, EndOffsetsMapFramesToTheirLastByte) {
  const Bytes good = kVectors[8];
  const Bytes input = cat({{0x55, 0x06}, good, {0x01, 0x02}, good});
  const auto c = run(input, sick::Framer::Accept::kScanner, 3);
  ASSERT_EQ(c.end_offsets.size(), 2u);
  EXPECT_EQ(c.end_offsets[0], 2 + good.size());
  EXPECT_EQ(c.end_offsets[1], input.size());
}

TEST(SickFramer, RandomCorruptionNeverYieldsABadFrame) {
  // Scans with random byte flips and drops: every delivered frame must be one of the sent
  // ones (CRC-checked), and most untouched frames must survive.
  std::mt19937 rng(1234);
  std::vector<Bytes> sent;
  Bytes stream;
  for (int k = 0; k < 200; ++k) {
    std::vector<std::uint16_t> values(181);
    for (auto& v : values) v = static_cast<std::uint16_t>(rng() % 8000);
    Bytes s = bytes(sick::scan_reply(values, k % 2 == 0, 0x10));
    sent.push_back(s);
    if (k % 5 == 1) s[rng() % s.size()] ^= static_cast<std::uint8_t>(1 + rng() % 255);
    if (k % 7 == 3) s.erase(s.begin() + static_cast<long>(rng() % s.size()));
    if (k % 11 == 5) {
      for (int g = 0; g < 20; ++g) stream.push_back(static_cast<std::uint8_t>(rng()));
    }
    stream.insert(stream.end(), s.begin(), s.end());
  }
  const auto c = run(stream, sick::Framer::Accept::kScanner, 97);
  std::size_t matched = 0;
  for (const auto& f : c.frames) {
    bool found = false;
    for (const auto& s : sent) found = found || f == s;
    EXPECT_TRUE(found);
    matched += found;
  }
  EXPECT_GE(c.frames.size(), 200u - 40u - 29u - 19u);
  EXPECT_GT(c.crc_errors, 0);
}

TEST(SickFramer, GoldenStream) {
  // tests/data/sick_stream_golden.bin: a recorded host-side byte stream (ACKs, replies,
  // scans, injected garbage and a corrupted scan); its decode is checked below.
  std::ifstream in(std::string(LASERCAM_SOURCE_DIR) + "/tests/data/sick_stream_golden.bin",
                   std::ios::binary);
  ASSERT_TRUE(in) << "golden stream missing";
  const Bytes data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto c = run(data, sick::Framer::Accept::kScanner, 13);
  // See tests/data/README.md for its content.
  EXPECT_EQ(c.frames.size(), 7u);
  EXPECT_EQ(c.acks, 4);
  EXPECT_EQ(c.crc_errors, 1);
  EXPECT_GE(c.resyncs, 1);
}

// ---------------------------------------------------------------------------------------
// Replies and requests

namespace {
sick::Frame frame_of(const sick::Telegram& t, sick::Framer::Accept a = sick::Framer::Accept::kAny) {
  static Bytes keep;
  keep = bytes(t);
  static Bytes raw;
  sick::Frame out;
  sick::Framer fr(a);
  int n = 0;
  fr.feed(keep, [&](const sick::Event& e) {
    if (e.kind == sick::Event::kFrame) {
      raw.assign(e.frame.raw.begin(), e.frame.raw.end());
      out = e.frame;
      ++n;
    }
  });
  EXPECT_EQ(n, 1);
  // Rebase the spans onto our copy (the framer's buffer is gone).
  out.raw = raw;
  out.body = std::span<const std::uint8_t>(raw.data() + 5, raw.size() - 7);
  return out;
}
}  // namespace

TEST(SickReplies, ModeVariantConfigRoundTrip) {
  auto m = sick::decode_mode_reply(frame_of(sick::mode_reply(0x01, 0x10)));
  ASSERT_TRUE(m);
  EXPECT_EQ(m->result, 0x01);
  EXPECT_FALSE(m->ok());
  EXPECT_EQ(m->status, 0x10);

  auto v = sick::decode_variant_reply(frame_of(sick::variant_reply(true, 100, 25, 0x10)));
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->accepted);
  EXPECT_EQ(v->angle_deg, 100);
  EXPECT_EQ(v->resolution_cdeg, 25);

  sick::Config cfg = sick::Config::factory_default();
  cfg.set_measuring_mode(0x03);
  cfg.set_units_mm(true);
  auto c = sick::decode_config_reply(frame_of(sick::config_reply(cfg, 0x10)));
  ASSERT_TRUE(c);
  EXPECT_EQ(*c, cfg);
  EXPECT_EQ(c->measuring_mode(), 0x03);
  EXPECT_TRUE(c->units_mm());

  auto w = sick::decode_write_config_reply(frame_of(sick::write_config_reply(true, cfg, 0x10)));
  ASSERT_TRUE(w);
  EXPECT_TRUE(w->accepted);
  EXPECT_EQ(w->config, cfg);
  // Wrong reply type: nullopt.
  EXPECT_FALSE(sick::decode_variant_reply(frame_of(sick::mode_reply(0, 0))));
}

TEST(SickReplies, StatusTypeErrorsReset) {
  sick::StatusReply s;
  const char ver[] = "V02.10 ";
  for (int i = 0; i < 7; ++i) s.software_version[i] = ver[i];
  s.operating_mode = 0x24;
  s.error_flag = 0;
  s.measuring_mode = 0x03;
  s.angle_deg = 180;
  s.resolution_cdeg = 50;
  s.baud_field = 0x48;
  s.units_mm = true;
  s.status = 0x10;
  const auto t = sick::status_reply(s);
  EXPECT_EQ(t.size, 6 + 1 + sick::StatusReply::kDataSize + 1);
  auto d = sick::decode_status_reply(frame_of(t));
  ASSERT_TRUE(d);
  EXPECT_EQ(d->operating_mode, 0x24);
  EXPECT_EQ(d->measuring_mode, 0x03);
  EXPECT_EQ(d->angle_deg, 180);
  EXPECT_EQ(d->resolution_cdeg, 50);
  EXPECT_EQ(sick::baud_from_status_field(d->baud_field), 500000);
  EXPECT_TRUE(d->units_mm);
  EXPECT_EQ(std::string(d->software_version.data()), "V02.10 ");

  auto ty = sick::decode_type_reply(frame_of(sick::type_reply("LMS200;30106;V02.10", 0x10)));
  ASSERT_TRUE(ty);
  EXPECT_EQ(ty->view(), "LMS200;30106;V02.10");

  const sick::ErrorsReply::Entry errs[] = {{0x01, 0x02}, {0x03, 0x04}};
  auto e = sick::decode_errors_reply(frame_of(sick::errors_reply(errs, 0x10)));
  ASSERT_TRUE(e);
  ASSERT_EQ(e->count, 2u);
  EXPECT_EQ(e->entries[1].code, 0x04);

  EXPECT_TRUE(sick::is_reset_reply(frame_of(sick::reset_reply(0x10))));
  EXPECT_TRUE(sick::is_power_on(frame_of(sick::power_on_telegram("LMS200", 0x10))));
  EXPECT_TRUE(sick::is_incorrect_command(frame_of(sick::incorrect_command_reply(0x10))));
}

TEST(SickRequests, DecodeEveryHostCommand) {
  using R = sick::Request;
  auto req = [](const sick::Telegram& t) { return sick::decode_request(frame_of(t)); };
  auto r = req(sick::request_installation_mode("SICK_LMS"));
  EXPECT_EQ(r.kind, R::kOperatingMode);
  EXPECT_EQ(r.mode_byte, 0x00);
  EXPECT_EQ(r.password_view(), "SICK_LMS");
  for (std::uint8_t m : {0x24, 0x25, 0x40, 0x41, 0x42, 0x48}) {
    r = req(sick::request_operating_mode(m));
    EXPECT_EQ(r.kind, R::kOperatingMode);
    EXPECT_EQ(r.mode_byte, m);
  }
  r = req(sick::request_variant(100, 25));
  EXPECT_EQ(r.kind, R::kVariant);
  EXPECT_EQ(r.angle_deg, 100);
  EXPECT_EQ(r.resolution_cdeg, 25);
  EXPECT_EQ(req(sick::request_read_config()).kind, R::kReadConfig);
  sick::Config cfg = sick::Config::factory_default();
  cfg.set_measuring_mode(5);
  r = req(sick::request_write_config(cfg));
  EXPECT_EQ(r.kind, R::kWriteConfig);
  EXPECT_EQ(r.config, cfg);
  EXPECT_EQ(req(sick::request_status()).kind, R::kStatus);
  EXPECT_EQ(req(sick::request_type()).kind, R::kType);
  EXPECT_EQ(req(sick::request_errors()).kind, R::kErrors);
  EXPECT_EQ(req(sick::request_reset()).kind, R::kReset);
  r = req(sick::request_values());
  EXPECT_EQ(r.kind, R::kRequestValues);
  EXPECT_EQ(r.mode_byte, 0x01);
  // Malformed and unknown.
  Bytes d{0x24, 0x00};
  sick::Telegram t;
  t.size = sick::encode_frame(0x00, 0x20, d, std::nullopt, t.buf);
  EXPECT_EQ(req(t).kind, R::kMalformed);
  t.size = sick::encode_frame(0x00, 0x66, {}, std::nullopt, t.buf);
  EXPECT_EQ(req(t).kind, R::kUnknown);
  t.size = sick::encode_frame(0x00, 0x31, d, std::nullopt, t.buf);
  EXPECT_EQ(req(t).kind, R::kMalformed);
}

// ---------------------------------------------------------------------------------------
// B0 scans

TEST(SickScan, CodesMatchLcmType) {
  using L = lasercam::laser_scan_t;
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kValid), int(L::CODE_VALID));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kInvalid), int(L::CODE_INVALID));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kDazzle), int(L::CODE_DAZZLE));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kOverflow), int(L::CODE_OVERFLOW));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kSnrTooLow), int(L::CODE_SNR_TOO_LOW));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kChannelError), int(L::CODE_CHANNEL_ERROR));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kAboveMaximum), int(L::CODE_ABOVE_MAXIMUM));
  EXPECT_EQ(static_cast<int>(sick::BeamCode::kNoReturn), int(L::CODE_NO_RETURN));
}

TEST(SickScan, FrameSizeOf361Values) {
  std::vector<std::uint16_t> values(361, 0);
  const auto t = sick::scan_reply(values, true, 0x10);
  ASSERT_EQ(t.size, 732u);
  EXPECT_EQ(t.buf[2], 0xD6);
  EXPECT_EQ(t.buf[3], 0x02);
}

TEST(SickScan, Mode03MillimetresWithReflectivity) {
  std::vector<std::uint16_t> values;
  for (int j = 0; j < 361; ++j) {
    values.push_back(sick::scan_value(static_cast<std::uint16_t>(500 + 40 * j),
                                      static_cast<std::uint8_t>(j % 4), 0x03));
  }
  sick::Scan s;
  const auto f = frame_of(sick::scan_reply(values, true, 0x10));
  ASSERT_FALSE(sick::decode_scan(f, 0x03, s));
  ASSERT_EQ(s.count, 361);
  EXPECT_TRUE(s.units_mm);
  EXPECT_FALSE(s.partial);
  EXPECT_FALSE(s.has_realtime_index);
  for (int j = 0; j < 361; ++j) {
    const double r = (500 + 40 * j) / 1000.0;
    if (r <= 16.0) {
      ASSERT_EQ(s.code[j], sick::BeamCode::kValid) << j;
      EXPECT_NEAR(s.range_m[j], r, 1e-5);
    } else {
      EXPECT_EQ(s.code[j], sick::BeamCode::kNoReturn) << j;
      EXPECT_EQ(s.range_m[j], 0.0f);
    }
    EXPECT_EQ(s.flags[j], j % 4);
  }
}

TEST(SickScan, RangeBitsAndUnitsPerMode) {
  for (std::uint8_t mode = 0; mode <= 6; ++mode) {
    const int bits = sick::range_bits(mode);
    EXPECT_EQ(bits, mode <= 2 ? 13 : (mode <= 4 ? 14 : 15));
    const int high_bits = 16 - bits;
    for (bool mm : {false, true}) {
      std::vector<std::uint16_t> values;
      for (int j = 0; j < 181; ++j) {
        const auto high = static_cast<std::uint8_t>(j % (1 << high_bits));
        values.push_back(sick::scan_value(static_cast<std::uint16_t>(100 + j), high, mode));
      }
      sick::Scan s;
      ASSERT_FALSE(sick::decode_scan(frame_of(sick::scan_reply(values, mm, 0x10)), mode, s));
      EXPECT_EQ(s.units_mm, mm);
      for (int j = 0; j < 181; ++j) {
        ASSERT_EQ(s.code[j], sick::BeamCode::kValid);
        EXPECT_NEAR(s.range_m[j], (100 + j) * (mm ? 0.001 : 0.01), 1e-4);
        EXPECT_EQ(s.flags[j], j % (1 << high_bits)) << int(mode);
      }
    }
  }
  EXPECT_EQ(sick::max_range_m(0x00, true), 8.0);
  EXPECT_EQ(sick::max_range_m(0x00, false), 80.0);
  EXPECT_EQ(sick::max_range_m(0x03, true), 16.0);
  EXPECT_EQ(sick::max_range_m(0x06, true), 32.0);
}

TEST(SickScan, SpecialCodes13Bit) {
  const std::pair<std::uint16_t, sick::BeamCode> table[] = {
      {8191, sick::BeamCode::kInvalid},      {8190, sick::BeamCode::kDazzle},
      {8189, sick::BeamCode::kOverflow},     {8187, sick::BeamCode::kSnrTooLow},
      {8186, sick::BeamCode::kChannelError}, {8183, sick::BeamCode::kAboveMaximum},
      {0, sick::BeamCode::kNoReturn},        {8100, sick::BeamCode::kNoReturn},  // > 8 m in mm
      {8000, sick::BeamCode::kValid}};
  std::vector<std::uint16_t> values;
  for (const auto& [v, c] : table) values.push_back(sick::scan_value(v, 0x5, 0x00));
  sick::Scan s;
  ASSERT_FALSE(sick::decode_scan(frame_of(sick::scan_reply(values, true, 0x10)), 0x00, s));
  for (std::size_t j = 0; j < std::size(table); ++j) {
    EXPECT_EQ(s.code[j], table[j].second) << table[j].first;
    EXPECT_EQ(s.flags[j], 0x5);
    if (table[j].second != sick::BeamCode::kValid) {
      EXPECT_EQ(s.range_m[j], 0.0f);
    }
    if (table[j].second != sick::BeamCode::kValid && table[j].first != 8100) {
      EXPECT_EQ(sick::special_range(table[j].second, 0x00), table[j].first);
    }
  }
  // In cm, 8100 is 81 m: beyond 80 m.
  EXPECT_EQ(sick::classify_range(8100, 0x00, false), sick::BeamCode::kNoReturn);
  EXPECT_EQ(sick::classify_range(7999, 0x00, false), sick::BeamCode::kValid);
}

TEST(SickScan, SpecialCodesWiderModes) {
  for (std::uint8_t mode : {0x03, 0x05}) {
    for (auto code : {sick::BeamCode::kInvalid, sick::BeamCode::kDazzle, sick::BeamCode::kOverflow,
                      sick::BeamCode::kSnrTooLow, sick::BeamCode::kChannelError,
                      sick::BeamCode::kAboveMaximum}) {
      EXPECT_EQ(sick::classify_range(sick::special_range(code, mode), mode, true), code);
    }
  }
  EXPECT_EQ(sick::special_range(sick::BeamCode::kInvalid, 0x03), 16383);
}

TEST(SickScan, PartialScanBitsAndRealTimeIndex) {
  std::vector<std::uint16_t> values(91, 1234);
  sick::Scan s;
  const auto f = frame_of(sick::scan_reply(values, false, 0x10, true, 3, 0xBEEF));
  ASSERT_FALSE(sick::decode_scan(f, 0x00, s));
  EXPECT_EQ(s.count, 91);
  EXPECT_TRUE(s.partial);
  EXPECT_EQ(s.partial_index, 3);
  EXPECT_FALSE(s.units_mm);
  EXPECT_TRUE(s.has_realtime_index);
  EXPECT_EQ(s.realtime_index, 0xBEEF);
  EXPECT_NEAR(s.range_m[0], 12.34, 1e-4);
  EXPECT_EQ(sick::scan_count_word(361, true), 0x4169);
}

TEST(SickScan, MalformedScans) {
  sick::Scan s;
  // Count word says 10 values, data holds 9.
  std::vector<std::uint8_t> d = {10, 0x40};
  for (int i = 0; i < 18; ++i) d.push_back(1);
  sick::Telegram t = sick::reply(0xB0, d, 0x10);
  EXPECT_EQ(sick::decode_scan(frame_of(t), 0x03, s), sick::ScanError::kBadCount);
  // Units bits 10.
  d = {1, 0x80, 5, 0};
  t = sick::reply(0xB0, d, 0x10);
  EXPECT_EQ(sick::decode_scan(frame_of(t), 0x03, s), sick::ScanError::kBadUnits);
  d = {1};
  t = sick::reply(0xB0, d, 0x10);
  EXPECT_EQ(sick::decode_scan(frame_of(t), 0x03, s), sick::ScanError::kTooShort);
  EXPECT_EQ(sick::decode_scan(frame_of(sick::mode_reply(0, 0)), 0x03, s),
            sick::ScanError::kNotAScan);
  std::vector<std::uint16_t> values(10, 5);
  EXPECT_EQ(sick::decode_scan(frame_of(sick::scan_reply(values, true, 0)), 0x07, s),
            sick::ScanError::kBadMode);
  // Too many values for the telegram size bound.
  std::vector<std::uint16_t> many(402, 5);
  EXPECT_TRUE(sick::scan_reply(many, true, 0).empty());
  EXPECT_FALSE(sick::to_string(sick::ScanError::kBadCount).empty());
}

TEST(SickFramer, MissingBytesOfThePendingFrame) {
  std::vector<std::uint16_t> values(361, 1000);
  const Bytes scan = bytes(sick::scan_reply(values, true, 0x10));
  sick::Framer fr(sick::Framer::Accept::kScanner);
  EXPECT_EQ(fr.missing(), 0u);
  run(fr, Bytes(scan.begin(), scan.begin() + 3));
  EXPECT_EQ(fr.missing(), 0u);  // header not complete
  run(fr, Bytes(scan.begin() + 3, scan.begin() + 100));
  EXPECT_EQ(fr.missing(), scan.size() - 100);
  const auto c = run(fr, Bytes(scan.begin() + 100, scan.end()));
  EXPECT_EQ(c.frames.size(), 1u);
  EXPECT_EQ(fr.missing(), 0u);
}

// The emulators without ptys: time is passed in, output read from the paced line.
#include <gtest/gtest.h>

#include <cstring>

#include "lasercam/powercube.hpp"
#include "lasercam/sick.hpp"
#include "lasercam/sim/powercube_emulator.hpp"
#include "lasercam/sim/sick_emulator.hpp"
#include "lasercam/sim/simulator.hpp"

using namespace lasercam::sim;
namespace sick = lasercam::sick;
namespace pc = lasercam::powercube;

namespace {
Scene wall_scene() {
  Scene s;
  s.poses.push_back({});
  Object o;
  s.objects.push_back(o);
  add_rect(s, 0, {4, 0, 0}, {-1, 0, 0}, {0, 1, 0}, 20, 20);
  return s;
}

struct SickBench {
  Scene scene = wall_scene();
  World world{scene};
  SickEmulator emu{world, [] {
                     SickOptions o;
                     o.boot_s = 0.5;
                     return o;
                   }()};
  sick::Framer framer{sick::Framer::Accept::kScanner};
  std::vector<std::vector<std::uint8_t>> frames;
  std::vector<int> frame_baud;
  int acks = 0, naks = 0;
  double t = 100.0;

  SickBench() { emu.power_up(t, false); }
  void run(double seconds) {
    const double end = t + seconds;
    for (; t < end; t += 0.0005) {
      emu.tick(t);
      for (auto& seg : emu.line().take_due(t)) {
        framer.feed(seg.bytes, [&](const sick::Event& e) {
          if (e.kind == sick::Event::kAck) ++acks;
          if (e.kind == sick::Event::kNak) ++naks;
          if (e.kind == sick::Event::kFrame) {
            frames.emplace_back(e.frame.raw.begin(), e.frame.raw.end());
            frame_baud.push_back(seg.baud);
          }
        });
      }
    }
  }
  void send(const sick::Telegram& tg, int host_baud = 0) { emu.receive(t, tg.bytes(), host_baud); }
  std::uint8_t last_cmd() const { return frames.empty() ? 0 : frames.back()[4]; }
};
}  // namespace

TEST(SickEmulator, AckThenReplyAndNakOnBadCrc) {
  SickBench b;
  b.send(sick::request_status());
  b.run(0.3);
  EXPECT_EQ(b.acks, 1);
  ASSERT_EQ(b.frames.size(), 1u);
  EXPECT_EQ(b.last_cmd(), 0xB1);
  auto bad = sick::request_status();
  bad.buf[bad.size - 1] ^= 0xFF;
  b.send(bad);
  b.run(0.2);
  EXPECT_EQ(b.naks, 1);
  EXPECT_EQ(b.frames.size(), 1u) << "no reply to a bad frame";
}

TEST(SickEmulator, WrongHostBaudIsNotHeard) {
  SickBench b;
  b.send(sick::request_status(), 38400);
  b.run(0.3);
  EXPECT_EQ(b.acks, 0);
  EXPECT_TRUE(b.frames.empty());
  EXPECT_GT(b.emu.counters().garbled_bytes, 0u);
}

TEST(SickEmulator, BaudSwitchAfterTheReply) {
  SickBench b;
  b.send(sick::request_baud(500000), 9600);
  b.run(0.5);
  ASSERT_EQ(b.frames.size(), 1u);
  EXPECT_EQ(b.frame_baud.back(), 9600) << "the reply goes at the old rate";
  EXPECT_EQ(b.emu.baud(), 500000);
  b.send(sick::request_status(), 500000);
  b.run(0.2);
  EXPECT_EQ(b.last_cmd(), 0xB1);
  EXPECT_EQ(b.frame_baud.back(), 500000);
}

TEST(SickEmulator, ConfigNeedsInstallationModeAndCountsEepromWrites) {
  SickBench b;
  auto cfg = sick::Config::factory_default();
  cfg.set_measuring_mode(0x03);
  cfg.set_units_mm(true);
  b.send(sick::request_write_config(cfg));
  b.run(0.3);
  auto f = sick::Framer(sick::Framer::Accept::kScanner);
  bool accepted = true;
  f.feed(b.frames.back(), [&](const sick::Event& e) {
    if (e.kind == sick::Event::kFrame) accepted = sick::decode_write_config_reply(e.frame)->accepted;
  });
  EXPECT_FALSE(accepted) << "not in installation mode";
  b.send(sick::request_installation_mode());
  b.run(0.5);
  b.send(sick::request_write_config(cfg));
  b.run(2.0);
  EXPECT_EQ(b.emu.counters().eeprom_writes, 1u);
  b.send(sick::request_write_config(cfg));  // unchanged: no EEPROM write
  b.run(0.5);
  EXPECT_EQ(b.emu.counters().eeprom_writes, 1u);
  EXPECT_EQ(b.emu.config().measuring_mode(), 0x03);
}

TEST(SickEmulator, ResetSendsThePowerOnTelegramAt9600) {
  SickBench b;
  b.send(sick::request_baud(38400), 9600);
  b.run(0.5);
  ASSERT_EQ(b.emu.baud(), 38400);
  b.send(sick::request_reset(), 38400);
  b.run(1.0);
  ASSERT_GE(b.frames.size(), 3u);
  EXPECT_EQ(b.frames[1][4], 0x91);
  EXPECT_EQ(b.frames[2][4], 0x90);
  EXPECT_EQ(b.frame_baud[2], 9600);
  EXPECT_EQ(b.emu.baud(), 9600);
}

TEST(SickEmulator, SingleScanAndVariants) {
  SickBench b;
  b.send(sick::request_variant(100, 25));
  b.run(0.4);
  b.send(sick::request_variant(180, 25));  // 0.25 degree needs the 100 degree field
  b.run(0.4);
  ASSERT_EQ(b.frames.size(), 2u);
  sick::Framer f(sick::Framer::Accept::kScanner);
  std::vector<bool> accepted;
  for (const auto& fr : b.frames) {
    f.feed(fr, [&](const sick::Event& e) {
      if (e.kind == sick::Event::kFrame) accepted.push_back(sick::decode_variant_reply(e.frame)->accepted);
    });
  }
  EXPECT_EQ(accepted, (std::vector<bool>{true, false}));
  b.send(sick::request_values(0x01));
  b.run(1.5);  // 401 values take 0.85 s at 9600 baud
  ASSERT_EQ(b.last_cmd(), 0xB0);
  sick::Scan scan;
  f.feed(b.frames.back(), [&](const sick::Event& e) {
    if (e.kind == sick::Event::kFrame) {
      EXPECT_FALSE(sick::decode_scan(e.frame, 0x00, scan));
    }
  });
  EXPECT_EQ(scan.count, 401);
  EXPECT_FALSE(scan.units_mm);  // factory default: cm
  // The centre beam (90 degrees in the 100 degree field is beam 200): the wall at 4 m.
  EXPECT_NEAR(scan.range_m[200], 4.0, 0.06);
  sick::Telegram junk = sick::reply(0x55, {}, 0, 0x00);  // unknown command from the host
  b.send(junk);
  b.run(0.2);
  EXPECT_EQ(b.last_cmd(), 0x92);
}

TEST(PowerCubeEmulator, AnswersOnlyItsIdsAndKeepsStateTrue) {
  Scene s = wall_scene();
  World w(s);
  PowerCubeEmulator emu(w, {});
  double t = 10;
  emu.power_up(t);
  pc::Decoder dec;
  std::vector<pc::Reply> replies;
  auto ask = [&](const pc::Message& m, double wait = 0.05) {
    const auto wire = pc::encode(m);
    emu.receive(t, wire.bytes(), 38400);
    const double end = t + wait;
    for (; t < end; t += 0.001) {
      emu.tick(t);
      for (auto& seg : emu.line().take_due(t)) {
        dec.feed(seg.bytes, [&](const pc::DecodeEvent& e) {
          if (e.kind == pc::DecodeEvent::kMessage) replies.push_back(*pc::decode_reply(e.message));
        });
      }
    }
  };
  ask(pc::get_extended(12, pc::par::kVersion));
  EXPECT_TRUE(replies.empty());
  EXPECT_EQ(emu.counters().ignored, 1u);
  ask(pc::home(11), 1.0);
  EXPECT_TRUE(emu.state(t) & pc::state::kHomeOk);
  EXPECT_NEAR(w.tilt().position(t), 0.0, 1e-12);
  ask(pc::set_motion_framp(11, 0.3f));
  EXPECT_TRUE(emu.state(t) & pc::state::kMotion);
  ask(pc::get_extended(11, 0x62));
  ASSERT_FALSE(replies.empty());
  EXPECT_TRUE(replies.back().short_state & pc::short_state::kMotion);
  ask(pc::halt(11));
  EXPECT_TRUE(emu.state(t) & pc::state::kHalted);
  ask(pc::set_motion_framp(11, 0.0f));
  EXPECT_TRUE(emu.state(t) & pc::state::kError) << "motion while halted";
  ask(pc::set_extended_f32(11, pc::par::kActualPosition, 0.1f));  // read-only
  EXPECT_TRUE(emu.state(t) & pc::state::kError);
  ask(pc::reset(11));
  EXPECT_FALSE(emu.state(t) & pc::state::kError);
  EXPECT_FALSE(emu.state(t) & pc::state::kHalted);
  emu.raise_error(t);
  EXPECT_TRUE(emu.state(t) & pc::state::kError);
}

TEST(Faults, Parse) {
  EXPECT_TRUE(parse_fault("corrupt:sick:0.001"));
  EXPECT_TRUE(parse_fault("drop:powercube:0.01"));
  EXPECT_TRUE(parse_fault("garbage:sick:2:64"));
  EXPECT_TRUE(parse_fault("vanish:powercube:5:3"));
  EXPECT_TRUE(parse_fault("powercube-error:12"));
  EXPECT_TRUE(parse_fault("camera-stall:4:2"));
  EXPECT_FALSE(parse_fault("corrupt:camera:0.1"));
  EXPECT_FALSE(parse_fault("corrupt:sick:2"));
  EXPECT_FALSE(parse_fault("vanish:sick:5"));
  EXPECT_FALSE(parse_fault("melt:sick:1"));
  auto f = parse_fault("vanish:sick:5:3");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind, Fault::Kind::Vanish);
  EXPECT_EQ(f->device, 0);
  EXPECT_DOUBLE_EQ(f->at_s, 5);
  EXPECT_DOUBLE_EQ(f->for_s, 3);
}

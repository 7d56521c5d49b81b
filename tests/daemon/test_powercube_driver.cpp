// The PowerCube driver against the in-process fake module (fakes.hpp): bring-up, moves, polls
// only when due, recovery from the error state and from a lost module.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "fakes.hpp"
#include "powercube_driver.hpp"

using namespace lasercamd;
namespace pc = lasercam::powercube;

namespace {
struct TiltRecorder final : TiltListener {
  std::vector<TiltReading> readings;
  int faults = 0;
  void on_tilt(const TiltReading& r) override { readings.push_back(r); }
  void on_tilt_fault() override { ++faults; }
};

// 5 ms ticks; the fake answers 1 ms after each request.
std::int64_t run_cube(PowerCubeDriver& drv, fakes::FakeCube& dev, std::int64_t t, int steps) {
  for (int i = 0; i < steps; ++i) {
    t += 5'000;
    drv.tick(t);
    const auto b = dev.take();
    if (!b.empty()) drv.on_bytes(b, t + 1'000);
  }
  return t;
}

// A driver brought up against the fake module (replies 1 ms after each request), its
// bring-up's readings cleared.
struct ReadyCube {
  fakes::FakeCube dev;
  TiltRecorder rec;
  PowerCubeDriver drv{PowerCubeDriverConfig{}, dev, rec};
  std::int64_t t = 0;
  ReadyCube() {
    drv.start(0);
    t = run_cube(drv, dev, 0, 40);
    rec.readings.clear();
  }
};
}  // namespace

TEST(PowerCubeDriver, BringUpMovePollAndRecover) {
  fakes::FakeCube dev;
  TiltRecorder rec;
  PowerCubeDriverConfig cfg;
  PowerCubeDriver drv(cfg, dev, rec);
  drv.start(0);
  std::int64_t t = run_cube(drv, dev, 0, 40);
  ASSERT_TRUE(drv.ready());
  EXPECT_EQ(dev.homes, 1);
  EXPECT_EQ(dev.resets, 0);

  // Polled at 50 Hz, stamped at the midpoint of request and reply.
  rec.readings.clear();
  t = run_cube(drv, dev, t, 200);  // 1 s
  EXPECT_NEAR(static_cast<double>(rec.readings.size()), 50.0, 2.0);
  EXPECT_EQ(rec.readings.back().round_trip_us, 1'000 + 0);
  for (const auto& r : rec.readings) EXPECT_TRUE(r.state & pc::state::kHomeOk);

  drv.move_to(0.25f);
  t = run_cube(drv, dev, t, 4);
  EXPECT_EQ(dev.moves, 1);
  EXPECT_FLOAT_EQ(dev.target, 0.25f);
  t = run_cube(drv, dev, t, 10);
  EXPECT_TRUE(rec.readings.back().state & pc::state::kMotion);
  dev.arrive();
  t = run_cube(drv, dev, t, 10);
  EXPECT_FLOAT_EQ(rec.readings.back().position_rad, 0.25f);
  EXPECT_FALSE(rec.readings.back().state & pc::state::kMotion);

  // The module enters its error state: halt, reset, re-home, resume; counted.
  dev.state |= pc::state::kError;
  t = run_cube(drv, dev, t, 60);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(drv.counters().errors, 1u);
  EXPECT_EQ(drv.counters().recoveries, 1u);
  EXPECT_EQ(dev.halts, 1);
  EXPECT_EQ(dev.resets, 1);
  EXPECT_EQ(dev.homes, 2);
  EXPECT_EQ(rec.faults, 1);

  // The module stops answering (unplugged): timeouts, then found again.
  dev.silent = true;
  t = run_cube(drv, dev, t, 200);
  EXPECT_FALSE(drv.ready());
  EXPECT_GE(drv.counters().timeouts, 5u);
  dev.silent = false;
  t = run_cube(drv, dev, t, 100);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(rec.faults, 2);
}

// The daemon sleeps until next_due_us() and leaves the port unread while a poll's reply is
// still short of its smallest size: driven only at those times, the driver still polls at
// 50 Hz, moves at once, and times every reading exactly.
TEST(PowerCubeDriver, DrivenOnlyWhenDueAndWhenTheReplyCanBeWhole) {
  ReadyCube cube;
  auto& [dev, rec, drv, t] = cube;
  ASSERT_TRUE(drv.ready());
  constexpr std::int64_t kByteUs = 260;  // 38400 baud
  int wakes = 0;
  bool moved = false;
  std::size_t checked = 0;
  const std::int64_t end = t + 1'000'000;
  while (t < end) {
    const std::int64_t due = drv.next_due_us();
    ASSERT_LT(due, std::numeric_limits<std::int64_t>::max());
    t = std::max(t, due);
    ++wakes;
    drv.tick(t);
    const auto reply = dev.take();
    if (reply.empty()) continue;
    // The reply comes a byte at a time from 1 ms after the request; the loop is woken by its
    // first byte, then holds the port as lasercamd does (until 0.5 ms before the smallest
    // reply can be whole, when that saves anything) or wakes on the next byte.
    const std::int64_t a0 = t + 1'000;
    std::int64_t now = a0;
    std::size_t k = 0;
    while (k < reply.size()) {
      const auto upto = std::min(reply.size(), static_cast<std::size_t>((now - a0) / kByteUs) + 1);
      ++wakes;
      drv.on_bytes(std::span(reply).subspan(k, upto - k), now);
      k = upto;
      const auto rest_us = static_cast<std::int64_t>(drv.poll_reply_bytes_missing()) * kByteUs;
      now = rest_us > 1'000 ? now + rest_us - 500 : a0 + static_cast<std::int64_t>(k) * kByteUs;
    }
    // Stamped when its last byte came, as if every byte had been read on arrival.
    if (!rec.readings.empty() && rec.readings.size() != checked) {
      EXPECT_EQ(rec.readings.back().round_trip_us, 1'000 + static_cast<std::int64_t>(reply.size() - 1) * kByteUs);
      checked = rec.readings.size();
    }
    if (!moved && rec.readings.size() == 25) {
      drv.move_to(0.2f);
      EXPECT_EQ(drv.next_due_us(), 0) << "a move goes out at once";
      moved = true;
    }
  }
  EXPECT_NEAR(static_cast<double>(rec.readings.size()), 50.0, 1.0);
  EXPECT_EQ(dev.moves, 1);
  // Each poll: its own wake-up, and its reply (13 or 14 bytes with an escape) read in 5
  // pieces at most, not one per byte.
  EXPECT_LE(wakes, 6 * 52);
  EXPECT_GE(checked, 49u);
}

// A position poll may go out a quarter period either side of its slot: with a wake-up for
// something else every 26.7 ms (37.5 telegrams a second), the daemon sends the polls whose
// window holds one at that wake-up and wakes for the others at the window's end; the rate stays
// 50 Hz and consecutive polls 10 to 30 ms apart. 3 telegrams come in 4 slots; their phases
// against the 20 ms slots are 6.7 ms apart, so at least one and at most two of the 3 fall in
// the 10 ms of window that each 20 ms holds: 1 or 2 polls in 4 ride, whatever the phase, 3 in
// 8 on average over the phases.
TEST(PowerCubeDriver, APollRidesOnAnotherWakeUpInItsWindow) {
  constexpr std::int64_t kTelegramUs = 26'667;
  int riding_all = 0, phases = 0;
  for (std::int64_t phase = 0; phase < kTelegramUs; phase += 1'000) {
    SCOPED_TRACE("phase " + std::to_string(phase));
    ReadyCube cube;
    auto& [dev, rec, drv, t] = cube;
    ASSERT_TRUE(drv.ready());
    std::int64_t next_other = t + phase;
    std::int64_t reply_at = std::numeric_limits<std::int64_t>::max();
    std::vector<std::int64_t> sent;
    int riding = 0, own = 0;
    const std::int64_t end = t + 1'000'000;
    while (t < end) {
      const std::int64_t due = drv.next_due_us();
      ASSERT_LE(drv.next_welcome_us(), due);
      t = std::min({next_other, due, reply_at});
      const bool other = t == next_other || t == reply_at;  // a wake-up the poll did not ask for
      if (t == reply_at) {
        drv.on_bytes(dev.take(), t);
        reply_at = std::numeric_limits<std::int64_t>::max();
      }
      if (t == next_other) next_other += kTelegramUs;
      if (t < drv.next_welcome_us()) continue;
      const std::int64_t before = drv.request_sent_us();
      drv.tick(t);
      if (drv.request_sent_us() == before) continue;
      sent.push_back(t);
      (other ? riding : own)++;
      reply_at = t + 1'000;
    }
    EXPECT_NEAR(static_cast<double>(rec.readings.size()), 50.0, 1.0);
    for (std::size_t i = 1; i < sent.size(); ++i) {
      EXPECT_GE(sent[i] - sent[i - 1], 10'000) << "poll " << i;
      EXPECT_LE(sent[i] - sent[i - 1], 30'000) << "poll " << i;
    }
    EXPECT_GE(riding, 12) << "1 in 4 of the 50";
    EXPECT_LE(riding, 26) << "2 in 4 of the 50";
    EXPECT_EQ(riding + own, static_cast<int>(sent.size()));
    riding_all += riding;
    ++phases;
  }
  EXPECT_NEAR(static_cast<double>(riding_all) / phases, 50.0 * 3 / 8, 2.0);
}

TEST(PowerCubeDriver, StartsWithAnErrorStateResetsFirst) {
  fakes::FakeCube dev;
  dev.state = pc::state::kError;
  TiltRecorder rec;
  PowerCubeDriver drv(PowerCubeDriverConfig{}, dev, rec);
  drv.start(0);
  run_cube(drv, dev, 0, 60);
  EXPECT_TRUE(drv.ready());
  EXPECT_EQ(dev.resets, 1);
  EXPECT_EQ(dev.homes, 1);
}

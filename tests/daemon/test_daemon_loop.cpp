// lasercamd's poll loop over its device table (daemon.hpp, device.hpp), with fake devices: a
// pipe that becomes readable, a device that fails to open and is retried on a doubling
// back-off, one that is lost and reopened; and the loop's wake-ups, which must be only those
// something is due for (an idle loop sleeps). LCM on memq://, real time (CLOCK_MONOTONIC).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "daemon.hpp"
#include "device.hpp"
#include "lasercam/clock.hpp"
#include "publisher.hpp"
#include "serial_device.hpp"
#include "lasercam/unique_fd.hpp"

namespace lasercamd {
namespace {

// A device whose "port" is a pipe the test writes to. Opening fails `fails` times first.
// A byte 'X' read means the device hung up (it is then lost).
class FakeDevice final : public Device {
 public:
  FakeDevice(Backoff backoff, int fails) : Device("fake", backoff), fails_(fails) {}

  void on_readable(std::int64_t now_us) override {
    ++readable_calls;
    char buf[64];
    const ssize_t n = ::read(read_.get(), buf, sizeof buf);
    for (ssize_t i = 0; i < n; ++i) {
      bytes.push_back(buf[i]);
      if (buf[i] == 'X') {
        lost_us.push_back(now_us);
        lost("fake: hung up", now_us);
        return;
      }
    }
  }
  [[nodiscard]] std::string_view role() const override { return "fake"; }
  [[nodiscard]] DeviceState state() const override {
    return is_open() ? DeviceState{1, "open"} : DeviceState{0, "closed"};
  }
  void fill_status(lasercam::status_t& /*status*/) override {}
  // The test's end of the pipe (-1 while closed).
  [[nodiscard]] int write_fd() const { return write_.get(); }

  std::vector<std::int64_t> attempts_us;  // every open attempt
  std::vector<std::int64_t> lost_us;      // every hang-up
  std::vector<char> bytes;
  int readable_calls = 0;

 protected:
  lasercam::Result<void> open_device(std::int64_t now_us) override {
    attempts_us.push_back(now_us);
    if (static_cast<int>(attempts_us.size()) <= fails_) return lasercam::fail("fake: not there");
    int p[2];
    if (::pipe2(p, O_NONBLOCK | O_CLOEXEC) != 0) return lasercam::fail("fake: pipe failed");
    read_.reset(p[0]);
    write_.reset(p[1]);
    return {};
  }
  void close_device() override {
    read_.reset();
    write_.reset();
  }
  [[nodiscard]] std::string describe() const override { return "a pipe"; }
  [[nodiscard]] int fd_to_poll(std::int64_t /*now_us*/) const override { return read_.get(); }
  [[nodiscard]] std::int64_t due_us() const override { return kNever; }
  void tick(std::int64_t /*now_us*/) override {}

 private:
  int fails_;
  lasercam::UniqueFd read_, write_;
};

DaemonConfig quiet_config() {
  DaemonConfig c;
  c.status_period_s = 100.0;  // no status message inside a test's run
  return c;
}

RunOptions for_ms(int ms) {
  RunOptions o;
  o.handle_signals = false;
  o.run_until_us = lasercam::monotonic_us() + ms * 1000;
  return o;
}

void write_byte(int fd, char c) { ASSERT_EQ(::write(fd, &c, 1), 1); }

TEST(DaemonLoop, AReadableDeviceWakesItOncePerEventAndAnIdleLoopSleeps) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  const DaemonConfig cfg = quiet_config();
  Daemon daemon(cfg, *pub);
  auto& dev = static_cast<FakeDevice&>(daemon.add(std::make_unique<FakeDevice>(Backoff(10'000, 40'000), 0)));
  // Opens on the first turn; then five bytes 30 ms apart from another thread.
  std::thread writer([&] {
    for (int i = 0; i < 5; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(30));
      write_byte(dev.write_fd(), static_cast<char>('a' + i));
    }
  });
  daemon.run(for_ms(400));
  writer.join();
  EXPECT_EQ(dev.attempts_us.size(), 1u);
  EXPECT_EQ(std::string(dev.bytes.begin(), dev.bytes.end()), "abcde");
  EXPECT_EQ(dev.readable_calls, 5);
  // One wake-up per byte and the end of the run: nothing else is scheduled.
  EXPECT_LE(daemon.wakeups(), 6);
  EXPECT_EQ(daemon.summary(), "fake open");
}

TEST(DaemonLoop, IdleLoopHasNoWakeUps) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  const DaemonConfig cfg = quiet_config();
  Daemon daemon(cfg, *pub);
  daemon.add(std::make_unique<FakeDevice>(Backoff(10'000, 40'000), 0));
  daemon.run(for_ms(300));
  EXPECT_EQ(daemon.wakeups(), 1);  // the end of the run only
}

TEST(DaemonLoop, FailingDeviceIsRetriedOnADoublingBackoffAndReopenedWhenLost) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  const DaemonConfig cfg = quiet_config();
  Daemon daemon(cfg, *pub);
  auto& dev = static_cast<FakeDevice&>(daemon.add(std::make_unique<FakeDevice>(Backoff(10'000, 40'000), 4)));
  // Attempts at 0, 10, 30, 70, 110 ms (waits 10, 20, 40, 40: the maximum); the fifth opens.
  // At 200 ms the device hangs up; reopened after the shortest wait (10 ms).
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    write_byte(dev.write_fd(), 'X');
  });
  daemon.run(for_ms(350));
  writer.join();
  ASSERT_EQ(dev.attempts_us.size(), 6u);
  const std::int64_t expected_wait_us[] = {10'000, 20'000, 40'000, 40'000};
  for (std::size_t i = 0; i < 4; ++i) {
    const std::int64_t wait = dev.attempts_us[i + 1] - dev.attempts_us[i];
    EXPECT_GE(wait, expected_wait_us[i]) << "attempt " << i + 1;
    EXPECT_LT(wait, expected_wait_us[i] + 15'000) << "attempt " << i + 1;  // a loaded host
  }
  EXPECT_EQ(dev.reconnects(), 1);
  EXPECT_TRUE(dev.is_open());
  EXPECT_EQ(dev.bytes, std::vector<char>{'X'});
  ASSERT_EQ(dev.lost_us.size(), 1u);
  EXPECT_GE(dev.attempts_us[5] - dev.lost_us[0], 10'000);  // the shortest wait again
  EXPECT_LT(dev.attempts_us[5] - dev.lost_us[0], 25'000);
  // Wake-ups: the 5 retries, the hang-up, the reopen, the end of the run.
  EXPECT_LE(daemon.wakeups(), 8);
}

TEST(DaemonLoop, ConfiguredButAbsentDevicesCostOnlyTheirBackoff) {
  auto pub = Publisher::create("memq://");
  ASSERT_TRUE(pub);
  DaemonConfig cfg = quiet_config();
  cfg.sick_device = "/nonexistent/lasercam-test/sick";
  cfg.powercube_device = "/nonexistent/lasercam-test/powercube";
  cfg.camera.device = "";
  cfg.reopen_min_s = 0.05;
  cfg.reopen_max_s = 0.2;
  Daemon daemon(cfg, *pub);
  daemon.add_configured_devices();
  daemon.run(for_ms(1000));
  EXPECT_EQ(daemon.summary(), "sick absent, tilt absent, camera none");
  // Each port tried at 0, 50, 150, 350, 550, 750, 950 ms: 6 retries each after the first
  // turn. Both ports share their times (same back-off), so about 7 wake-ups, at most 13.
  EXPECT_GE(daemon.wakeups(), 6);
  EXPECT_LE(daemon.wakeups(), 14);
}

// A protocol whose frames are 40 bytes: after a frame's first bytes it says when the frame
// can be complete (as the drivers do from the bytes missing), exact or to be read whole.
class FortyByteFrames final : public SerialProtocol {
 public:
  explicit FortyByteFrames(bool exact) : exact_(exact) {}
  void start(std::int64_t /*now_us*/, int /*port_baud*/) override {}
  void stop() override {}
  void on_bytes(std::span<const std::uint8_t> bytes, std::int64_t now_us) override {
    reads_us.push_back(now_us);
    sizes.push_back(bytes.size());
    log += std::to_string(bytes.size()) + " bytes at " + std::to_string(now_us) + " us; ";
    got += bytes.size();
  }
  void tick(std::int64_t /*now_us*/) override {}
  [[nodiscard]] std::int64_t next_due_us() const override { return kNever; }
  [[nodiscard]] FrameDue next_frame(std::int64_t now_us, int port_baud) const override {
    const std::size_t missing = got % 40 == 0 ? 0 : 40 - got % 40;
    return {missing > 0 ? now_us + wire_us(missing, port_baud) : 0, exact_};
  }
  void shutdown() override {}
  [[nodiscard]] std::string_view role() const override { return "frames"; }
  [[nodiscard]] DeviceState state() const override { return {0, "ok"}; }
  [[nodiscard]] const std::string& last_error() const override { return error_; }
  void fill_status(lasercam::status_t& /*s*/, bool /*open*/, std::int64_t /*reconnects*/) const override {}

  std::vector<std::int64_t> reads_us;
  std::vector<std::size_t> sizes;
  std::string log;  // every read, for a failure's message
  std::size_t got = 0;

 private:
  bool exact_;
  std::string error_;
};

// A 40-byte frame at 9600 baud (41.7 ms on the wire) written to a pty in 8 pieces. Read whole,
// it costs two reads: its first piece, then the rest once it can be complete (pieces 1 ms
// apart: all there by then). Read exactly, pieces that come after the hold (8 ms apart, slower
// than the line) are seen as they come.
struct PtyFrame {
  explicit PtyFrame(bool exact) {
    int master = -1, slave = -1;
    char name[128];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) return;
    master_.reset(master);
    slave_.reset(slave);  // keeps the pty up between the daemon's reopens
    auto dev = std::make_unique<SerialDevice>("frames", name, 9600, Backoff(10'000, 10'000));
    auto proto = std::make_unique<FortyByteFrames>(exact);
    frames = proto.get();
    dev->set_protocol(std::move(proto));
    device = std::move(dev);
  }
  void write_frame(int ms_apart) {
    const std::uint8_t piece[5] = {1, 2, 3, 4, 5};
    for (int i = 0; i < 8; ++i) {
      if (i > 0) std::this_thread::sleep_for(std::chrono::milliseconds(ms_apart));
      ASSERT_EQ(::write(master_.get(), piece, sizeof piece), 5);
    }
  }
  lasercam::UniqueFd master_, slave_;
  std::unique_ptr<SerialDevice> device;
  FortyByteFrames* frames = nullptr;
};

TEST(DaemonLoop, AFrameReadWholeCostsTwoReadsNotOnePerPiece) {
  for (const bool exact : {false, true}) {
    SCOPED_TRACE(exact ? "exact" : "whole");
    PtyFrame pty(exact);
    ASSERT_TRUE(pty.device) << "openpty failed";
    auto pub = Publisher::create("memq://");
    ASSERT_TRUE(pub);
    const DaemonConfig cfg = quiet_config();
    Daemon daemon(cfg, *pub);
    daemon.add(std::move(pty.device));
    std::thread writer([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));  // the port is open by then
      pty.write_frame(exact ? 8 : 1);
    });
    daemon.run(for_ms(150));
    writer.join();
    EXPECT_EQ(pty.frames->got, 40u) << pty.frames->log;
    if (!exact) {
      // The first piece, then everything else in one read after the last piece was written.
      ASSERT_EQ(pty.frames->reads_us.size(), 2u) << pty.frames->log;
      // ... no earlier than the missing bytes' wire time (1.042 ms each at 9600 baud), 2 byte
      // times and the 0.5 ms margin after the first read: the frame is complete when read.
      const auto missing = static_cast<std::int64_t>(40 - pty.frames->sizes[0]);
      EXPECT_GE(pty.frames->reads_us[1] - pty.frames->reads_us[0],
                missing * 10'000'000 / 9600 + 2 * (10'000'000 / 9600) + 500)
          << pty.frames->log;
    } else {
      // The hold ends before the frame can be complete: the last pieces one by one.
      EXPECT_GT(pty.frames->reads_us.size(), 2u) << pty.frames->log;
    }
    EXPECT_LE(daemon.wakeups(), exact ? 10 : 4);  // (and the end of the run)
  }
}

}  // namespace
}  // namespace lasercamd

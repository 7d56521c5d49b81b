// The golden SICK stream through a pseudo-terminal into the real lasercamd (gpsd's regression
// tests, docs/STYLE.md): the test plays the scanner on the pty's master side and answers each
// request of the daemon's bring-up with the next piece of tests/data/sick_stream_golden.bin;
// the daemon publishes over LCM's file provider (a log of what it publishes, nothing on the
// network), and its LASER_SCAN messages are diffed against sick_stream_golden.expected, which
// make_sick_golden.py writes from the values it put into the stream (never a decode of it).
//
// What the daemon needs from the stream (daemon/src/sick_driver.cpp):
//  - its probe (a status request, 0x31) is answered by any telegram: the stream begins at the
//    stop-stream request, so the test answers the probe with a status reply of its own;
//  - stop-stream (0x20 0x25), variant (0x3B), read-config (0x74), start-stream (0x20 0x24):
//    the stream's four ACK + reply pairs, in that order; the scans, the corrupted scan and the
//    garbage burst follow the last one at once, as a streaming scanner sends them;
//  - the configuration reply has no real-time index and already measuring mode 3 in mm, so
//    with realtime_index = false the daemon writes no EEPROM (no installation mode);
//  - grid_timing = false: no warm-up scans held back while the mirror's grid locks (16 by
//    default, more than the stream holds).
// After the stream the daemon sees no scan for stall_periods and probes again: the test then
// stops it (SIGTERM), and reads the log.
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lasercamd_child.hpp"
#include "../scratch_dir.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/sick.hpp"
#include "lasercam/sim/pty.hpp"
#include "lasercam/status_t.hpp"

namespace {

namespace fs = std::filesystem;
namespace sick = lasercam::sick;
using Clock = std::chrono::steady_clock;
using Bytes = std::vector<std::uint8_t>;

const std::string kBin = LASERCAMD_BIN;
const fs::path kData = fs::path(LASERCAM_SOURCE_DIR) / "tests" / "data";

// sick_stream_golden.expected (its header says the format).
struct Expected {
  std::vector<std::size_t> reply_ends;
  int fov_deg = 0, resolution_cdeg = 0;
  int crc_errors = -1;
  struct Scan {
    bool units_mm = false;
    std::vector<int> range;       // in the scan's units
    std::vector<int> reflector;   // 0..3
  };
  std::vector<Scan> scans;
};

// The expected decodes, or a message saying what in the file is wrong.
std::string read_expected(const fs::path& path, Expected& e) {
  std::ifstream in(path);
  if (!in) return "cannot read " + path.string();
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream s(line);
    std::string key;
    s >> key;
    if (key == "reply") {
      std::size_t end = 0;
      s >> end;
      e.reply_ends.push_back(end);
    } else if (key == "variant") {
      s >> e.fov_deg >> e.resolution_cdeg;
    } else if (key == "crc_errors") {
      s >> e.crc_errors;
    } else if (key == "scan") {
      std::size_t count = 0;
      std::string units;
      s >> count >> units;
      Expected::Scan scan;
      scan.units_mm = units == "mm";
      while (scan.range.size() < count && std::getline(in, line)) {
        std::istringstream v(line);
        int range = 0, reflector = 0;
        char colon = 0;
        while (v >> range >> colon >> reflector) {
          if (colon != ':') return "bad value in " + path.string() + ": " + line;
          scan.range.push_back(range);
          scan.reflector.push_back(reflector);
        }
      }
      if (scan.range.size() != count) return "scan cut short in " + path.string();
      e.scans.push_back(std::move(scan));
    } else {
      return "unknown line in " + path.string() + ": " + line;
    }
    if (s.fail()) return "bad line in " + path.string() + ": " + line;
  }
  return {};
}

Bytes slurp_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A scratch folder of the test's own (mkdtemp), removed when the test passed.
struct Scratch {
  fs::path dir;
  Scratch() : dir(::lasercam::test::scratch_dir("lasercamd-replay")) {}
  ~Scratch() {
    if (!dir.empty() && !::testing::Test::HasFailure()) fs::remove_all(dir);
  }
};

// The daemon's configuration: the SICK on the test's pty, the PowerCube absent (a path where
// nothing is), no camera, LCM into a log file.
void write_config(const fs::path& dir, const Expected& e) {
  std::ofstream out(dir / "lasercamd.toml");
  out << "[lcm]\nurl = \"file://" << (dir / "published.lcmlog").string() << "?mode=w\"\n"
      << "[daemon]\nlog_level = \"debug\"\nstatus_period_s = 0.2\nreopen_min_s = 0.1\nreopen_max_s = 0.1\n"
      << "[sick]\ndevice = \"" << (dir / "sick").string() << "\"\nbaud = 500000\n"
      << "realtime_index = false\ngrid_timing = false\nreply_timeout_s = 0.4\n"
      << "[powercube]\ndevice = \"" << (dir / "powercube").string() << "\"\n"
      << "[camera]\ndevice = \"\"\n"
      << "[rig]\nfov_deg = " << e.fov_deg << "\nresolution_cdeg = " << e.resolution_cdeg
      << "\nmeasuring_mode = 3\nunits = \"" << (e.scans.at(0).units_mm ? "mm" : "cm") << "\"\n";
}

pid_t start_daemon(const fs::path& dir) {
  return lasercamd_test::start_lasercamd(kBin, dir / "lasercamd.toml", dir / "lasercamd.log");
}

using lasercamd_test::wait_exit;

// The scanner's side of the pty. Answers the daemon's requests from the golden stream, in the
// order the stream has them; records what was asked.
class GoldenScanner {
 public:
  GoldenScanner(lasercam::sim::PtyPort& pty, Bytes stream, std::vector<std::size_t> reply_ends)
      : pty_(pty), stream_(std::move(stream)), ends_(std::move(reply_ends)) {}

  // Serves until the daemon, its stream over, probes again (or `seconds` pass). Returns an
  // error message, empty on success.
  std::string serve(double seconds) {
    const auto end = Clock::now() + std::chrono::duration<double>(seconds);
    std::string problem;
    while (Clock::now() < end && !reprobed_ && problem.empty()) {
      pollfd p{pty_.fd(), POLLIN, 0};
      if (::poll(&p, 1, 20) <= 0) continue;
      std::uint8_t buf[512];
      const std::size_t n = pty_.read(buf);
      framer_.feed({buf, n}, [&](const sick::Event& ev) {
        if (ev.kind == sick::Event::kFrame && problem.empty()) problem = answer(sick::decode_request(ev.frame));
      });
    }
    if (!problem.empty()) return problem;
    if (!reprobed_) return "the daemon's bring-up did not get through the stream; requests: " + transcript_;
    return {};
  }
  [[nodiscard]] const std::string& transcript() const { return transcript_; }
  // The variant the daemon asked for (field of view in degrees, resolution in cdeg).
  [[nodiscard]] std::pair<int, int> variant() const { return variant_; }

 private:
  std::string answer(const sick::Request& r) {
    const bool is_mode = r.kind == sick::Request::kOperatingMode;
    if (r.kind == sick::Request::kStatus) {
      transcript_ += "status ";
      if (streamed_) {
        reprobed_ = true;  // the stream is over and the daemon re-initialises: done
        return {};
      }
      if (next_ != 0) return "status request in the middle of the bring-up: " + transcript_;
      // The probe: any telegram shows a scanner at this rate (the stream starts after it).
      sick::StatusReply s;
      s.operating_mode = sick::mode::kOnRequest;
      s.angle_deg = 180;
      s.resolution_cdeg = 50;
      s.measuring_mode = 3;
      s.units_mm = true;
      Bytes out{0x06};
      const auto t = sick::status_reply(s);
      out.insert(out.end(), t.bytes().begin(), t.bytes().end());
      return send(out);
    }
    // The stream's replies answer these, in this order.
    static constexpr const char* kNames[] = {"stop-stream", "variant", "read-config", "start-stream"};
    const bool expected[] = {is_mode && r.mode_byte == sick::mode::kOnRequest,
                             r.kind == sick::Request::kVariant, r.kind == sick::Request::kReadConfig,
                             is_mode && r.mode_byte == sick::mode::kStreamContinuous};
    if (next_ >= ends_.size() || !expected[next_]) {
      char what[64];
      std::snprintf(what, sizeof what, "kind %d command 0x%02X mode 0x%02X", r.kind, r.command, r.mode_byte);
      return std::string("unexpected request (") + what + ") after: " + transcript_;
    }
    transcript_ += kNames[next_];
    transcript_ += ' ';
    if (r.kind == sick::Request::kVariant) variant_ = {r.angle_deg, r.resolution_cdeg};
    const std::size_t from = next_ == 0 ? 0 : ends_[next_ - 1];
    // After the start-stream reply, everything else: the scans come without being asked.
    const std::size_t to = next_ + 1 == ends_.size() ? stream_.size() : ends_[next_];
    if (next_ + 1 == ends_.size()) streamed_ = true;
    ++next_;
    return send({stream_.begin() + static_cast<long>(from), stream_.begin() + static_cast<long>(to)});
  }

  std::string send(const Bytes& bytes) {
    std::size_t done = 0;
    const auto end = Clock::now() + std::chrono::seconds(2);
    while (done < bytes.size() && Clock::now() < end) {
      done += pty_.write({bytes.data() + done, bytes.size() - done});
      if (done < bytes.size()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return done == bytes.size() ? std::string() : "the daemon does not read its port";
  }

  lasercam::sim::PtyPort& pty_;
  Bytes stream_;
  std::vector<std::size_t> ends_;
  sick::Framer framer_{sick::Framer::Accept::kHost};
  std::size_t next_ = 0;
  bool streamed_ = false;
  bool reprobed_ = false;
  std::string transcript_;
  std::pair<int, int> variant_{0, 0};
};

TEST(LasercamdReplay, GoldenSickStreamDecodesToTheExpectedScans) {
  if (!fs::exists(kBin)) GTEST_SKIP() << "lasercamd not built: " << kBin;
  Expected expected;
  const std::string bad = read_expected(kData / "sick_stream_golden.expected", expected);
  ASSERT_TRUE(bad.empty()) << bad;
  ASSERT_EQ(expected.reply_ends.size(), 4u);
  ASSERT_EQ(expected.scans.size(), 3u) << "see tests/data/README.md";
  const Bytes stream = slurp_bytes(kData / "sick_stream_golden.bin");
  ASSERT_LT(expected.reply_ends.back(), stream.size()) << "stream and expected decodes disagree";

  const Scratch scratch;
  ASSERT_FALSE(scratch.dir.empty()) << "mkdtemp: " << std::strerror(errno);
  const fs::path& dir = scratch.dir;
  write_config(dir, expected);
  lasercam::sim::PtyPort pty;
  const auto opened = pty.open((dir / "sick").string());
  ASSERT_TRUE(opened) << opened.error().message;

  const pid_t pid = start_daemon(dir);
  ASSERT_GT(pid, 0);
  GoldenScanner scanner(pty, stream, expected.reply_ends);
  const std::string problem = scanner.serve(20.0);
  // The scans wait up to 250 ms for a tilt reading that never comes (no PowerCube): by the
  // re-probe, a stall of 10 scan periods later, they are out; give the loop a margin.
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  ::kill(pid, SIGTERM);
  const int status = wait_exit(pid, 5.0);
  const std::string log = slurp(dir / "lasercamd.log");
  ASSERT_TRUE(problem.empty()) << problem << "\nlasercamd's log:\n" << log;
  EXPECT_EQ(status, 0) << log;
  EXPECT_EQ(scanner.variant(), std::make_pair(expected.fov_deg, expected.resolution_cdeg));
  RecordProperty("requests", scanner.transcript());

  std::vector<lasercam::laser_scan_t> scans;
  std::vector<lasercam::status_t> statuses;
  {
    lcm::LogFile f((dir / "published.lcmlog").string(), "r");
    ASSERT_TRUE(f.good()) << "no log of what the daemon published\n" << log;
    while (const lcm::LogEvent* ev = f.readNextEvent()) {
      if (ev->channel == "LASER_SCAN") {
        lasercam::laser_scan_t m;
        ASSERT_EQ(m.decode(ev->data, 0, ev->datalen), ev->datalen);
        scans.push_back(std::move(m));
      } else if (ev->channel == "LASERCAMD_STATUS") {
        lasercam::status_t m;
        ASSERT_EQ(m.decode(ev->data, 0, ev->datalen), ev->datalen);
        statuses.push_back(std::move(m));
      }
    }
  }

  // The decodes, scan by scan and beam by beam: half a unit (0.5 mm) is far below any wrong
  // decode (a value off by one unit, a reflector bit read as range) and far above float error.
  ASSERT_EQ(scans.size(), expected.scans.size()) << log;
  const double step_rad = expected.resolution_cdeg / 100.0 * std::numbers::pi / 180.0;
  const double start_rad = -expected.fov_deg / 2.0 * std::numbers::pi / 180.0;
  int beams = 0;
  const std::int8_t valid = lasercam::laser_scan_t::CODE_VALID;  // a copy: gtest takes a reference
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto& got = scans[k];
    const auto& want = expected.scans[k];
    SCOPED_TRACE("scan " + std::to_string(k));
    EXPECT_EQ(got.seq, static_cast<std::int64_t>(k));
    EXPECT_EQ(got.sweep_id, -1) << "no tilt unit: no sweep";
    EXPECT_TRUE(std::isnan(got.tilt_mid_rad)) << "no tilt readings: the tilt is unknown";
    EXPECT_EQ(got.measuring_mode, 3);
    EXPECT_EQ(got.units_mm, want.units_mm ? 1 : 0);
    EXPECT_NEAR(got.start_angle_rad, start_rad, 1e-6);
    EXPECT_NEAR(got.angle_step_rad, step_rad, 1e-7);
    ASSERT_EQ(got.nbeams, static_cast<std::int16_t>(want.range.size()));
    ASSERT_EQ(got.range_m.size(), want.range.size());
    const double unit_m = want.units_mm ? 1e-3 : 1e-2;
    for (std::size_t j = 0; j < want.range.size(); ++j) {
      EXPECT_NEAR(got.range_m[j], want.range[j] * unit_m, 0.5 * unit_m) << "beam " << j;
      EXPECT_EQ(got.reflectivity[j], want.reflector[j]) << "beam " << j;
      EXPECT_EQ(got.code[j], valid) << "beam " << j;
      ++beams;
    }
    if (k > 0) {
      EXPECT_GT(got.utime, scans[k - 1].utime);
    }
  }
  RecordProperty("beams_compared", beams);

  // The corrupted scan: dropped, counted; the last status (at shutdown) has the counts.
  ASSERT_FALSE(statuses.empty());
  const auto& last = statuses.back();
  EXPECT_EQ(last.crc_errors, expected.crc_errors);
  EXPECT_GE(last.resyncs, 1);
  EXPECT_EQ(last.scans_published, static_cast<std::int64_t>(expected.scans.size()));
}

}  // namespace

// The log reader on synthetic logs written with lcm::LogFile, intact and damaged: cut short,
// bytes overwritten, garbage inserted, a corrupt length, an undecodable message.
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include "lasercam/ws/log.hpp"
#include "synthetic_log.hpp"

namespace lasercam::ws {
namespace {

namespace fs = std::filesystem;
using testing::make_rig;
using testing::make_synthetic;
using testing::SynthConfig;
using testing::write_log;

fs::path temp_dir() { return testing::scratch_dir(LASERCAM_BINARY_DIR, "ws_core_log"); }

std::vector<std::uint8_t> slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void spit(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

struct Fixture {
  testing::SynthLog synth;
  testing::EventIndex index;
  std::string path;
  std::vector<std::uint8_t> bytes;
};

const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    SynthConfig cfg;
    cfg.rig = make_rig();
    cfg.sweeps = 2;
    x.synth = make_synthetic(cfg);
    x.path = (temp_dir() / "intact.lcmlog").string();
    x.index = write_log(x.synth, x.path);
    x.bytes = slurp(x.path);
    return x;
  }();
  return f;
}

std::size_t total_messages(const Log& l) {
  return l.scans.size() + l.tilts.size() + l.images.size() + l.sweeps.size() + l.statuses.size() +
         l.rigs.size();
}

TEST(LogReader, ReadsAnIntactLogExactly) {
  const Fixture& f = fixture();
  auto log = read_log(f.path);
  ASSERT_TRUE(log.has_value()) << log.error().message;
  EXPECT_TRUE(log->problems.empty());
  EXPECT_EQ(log->events, f.index.offset.size());
  ASSERT_EQ(log->scans.size(), f.synth.scans.size());
  ASSERT_EQ(log->tilts.size(), f.synth.tilts.size());
  ASSERT_EQ(log->images.size(), f.synth.images.size());
  ASSERT_EQ(log->sweeps.size(), f.synth.sweeps.size());
  ASSERT_EQ(log->statuses.size(), f.synth.statuses.size());
  ASSERT_EQ(log->rigs.size(), f.synth.rigs.size());
  for (std::size_t i = 0; i < log->scans.size(); ++i) {
    ASSERT_EQ(log->scans[i].seq, f.synth.scans[i].seq);
    ASSERT_EQ(log->scans[i].range_m, f.synth.scans[i].range_m);
  }
  EXPECT_EQ(log->images[0].data, f.synth.images[0].data);
  EXPECT_EQ(log->statuses.back().sick_state, "streaming");
  EXPECT_EQ(log->rigs.back().laser_model, "LMS200");
  EXPECT_EQ(log->channels.at("LASER_SCAN").count, f.synth.scans.size());
  EXPECT_EQ(log->channels.size(), 6u);

  // lcm::LogFile agrees on the number of events.
  lcm::LogFile lf(f.path, "r");
  std::size_t n = 0;
  while (lf.readNextEvent() != nullptr) ++n;
  EXPECT_EQ(n, log->events);
}

TEST(LogReader, CutShortAnywhereKeepsEveryEventBeforeTheCut) {
  const Fixture& f = fixture();
  // Cuts inside a header, inside a channel name, inside the data, and at an event boundary.
  std::size_t k = f.index.offset.size() / 2;
  while (f.index.channel[k] != "LASER_SCAN") ++k;  // a long event
  const std::uint64_t at = f.index.offset[k];
  for (std::uint64_t cut : {at + 3, at + 20, at + 30, at + 100, f.index.offset[k + 1]}) {
    std::vector<std::uint8_t> b(f.bytes.begin(), f.bytes.begin() + static_cast<std::ptrdiff_t>(cut));
    const Log log = parse_log(b, "cut.lcmlog");
    const bool boundary = cut == f.index.offset[k + 1];
    const std::size_t expect_events = boundary ? k + 1 : k;
    EXPECT_EQ(log.events, expect_events) << "cut at " << cut;
    EXPECT_EQ(total_messages(log), expect_events) << "cut at " << cut;
    if (boundary) {
      EXPECT_TRUE(log.problems.empty());
      continue;
    }
    ASSERT_EQ(log.problems.size(), 1u) << "cut at " << cut;
    const LogProblem& p = log.problems[0];
    EXPECT_EQ(p.kind, LogProblem::Kind::kTruncated) << describe(p);
    EXPECT_EQ(p.offset, at) << describe(p);
    EXPECT_EQ(p.bytes, cut - at);
    EXPECT_EQ(p.events_lost, 1);
    EXPECT_NE(describe(p).find("cut short"), std::string::npos) << describe(p);
  }
}

TEST(LogReader, OverwrittenSyncWordLosesOneEventAndResynchronises) {
  const Fixture& f = fixture();
  const std::size_t k = f.index.offset.size() / 3;
  std::vector<std::uint8_t> b = f.bytes;
  b[f.index.offset[k]] ^= 0xFF;
  const Log log = parse_log(b, "bad.lcmlog");
  EXPECT_EQ(log.events, f.index.offset.size() - 1);
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  EXPECT_EQ(p.kind, LogProblem::Kind::kResync);
  EXPECT_EQ(p.offset, f.index.offset[k]);
  EXPECT_EQ(p.bytes, f.index.offset[k + 1] - f.index.offset[k]);
  EXPECT_EQ(p.events_lost, 1) << describe(p);
  EXPECT_NE(p.message.find("1 events lost"), std::string::npos) << describe(p);
}

TEST(LogReader, GarbageBetweenEventsIsSkippedWithNoEventLost) {
  const Fixture& f = fixture();
  const std::size_t k = f.index.offset.size() / 2;
  std::vector<std::uint8_t> b = f.bytes;
  const std::vector<std::uint8_t> junk(777, 0x5A);
  b.insert(b.begin() + static_cast<std::ptrdiff_t>(f.index.offset[k]), junk.begin(), junk.end());
  const Log log = parse_log(b, "junk.lcmlog");
  EXPECT_EQ(log.events, f.index.offset.size());
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems[0].offset, f.index.offset[k]);
  EXPECT_EQ(log.problems[0].bytes, 777u);
  EXPECT_EQ(log.problems[0].events_lost, 0);
}

TEST(LogReader, CorruptLengthIsCaughtByTheNextSyncWord) {
  const Fixture& f = fixture();
  // A LASER_SCAN event whose data length is made larger than the event.
  std::size_t k = f.index.offset.size() / 2;
  while (f.index.channel[k] != "LASER_SCAN") ++k;
  std::vector<std::uint8_t> b = f.bytes;
  b[f.index.offset[k] + 25] ^= 0x10;  // data length, second byte: +1 MiB
  const Log log = parse_log(b, "len.lcmlog");
  EXPECT_EQ(log.events, f.index.offset.size() - 1);
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems[0].offset, f.index.offset[k]);
  EXPECT_EQ(log.problems[0].channel, "LASER_SCAN");
  EXPECT_EQ(log.scans.size(), f.synth.scans.size() - 1);
  // And a length made shorter: the event decodes wrongly or not at all, the next one is found.
  b = f.bytes;
  b[f.index.offset[k] + 27] = static_cast<std::uint8_t>(b[f.index.offset[k] + 27] - 40);
  const Log log2 = parse_log(b, "len2.lcmlog");
  EXPECT_GE(log2.problems.size(), 1u);
  EXPECT_EQ(log2.scans.size(), f.synth.scans.size() - 1);
  EXPECT_EQ(log2.tilts.size(), f.synth.tilts.size());
}

TEST(LogReader, UndecodableMessageIsNamedAndSkipped) {
  const Fixture& f = fixture();
  std::size_t k = 0;
  while (f.index.channel[k] != "LASERCAMD_STATUS") ++k;
  std::vector<std::uint8_t> b = f.bytes;
  const std::size_t data = f.index.offset[k] + 28 + f.index.channel[k].size();
  b[data] ^= 0x01;  // fingerprint
  const Log log = parse_log(b, "fp.lcmlog");
  EXPECT_EQ(log.events, f.index.offset.size());
  ASSERT_EQ(log.problems.size(), 1u);
  const LogProblem& p = log.problems[0];
  EXPECT_EQ(p.kind, LogProblem::Kind::kUndecodable);
  EXPECT_EQ(p.channel, "LASERCAMD_STATUS");
  EXPECT_NE(p.message.find("status_t"), std::string::npos) << describe(p);
  EXPECT_EQ(log.statuses.size(), f.synth.statuses.size() - 1);
  EXPECT_EQ(log.channels.at("LASERCAMD_STATUS").undecodable, 1u);
}

TEST(LogReader, HostileLengthsInsideMessagesDoNotCrash) {
  const Fixture& f = fixture();
  // nbeams of a scan set negative, an image size set huge, a status string length zeroed.
  std::vector<std::uint8_t> b = f.bytes;
  std::size_t scan = 0, image = 0, status = 0;
  while (f.index.channel[scan] != "LASER_SCAN") ++scan;
  while (f.index.channel[image] != "CAMERA_IMAGE") ++image;
  while (f.index.channel[status] != "LASERCAMD_STATUS") ++status;
  auto data_at = [&](std::size_t k) { return f.index.offset[k] + 28 + f.index.channel[k].size(); };
  b[data_at(scan) + 55] = 0xFF;
  b[data_at(image) + 48] = 0x7F;
  for (int i = 0; i < 4; ++i) b[data_at(status) + 24 + static_cast<std::size_t>(i)] = 0;
  const Log log = parse_log(b, "hostile.lcmlog");
  EXPECT_EQ(log.problems.size(), 3u);
  for (const auto& p : log.problems) EXPECT_EQ(p.kind, LogProblem::Kind::kUndecodable) << describe(p);
}

TEST(LogReader, DamageInsideAMessageIsCaughtByItsContent) {
  const Fixture& f = fixture();
  std::size_t k = f.index.offset.size() / 2;
  while (f.index.channel[k] != "LASER_SCAN") ++k;
  std::vector<std::uint8_t> b = f.bytes;
  const std::size_t data = f.index.offset[k] + 28 + f.index.channel[k].size();
  b[data + 57 + 5 * 361 + 10] = 0x55;  // beam 10's code: 85, no CODE_*
  const Log log = parse_log(b, "inside.lcmlog");
  ASSERT_EQ(log.problems.size(), 1u);
  EXPECT_EQ(log.problems[0].kind, LogProblem::Kind::kImplausible);
  EXPECT_NE(log.problems[0].message.find("beam 10 has code 85"), std::string::npos) << describe(log.problems[0]);
  EXPECT_EQ(log.scans.size(), f.synth.scans.size() - 1);
}

TEST(LogReader, FilesThatAreNoLog) {
  const fs::path d = temp_dir();
  EXPECT_FALSE(read_log((d / "does-not-exist.lcmlog").string()).has_value());
  spit((d / "empty.lcmlog").string(), {});
  auto e = read_log((d / "empty.lcmlog").string());
  ASSERT_FALSE(e.has_value());
  EXPECT_NE(e.error().message.find("empty"), std::string::npos);
  spit((d / "text.lcmlog").string(), std::vector<std::uint8_t>(5000, 'x'));
  auto t = read_log((d / "text.lcmlog").string());
  ASSERT_FALSE(t.has_value());
  EXPECT_NE(t.error().message.find("text.lcmlog"), std::string::npos);
  EXPECT_NE(t.error().message.find("no event"), std::string::npos) << t.error().message;
}

TEST(LogReader, ForeignChannelsAreCountedNotDecoded) {
  const std::string path = (temp_dir() / "foreign.lcmlog").string();
  {
    lcm::LogFile lf(path, "w");
    std::vector<std::uint8_t> data(10, 1);
    lcm::LogEvent e{};
    e.timestamp = 5;
    e.channel = "OTHER_ROBOT";
    e.datalen = 10;
    e.data = data.data();
    ASSERT_EQ(lf.writeEvent(&e), 0);
  }
  auto log = read_log(path);
  ASSERT_TRUE(log.has_value());
  EXPECT_TRUE(log->problems.empty());
  EXPECT_EQ(log->channels.at("OTHER_ROBOT").count, 1u);
}

}  // namespace
}  // namespace lasercam::ws

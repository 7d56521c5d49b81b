// Reading lcm-logger files: event by event, decoding the lasercam types, and going on past
// damage.
//
// The event format (LCM's log file format): each event is a 28-byte big-endian header
//   sync word 0xEDA1DA01 (u32), event number (i64), timestamp (i64, microseconds),
//   channel length (i32), data length (i32)
// then the channel name and the message bytes. The reader checks every header, and when a
// log is cut short or damaged in the middle it records where (byte offset), what was lost
// (bytes, events by their numbers, the channel when the header was readable), finds the next
// event by its sync word and a plausible header, and goes on. A message that does not decode
// (wrong fingerprint, malformed) or whose content is impossible (a beam code outside CODE_*,
// a valid beam without a finite range, a tilt that is not finite, an image whose size
// disagrees with its data) is recorded as a problem and skipped; messages on channels that
// are not lasercam's are counted and ignored.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "lasercam/channels.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/odometry_t.hpp"
#include "lasercam/result.hpp"
#include "lasercam/rig_t.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"

namespace lasercam::ws {

namespace channel = lasercam::channel;  // the LCM channels (lasercam/channels.hpp)

inline constexpr std::uint32_t kLcmLogSync = 0xEDA1DA01u;
inline constexpr std::size_t kLcmLogHeaderBytes = 28;

struct LogProblem {
  enum class Kind {
    kTruncated,    // the log ends inside an event
    kResync,       // bytes that are no event (damage): skipped up to the next sync word
    kUndecodable,  // an intact event whose message does not decode as its channel's type
    kImplausible,  // decodes, but its content cannot be (bytes damaged inside the message:
                   // LCM carries no checksum), e.g. a beam code outside CODE_*
  };
  Kind kind = Kind::kResync;
  std::uint64_t offset = 0;      // bytes from the start of the log where the damage starts
  std::uint64_t bytes = 0;       // bytes lost
  std::int64_t events_lost = 0;  // events known lost (from the event numbers); -1 unknown
  std::string channel;           // channel of the event concerned, when its header was readable
  std::string message;           // one line saying what was lost

  [[nodiscard]] const char* kind_name() const;
};

struct ChannelStats {
  std::uint64_t count = 0;        // intact events
  std::uint64_t bytes = 0;        // message bytes
  std::uint64_t undecodable = 0;  // of `count`, those that did not decode or were implausible
  std::int64_t first_timestamp = 0;  // event timestamps (logger receive time), microseconds
  std::int64_t last_timestamp = 0;
};

// The decoded messages in log order, and what went wrong on the way.
struct Log {
  std::string path;
  std::uint64_t size_bytes = 0;
  std::uint64_t events = 0;  // intact events, all channels
  std::vector<lasercam::laser_scan_t> scans;
  std::vector<lasercam::tilt_state_t> tilts;
  std::vector<lasercam::image_t> images;
  std::vector<lasercam::sweep_t> sweeps;
  std::vector<lasercam::status_t> statuses;
  std::vector<lasercam::rig_t> rigs;
  std::vector<lasercam::odometry_t> odometry;  // ODOMETRY, from any process on the robot
  std::map<std::string, ChannelStats> channels;  // every channel seen, lasercam's or not
  std::vector<LogProblem> problems;

  [[nodiscard]] bool damaged() const { return !problems.empty(); }
};

struct LogReadOptions {
  bool keep_image_data = true;  // false: images keep their header fields, data emptied
  // Called now and then with (bytes read, total bytes).
  std::function<void(std::uint64_t, std::uint64_t)> progress;
};

// Reads a log file. Fails (with the path in the message) only when the file cannot be read,
// is empty, or holds no event at all; damage is reported in Log::problems.
Result<Log> read_log(const std::string& path, const LogReadOptions& options = {});

// The same over bytes in memory; `name` stands for the path in messages.
Log parse_log(std::span<const std::uint8_t> bytes, const std::string& name,
              const LogReadOptions& options = {});

// "LASER_SCAN event #12 at byte 3456: ..." style, one line per problem.
std::string describe(const LogProblem& p);

}  // namespace lasercam::ws

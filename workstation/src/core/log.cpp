// lcm-logger files, parsed here rather than with lcm::LogFile so that damage in the middle
// of a log costs only the damaged events: LogFile stops at the first bad sync word.
#include "lasercam/ws/log.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <initializer_list>
#include <optional>

namespace lasercam::ws {
namespace {

constexpr std::int32_t kMaxChannelBytes = 256;           // LCM allows up to 255 (+1 slack)
constexpr std::int64_t kMaxDataBytes = 512LL << 20;       // a message larger is damage
constexpr std::uint64_t kProgressStep = 4u << 20;

std::uint32_t be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
std::int64_t be64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v = (v << 8) | p[i];
  return static_cast<std::int64_t>(v);
}

struct Header {
  std::int64_t event_number = 0;
  std::int64_t timestamp = 0;
  std::int32_t channel_len = 0;
  std::int32_t data_len = 0;
  std::string channel;
  [[nodiscard]] std::uint64_t total() const {
    return kLcmLogHeaderBytes + static_cast<std::uint64_t>(channel_len) +
           static_cast<std::uint64_t>(data_len);
  }
};

// The header at `pos` if it looks like one: sync word, sane lengths, a printable channel
// name wholly inside the buffer. The data may run past the end (a cut log).
std::optional<Header> header_at(std::span<const std::uint8_t> b, std::uint64_t pos) {
  if (pos + kLcmLogHeaderBytes > b.size()) return std::nullopt;
  const std::uint8_t* p = b.data() + pos;
  if (be32(p) != kLcmLogSync) return std::nullopt;
  Header h;
  h.event_number = be64(p + 4);
  h.timestamp = be64(p + 12);
  h.channel_len = static_cast<std::int32_t>(be32(p + 20));
  h.data_len = static_cast<std::int32_t>(be32(p + 24));
  if (h.channel_len < 1 || h.channel_len > kMaxChannelBytes) return std::nullopt;
  if (h.data_len < 0 || h.data_len > kMaxDataBytes) return std::nullopt;
  if (h.event_number < 0) return std::nullopt;
  const std::uint64_t name_end = pos + kLcmLogHeaderBytes + static_cast<std::uint64_t>(h.channel_len);
  if (name_end > b.size()) return std::nullopt;
  const std::uint8_t* name = p + kLcmLogHeaderBytes;
  for (std::int32_t i = 0; i < h.channel_len; ++i) {
    if (name[i] < 0x21 || name[i] > 0x7E) return std::nullopt;
  }
  h.channel.assign(reinterpret_cast<const char*>(name), static_cast<std::size_t>(h.channel_len));
  return h;
}

bool sync_at(std::span<const std::uint8_t> b, std::uint64_t pos) {
  return pos + 4 <= b.size() && be32(b.data() + pos) == kLcmLogSync;
}

// The first plausible header at or after `from` (and before `limit`), or nullopt.
std::optional<std::uint64_t> next_header(std::span<const std::uint8_t> b, std::uint64_t from,
                                         std::uint64_t limit) {
  static constexpr std::uint8_t kSync[4] = {0xED, 0xA1, 0xDA, 0x01};
  limit = std::min<std::uint64_t>(limit, b.size());
  while (from + 4 <= limit) {
    const auto* hit = std::search(b.data() + from, b.data() + limit, kSync, kSync + 4);
    if (hit == b.data() + limit) return std::nullopt;
    const auto q = static_cast<std::uint64_t>(hit - b.data());
    if (header_at(b, q)) return q;
    from = q + 1;
  }
  return std::nullopt;
}

// Checks the variable parts of an LCM message before the generated decoder sees them
// (it trusts lengths: a corrupt string length is undefined behaviour there). `layout` lists
// the encoded members after the 8-byte fingerprint: a positive entry is a fixed size in
// bytes, 0 a string (int32 length including the NUL, then the bytes).
bool strings_sane(const std::uint8_t* data, std::int64_t len, std::initializer_list<int> layout) {
  std::int64_t pos = 8;
  for (int item : layout) {
    if (item > 0) {
      pos += item;
      if (pos > len) return false;
      continue;
    }
    if (pos + 4 > len) return false;
    const auto n = static_cast<std::int32_t>(be32(data + pos));
    pos += 4;
    if (n < 1 || n > len - pos) return false;
    pos += n;
  }
  return pos <= len;
}

// Message-specific checks of counts the generated decoders allocate from.
bool precheck(const std::string& channel, const std::uint8_t* d, std::int64_t len) {
  if (channel == channel::kLaserScan) {
    // nbeams (int16) after 47 bytes of fixed fields; then 4 + 1 + 1 bytes per beam.
    if (len < 8 + 49) return false;
    const auto nbeams = static_cast<std::int16_t>((d[55] << 8) | d[56]);
    return nbeams >= 0 && 6LL * nbeams <= len - 57;
  }
  if (channel == channel::kCameraImage) {
    // size (int32) after 40 bytes of fixed fields.
    if (len < 8 + 44) return false;
    const auto size = static_cast<std::int32_t>(be32(d + 48));
    return size >= 0 && size <= len - 52;
  }
  if (channel == channel::kStatus) {
    return strings_sane(d, len, {8, 8, 0, 0, 0, 4, 8 * 17, 4, 4, 4, 0});
  }
  if (channel == channel::kRig) {
    return strings_sane(d, len, {8, 16 * 8, 3 * 8, 2, 2, 1, 1, 4, 4, 0});
  }
  return true;
}

// Content checks after decoding: LCM has no checksum, so bytes damaged inside a message
// decode into nonsense. Returns what is wrong, or "" when plausible.
std::string implausible(const lasercam::laser_scan_t& s) {
  const auto valid = static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_VALID);
  const auto last = static_cast<std::int8_t>(lasercam::laser_scan_t::CODE_NO_RETURN);
  if (s.interlace != 1 && s.interlace != 2 && s.interlace != 4)
    return "interlace " + std::to_string(s.interlace);
  if (!std::isfinite(s.start_angle_rad) || !std::isfinite(s.angle_step_rad) ||
      !std::isfinite(s.beam_dt_s) || !std::isfinite(s.revolution_s))
    return "scan geometry not finite";
  for (std::size_t j = 0; j < s.code.size(); ++j) {
    if (s.code[j] < valid || s.code[j] > last)
      return "beam " + std::to_string(j) + " has code " + std::to_string(s.code[j]);
    const float r = s.range_m[j];
    if (s.code[j] == valid && !(std::isfinite(r) && r >= 0.0f && r < 1000.0f))
      return "beam " + std::to_string(j) + " is valid with range " + std::to_string(r);
  }
  return "";
}
std::string implausible(const lasercam::tilt_state_t& t) {
  return std::isfinite(t.position_rad) && std::abs(t.position_rad) < 10.0f ? "" : "tilt position not finite or beyond 10 rad";
}
std::string implausible(const lasercam::odometry_t& o) {
  double qn = 0.0;
  for (double q : o.orientation) qn += q * q;
  for (double p : o.position)
    if (!std::isfinite(p)) return "a position that is not finite";
  if (!(std::abs(qn - 1.0) < 1e-3)) return "an orientation that is not a unit quaternion";
  for (int i = 0; i < 6; ++i)
    if (!(o.covariance[i * 7] >= 0.0)) return "a covariance with a negative or non-finite variance";
  return "";
}

std::string implausible(const lasercam::image_t& m) {
  if (m.size != static_cast<std::int32_t>(m.data.size())) return "size disagrees with data";
  if (m.width <= 0 || m.height <= 0 || m.width > 100000 || m.height > 100000) return "image size impossible";
  return "";
}
template <typename T>
std::string implausible(const T&) {
  return "";
}

template <typename T>
bool decode_into(const std::uint8_t* d, std::int32_t len, std::vector<T>& out, std::string& why) {
  T msg;
  try {
    if (msg.decode(d, 0, len) != len) return false;
  } catch (const std::exception&) {
    return false;
  }
  why = implausible(msg);
  if (!why.empty()) return false;
  out.push_back(std::move(msg));
  return true;
}

class Parser {
 public:
  Parser(std::span<const std::uint8_t> bytes, const std::string& name, const LogReadOptions& opt)
      : b_(bytes), opt_(opt) {
    log_.path = name;
    log_.size_bytes = bytes.size();
  }

  Log run() {
    std::uint64_t pos = 0;
    std::uint64_t next_progress = kProgressStep;
    while (pos < b_.size()) {
      if (opt_.progress && pos >= next_progress) {
        opt_.progress(pos, b_.size());
        next_progress = pos + kProgressStep;
      }
      const auto h = header_at(b_, pos);
      if (!h) {
        pos = skip_garbage(pos);
        continue;
      }
      const std::uint64_t end = pos + h->total();
      if (end > b_.size()) {
        // Cut short, or a corrupt length: another event further on tells them apart.
        if (auto q = next_header(b_, pos + kLcmLogHeaderBytes, b_.size())) {
          lost_event(*h, pos, *q, "announces " + std::to_string(h->data_len) +
                                       " message bytes, but the next event starts earlier");
          pos = *q;
          continue;
        }
        LogProblem p;
        p.kind = LogProblem::Kind::kTruncated;
        p.offset = pos;
        p.bytes = b_.size() - pos;
        p.events_lost = 1;
        p.channel = h->channel;
        const std::uint64_t have = b_.size() - pos - kLcmLogHeaderBytes - static_cast<std::uint64_t>(h->channel_len);
        p.message = "log cut short inside event #" + std::to_string(h->event_number) + ": " +
                    std::to_string(have) + " of " + std::to_string(h->data_len) +
                    " message bytes present";
        log_.problems.push_back(std::move(p));
        break;
      }
      if (end < b_.size() && !sync_at(b_, end)) {
        // The event does not end where the next begins: when another header starts inside
        // it, this one was cut (the writer restarted) or its length is corrupt.
        if (auto q = next_header(b_, pos + kLcmLogHeaderBytes, end)) {
          lost_event(*h, pos, *q, "is overlapped by the next event (cut short or corrupt length)");
          pos = *q;
          continue;
        }
      }
      accept(*h, b_.data() + pos + kLcmLogHeaderBytes + h->channel_len, pos);
      pos = end;
    }
    if (opt_.progress) opt_.progress(b_.size(), b_.size());
    return std::move(log_);
  }

 private:
  // The log's last bytes at `pos` begin like an event (all or part of the sync word).
  bool sync_prefix_at(std::uint64_t pos) const {
    static constexpr std::uint8_t kSync[4] = {0xED, 0xA1, 0xDA, 0x01};
    const std::uint64_t n = std::min<std::uint64_t>(4, b_.size() - pos);
    return std::equal(kSync, kSync + n, b_.data() + pos);
  }

  // Bytes at `pos` that are no event header: skip to the next one, or to the end.
  std::uint64_t skip_garbage(std::uint64_t pos) {
    LogProblem p;
    p.offset = pos;
    const auto q = next_header(b_, pos + 1, b_.size());
    const std::uint64_t stop = q ? *q : b_.size();
    p.bytes = stop - pos;
    if (!q && sync_prefix_at(pos) && b_.size() - pos < kLcmLogHeaderBytes + kMaxChannelBytes) {
      p.kind = LogProblem::Kind::kTruncated;
      p.events_lost = 1;
      p.message = "log cut short inside an event header (" + std::to_string(p.bytes) + " bytes)";
    } else {
      p.kind = LogProblem::Kind::kResync;
      p.events_lost = -1;
      if (q) {
        const auto h = header_at(b_, *q);
        if (last_event_ >= 0 && h->event_number > last_event_)
          p.events_lost = h->event_number - last_event_ - 1;
      }
      p.message = std::to_string(p.bytes) + " bytes that are no event skipped" +
                  (q ? ", resynchronised on the sync word at byte " + std::to_string(*q)
                     : std::string(" up to the end of the log")) +
                  (p.events_lost >= 0 ? "; " + std::to_string(p.events_lost) + " events lost"
                                      : std::string());
    }
    log_.problems.push_back(std::move(p));
    return stop;
  }

  void lost_event(const Header& h, std::uint64_t pos, std::uint64_t next, const std::string& why) {
    LogProblem p;
    p.kind = LogProblem::Kind::kResync;
    p.offset = pos;
    p.bytes = next - pos;
    p.channel = h.channel;
    p.events_lost = 1;
    if (const auto nh = header_at(b_, next); nh && nh->event_number > h.event_number)
      p.events_lost = nh->event_number - h.event_number;
    p.message = "event #" + std::to_string(h.event_number) + " " + why + "; " +
                std::to_string(p.bytes) + " bytes skipped, resynchronised at byte " +
                std::to_string(next) + "; " + std::to_string(p.events_lost) + " events lost";
    log_.problems.push_back(std::move(p));
    last_event_ = h.event_number;
  }

  void accept(const Header& h, const std::uint8_t* data, std::uint64_t pos) {
    ++log_.events;
    last_event_ = h.event_number;
    ChannelStats& s = log_.channels[h.channel];
    if (s.count == 0) s.first_timestamp = h.timestamp;
    s.last_timestamp = h.timestamp;
    ++s.count;
    s.bytes += static_cast<std::uint64_t>(h.data_len);

    bool ok = true;
    bool known = true;
    std::string why;
    const std::int32_t n = h.data_len;
    if (!precheck(h.channel, data, n)) {
      ok = false;
    } else if (h.channel == channel::kLaserScan) {
      ok = decode_into(data, n, log_.scans, why);
    } else if (h.channel == channel::kTiltState) {
      ok = decode_into(data, n, log_.tilts, why);
    } else if (h.channel == channel::kCameraImage) {
      ok = decode_into(data, n, log_.images, why);
      if (ok && !opt_.keep_image_data) {
        log_.images.back().data.clear();
        log_.images.back().data.shrink_to_fit();
      }
    } else if (h.channel == channel::kSweep) {
      ok = decode_into(data, n, log_.sweeps, why);
    } else if (h.channel == channel::kStatus) {
      ok = decode_into(data, n, log_.statuses, why);
    } else if (h.channel == channel::kRig) {
      ok = decode_into(data, n, log_.rigs, why);
    } else if (h.channel == channel::kOdometry) {
      ok = decode_into(data, n, log_.odometry, why);
    } else {
      known = false;
    }
    if (known && !ok) {
      ++s.undecodable;
      LogProblem p;
      p.kind = why.empty() ? LogProblem::Kind::kUndecodable : LogProblem::Kind::kImplausible;
      p.offset = pos;
      p.bytes = h.total();
      p.events_lost = 1;
      p.channel = h.channel;
      p.message = "event #" + std::to_string(h.event_number) + " (" + std::to_string(n) + " bytes) " +
                  (why.empty() ? "does not decode as " + type_of(h.channel) + " (wrong fingerprint or malformed)"
                               : "decodes as " + type_of(h.channel) + " but is damaged: " + why) +
                  "; skipped";
      log_.problems.push_back(std::move(p));
    }
  }

  static std::string type_of(const std::string& ch) {
    if (ch == channel::kLaserScan) return "lasercam.laser_scan_t";
    if (ch == channel::kTiltState) return "lasercam.tilt_state_t";
    if (ch == channel::kCameraImage) return "lasercam.image_t";
    if (ch == channel::kSweep) return "lasercam.sweep_t";
    if (ch == channel::kStatus) return "lasercam.status_t";
    if (ch == channel::kOdometry) return "lasercam.odometry_t";
    return "lasercam.rig_t";
  }

  std::span<const std::uint8_t> b_;
  const LogReadOptions& opt_;
  Log log_;
  std::int64_t last_event_ = -1;
};

}  // namespace

const char* LogProblem::kind_name() const {
  switch (kind) {
    case Kind::kTruncated: return "truncated";
    case Kind::kResync: return "resync";
    case Kind::kUndecodable: return "undecodable";
    case Kind::kImplausible: return "implausible";
  }
  return "?";
}

std::string describe(const LogProblem& p) {
  std::string s = "byte " + std::to_string(p.offset) + ": ";
  if (!p.channel.empty()) s += p.channel + " ";
  s += p.message;
  return s;
}

Log parse_log(std::span<const std::uint8_t> bytes, const std::string& name,
              const LogReadOptions& options) {
  return Parser(bytes, name, options).run();
}

Result<Log> read_log(const std::string& path, const LogReadOptions& options) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return fail(path, ": cannot open: ", std::strerror(errno));
  struct stat st{};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    return fail(path, ": cannot stat: ", std::strerror(e));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return fail(path, ": not a regular file");
  }
  const auto size = static_cast<std::size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return fail(path, ": empty log");
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (map == MAP_FAILED) return fail(path, ": cannot map: ", std::strerror(errno));
  ::madvise(map, size, MADV_SEQUENTIAL);
  Log log = parse_log(std::span<const std::uint8_t>(static_cast<const std::uint8_t*>(map), size),
                      path, options);
  ::munmap(map, size);
  if (log.events == 0)
    return fail(path, ": not an LCM log: no event found in ", std::to_string(size), " bytes");
  return log;
}

}  // namespace lasercam::ws

// libFuzzer target: the simulator camera socket's framing (docs/camera-socket.md), as the
// daemon reads it: bytes fed to camsock::FrameReader in chunks chosen by the input, next()
// until it needs more. Invariants: every frame's header is within the documented limits and
// re-encodes to a header that decodes to itself; the frames and what stays buffered account
// for every byte fed; a bad header sticks; decode_header on the raw bytes agrees with the
// first frame.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <span>

#include "lasercam/camera_socket.hpp"

namespace camsock = lasercam::camsock;

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}

bool same(const camsock::FrameHeader& a, const camsock::FrameHeader& b) {
  return a.sequence == b.sequence && a.width == b.width && a.height == b.height &&
         a.fourcc == b.fourcc && a.exposure_start_mono_us == b.exposure_start_mono_us &&
         a.exposure_us == b.exposure_us && a.flags == b.flags && a.payload_bytes == b.payload_bytes;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  // First byte: the size of each read() the socket returns (1..256 bytes).
  const std::size_t chunk = 1 + data[0];
  const std::span<const std::uint8_t> stream(data + 1, size - 1);
  const auto direct = camsock::decode_header(stream);

  camsock::FrameReader reader;
  std::size_t fed = 0, framed = 0, frames = 0;
  bool failed = false;
  for (std::size_t i = 0; i < stream.size() && !failed; i += chunk) {
    const auto piece = stream.subspan(i, std::min(chunk, stream.size() - i));
    reader.feed(piece);
    fed += piece.size();
    while (true) {
      auto f = reader.next();
      if (!f) {
        failed = true;
        check(!f.error().message.empty());
        check(!reader.next().has_value());  // the error sticks until reset()
        break;
      }
      if (!*f) break;
      const camsock::Frame& frame = **f;
      const camsock::FrameHeader& h = frame.header;
      check(h.width >= 1 && h.width <= camsock::kMaxDimension);
      check(h.height >= 1 && h.height <= camsock::kMaxDimension);
      check(h.payload_bytes <= camsock::kMaxPayloadBytes && h.exposure_us >= 0);
      check(frame.payload.size() == h.payload_bytes);
      const auto again = camsock::decode_header(camsock::encode_header(h));
      check(again.has_value() && same(*again, h));
      if (frames == 0) check(direct.has_value() && same(*direct, h));
      framed += camsock::kHeaderBytes + frame.payload.size();
      ++frames;
    }
    if (!failed) check(framed + reader.buffered() == fed);
  }
  // A stream whose first 48 bytes decode either yields that frame or waits for its payload.
  if (direct && !failed && frames == 0) check(stream.size() < camsock::kHeaderBytes + direct->payload_bytes);
  if (!direct && stream.size() >= camsock::kHeaderBytes) check(failed && frames == 0);
  reader.reset();
  check(reader.buffered() == 0 && reader.next().has_value());
  return 0;
}

// The emulated serial line's output side: bytes leave at the line rate (10 bits a byte), each
// byte becoming available to the host once its last bit is on the wire. A pty does not pace,
// so the emulators queue here and the event loop writes what is due. Pure.
#pragma once

#include <cstdint>
#include <deque>
#include <span>
#include <vector>

namespace lasercam::sim {

class PacedLine {
 public:
  struct Segment {
    std::vector<std::uint8_t> bytes;
    int baud = 9600;
  };

  // Queues bytes sent at `baud`, starting no earlier than `not_before` (seconds) nor before
  // the previous byte has gone. Returns the time the last byte is on the wire.
  double send(std::span<const std::uint8_t> bytes, int baud, double not_before);
  // Removes and returns the bytes due by `now` (grouped by baud).
  std::vector<Segment> take_due(double now);
  // When the last queued byte will have been sent (the line is idle after it).
  [[nodiscard]] double busy_until() const { return busy_until_; }
  // When the next queued byte becomes due; a large value when nothing is queued.
  [[nodiscard]] double next_due() const;
  [[nodiscard]] bool empty() const { return chunks_.empty(); }
  // Drops everything queued (power loss); the line is idle from `now`.
  void clear(double now);
  [[nodiscard]] static double byte_time(int baud) { return 10.0 / baud; }

 private:
  struct Chunk {
    std::vector<std::uint8_t> bytes;
    std::size_t sent = 0;
    int baud = 9600;
    double start = 0.0;  // time the first byte starts
  };
  std::deque<Chunk> chunks_;
  double busy_until_ = 0.0;
};

}  // namespace lasercam::sim

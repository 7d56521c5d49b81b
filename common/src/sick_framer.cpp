// SICK LMS 2xx: CRC-16, frame encoding and the incremental framer.
#include <cstring>

#include "lasercam/sick.hpp"

namespace lasercam::sick {

std::uint16_t crc16(std::span<const std::uint8_t> bytes) {
  // Reference, "CRC-16": a shift register fed with the byte pair (previous, current).
  std::uint16_t crc = 0;
  std::uint8_t prev = 0;
  for (const std::uint8_t b : bytes) {
    const std::uint16_t pair = static_cast<std::uint16_t>(b | (prev << 8));
    prev = b;
    if (crc & 0x8000) {
      crc = static_cast<std::uint16_t>(((crc & 0x7fff) << 1) ^ 0x8005);
    } else {
      crc = static_cast<std::uint16_t>(crc << 1);
    }
    crc ^= pair;
  }
  return crc;
}

std::size_t encode_frame(std::uint8_t address, std::uint8_t command,
                         std::span<const std::uint8_t> data, std::optional<std::uint8_t> status,
                         std::span<std::uint8_t> out) {
  const std::size_t len = 1 + data.size() + (status ? 1 : 0);
  if (len > kMaxLength || out.size() < len + 6) return 0;
  out[0] = kStx;
  out[1] = address;
  out[2] = static_cast<std::uint8_t>(len & 0xff);
  out[3] = static_cast<std::uint8_t>(len >> 8);
  out[4] = command;
  if (!data.empty()) std::memcpy(out.data() + 5, data.data(), data.size());
  if (status) out[5 + data.size()] = *status;
  const std::uint16_t crc = crc16(out.first(4 + len));
  out[4 + len] = static_cast<std::uint8_t>(crc & 0xff);
  out[5 + len] = static_cast<std::uint8_t>(crc >> 8);
  return len + 6;
}

bool Framer::address_ok(std::uint8_t adr) const {
  switch (accept_) {
    case Accept::kScanner:
      return adr == 0x80 || adr == 0x81;
    case Accept::kHost:
      return adr == 0x00;
    case Accept::kAny:
      return adr == 0x00 || adr == 0x80 || adr == 0x81;
  }
  return false;
}

std::size_t Framer::missing() const {
  if (size_ < 4 || buf_[0] != kStx || !address_ok(buf_[1])) return 0;
  const std::size_t len = static_cast<std::size_t>(buf_[2]) | (static_cast<std::size_t>(buf_[3]) << 8);
  if (len < 1 || len > kMaxLength || len + 6 <= size_) return 0;
  return len + 6 - size_;
}

void Framer::reset() {
  size_ = 0;
  pos_ = 0;
  pending_skip_ = 0;
  rescan_end_ = offset_;
}

void Framer::skip(std::size_t n, Sink /*sink*/) {
  pending_skip_ += n;
  counters_.skipped_bytes += n;
  pos_ += n;
}

void Framer::emit_skipped(Sink sink) {
  if (pending_skip_ == 0) return;
  Event ev;
  ev.kind = Event::kResync;
  ev.skipped = pending_skip_;
  ev.offset = offset_ - size_ + pos_;
  pending_skip_ = 0;
  ++counters_.resyncs;
  sink(ev);
}

void Framer::parse(Sink sink) {
  const std::uint64_t base = offset_ - size_;  // stream offset of buf_[0]
  while (pos_ < size_) {
    const std::uint8_t b = buf_[pos_];
    const std::uint64_t here = base + pos_;
    if (b != kStx) {
      if ((b == kAck || b == kNak) && here >= rescan_end_) {
        emit_skipped(sink);
        Event ev;
        ev.kind = b == kAck ? Event::kAck : Event::kNak;
        ev.offset = here + 1;
        ++(b == kAck ? counters_.acks : counters_.naks);
        ++pos_;
        sink(ev);
      } else {
        skip(1, sink);
      }
      continue;
    }
    const std::size_t avail = size_ - pos_;
    if (avail < 2) break;
    if (!address_ok(buf_[pos_ + 1])) {
      skip(1, sink);
      continue;
    }
    if (avail < 4) break;
    const std::size_t len = static_cast<std::size_t>(buf_[pos_ + 2]) |
                            (static_cast<std::size_t>(buf_[pos_ + 3]) << 8);
    const std::size_t min_len = (buf_[pos_ + 1] & 0x80) ? 2 : 1;  // replies carry STATUS
    if (len < min_len || len > kMaxLength) {
      skip(1, sink);
      continue;
    }
    const std::size_t total = len + 6;
    if (avail < total) break;  // wait for the rest
    const std::uint8_t* p = buf_.data() + pos_;
    const std::uint16_t got = static_cast<std::uint16_t>(p[4 + len] | (p[5 + len] << 8));
    if (crc16({p, 4 + len}) != got) {
      if (here >= rescan_end_) {
        // A candidate at a clean boundary: a real telegram that was corrupted.
        emit_skipped(sink);
        ++counters_.crc_errors;
        Event ev;
        ev.kind = Event::kCrcError;
        ev.offset = here + total;
        sink(ev);
      }
      // Candidates inside a rescanned region are false starts: plain skipped bytes.
      rescan_end_ = std::max(rescan_end_, here + total);
      skip(1, sink);
      continue;
    }
    emit_skipped(sink);
    Event ev;
    ev.kind = Event::kFrame;
    ev.frame.address = p[1];
    ev.frame.command = p[4];
    ev.frame.body = {p + 5, len - 1};
    ev.frame.raw = {p, total};
    ev.frame.end_offset = here + total;
    ev.offset = here + total;
    ++counters_.frames;
    pos_ += total;
    rescan_end_ = std::max(rescan_end_, here + total);
    sink(ev);
  }
  if (pos_ == size_) emit_skipped(sink);
  // Keep only the unparsed tail (at most one pending frame).
  if (pos_ > 0) {
    std::memmove(buf_.data(), buf_.data() + pos_, size_ - pos_);
    size_ -= pos_;
    pos_ = 0;
  }
}

void Framer::flush_pending(Sink sink) {
  // Give up the pending candidate(s): each loses its STX and the rest is rescanned, until
  // nothing is held back.
  while (size_ > 0) {
    rescan_end_ = std::max(rescan_end_, offset_);
    skip(1, sink);
    parse(sink);
  }
  emit_skipped(sink);
}

}  // namespace lasercam::sick

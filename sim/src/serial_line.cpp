#include "lasercam/sim/serial_line.hpp"

#include <algorithm>
#include <cmath>

namespace lasercam::sim {

double PacedLine::send(std::span<const std::uint8_t> bytes, int baud, double not_before) {
  if (bytes.empty()) return busy_until_;
  Chunk c;
  c.bytes.assign(bytes.begin(), bytes.end());
  c.baud = baud;
  c.start = std::max(not_before, busy_until_);
  busy_until_ = c.start + static_cast<double>(bytes.size()) * byte_time(baud);
  chunks_.push_back(std::move(c));
  return busy_until_;
}

std::vector<PacedLine::Segment> PacedLine::take_due(double now) {
  std::vector<Segment> out;
  while (!chunks_.empty()) {
    Chunk& c = chunks_.front();
    const double bt = byte_time(c.baud);
    if (now < c.start + bt) break;
    const auto due = static_cast<std::size_t>(std::floor((now - c.start) / bt + 1e-9));
    const std::size_t upto = std::min(c.bytes.size(), due);
    if (upto > c.sent) {
      Segment s;
      s.baud = c.baud;
      s.bytes.assign(c.bytes.begin() + static_cast<std::ptrdiff_t>(c.sent),
                     c.bytes.begin() + static_cast<std::ptrdiff_t>(upto));
      c.sent = upto;
      out.push_back(std::move(s));
    }
    if (c.sent < c.bytes.size()) break;
    chunks_.pop_front();
  }
  return out;
}

double PacedLine::next_due() const {
  if (chunks_.empty()) return 1e18;
  const Chunk& c = chunks_.front();
  return c.start + static_cast<double>(c.sent + 1) * byte_time(c.baud);
}

void PacedLine::clear(double now) {
  chunks_.clear();
  busy_until_ = now;
}

}  // namespace lasercam::sim

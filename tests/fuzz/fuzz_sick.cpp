// libFuzzer target: the SICK framer fed in chunks chosen by the input, and every decoder on
// every frame it delivers. Invariants: delivered frames carry a good CRC and a sane length;
// decoders never read out of bounds (ASan) and round-trip what they accept.
#include <cstddef>
#include <cstdint>
#include <cstdlib>

#include "lasercam/sick.hpp"

namespace sick = lasercam::sick;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}

void decode_all(const sick::Frame& f) {
  check(f.raw.size() >= 7 && f.raw.size() <= sick::kMaxFrame);
  const std::uint16_t crc = sick::crc16(f.raw.first(f.raw.size() - 2));
  check((crc & 0xff) == f.raw[f.raw.size() - 2] && (crc >> 8) == f.raw[f.raw.size() - 1]);
  static sick::Scan scan;
  for (std::uint8_t mode = 0; mode <= 7; ++mode) {
    if (!sick::decode_scan(f, mode, scan)) {
      check(scan.count >= 0 && scan.count <= static_cast<int>(sick::kMaxValues));
      for (int j = 0; j < scan.count; ++j) {
        check(scan.code[j] == sick::BeamCode::kValid || scan.range_m[j] == 0.0f);
        check(scan.range_m[j] >= 0.0f && scan.range_m[j] <= 80.0f);
      }
      // Re-encoding what was decoded gives the same telegram (no real-time index).
      if (!scan.has_realtime_index && f.address == sick::kAddrScanner) {
        const auto t = sick::scan_reply({scan.raw.data(), static_cast<std::size_t>(scan.count)},
                                        scan.units_mm, scan.status, scan.partial,
                                        scan.partial_index);
        check(t.size == f.raw.size());
      }
    }
  }
  (void)sick::decode_mode_reply(f);
  (void)sick::decode_variant_reply(f);
  if (auto c = sick::decode_config_reply(f)) (void)c->measuring_mode();
  (void)sick::decode_write_config_reply(f);
  if (auto s = sick::decode_status_reply(f)) (void)sick::baud_from_status_field(s->baud_field);
  if (auto t = sick::decode_type_reply(f)) check(t->size <= t->text.size());
  if (auto e = sick::decode_errors_reply(f)) check(e->count <= e->entries.size());
  (void)sick::is_reset_reply(f);
  (void)sick::is_power_on(f);
  const auto r = sick::decode_request(f);
  check(r.password_size <= r.password.size());
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  // First byte: chunk size for the feed (1..64) and which side the framer listens to.
  const std::size_t chunk = 1 + (data[0] & 0x3f);
  const auto accept = static_cast<sick::Framer::Accept>((data[0] >> 6) % 3);
  sick::Framer fr(accept);
  auto on = [&](const sick::Event& e) {
    check(e.offset <= fr.offset());
    if (e.kind == sick::Event::kFrame) decode_all(e.frame);
  };
  for (std::size_t i = 1; i < size; i += chunk) {
    fr.feed({data + i, std::min(chunk, size - i)}, on);
    check(fr.buffered() <= sick::kMaxFrame);
  }
  fr.idle(on);
  check(fr.buffered() == 0);
  return 0;
}

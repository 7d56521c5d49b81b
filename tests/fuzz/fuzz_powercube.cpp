// libFuzzer target: the PowerCube decoder fed in chunks chosen by the input; every message
// re-encodes and decodes to itself; the request and reply decoders stay in bounds.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "lasercam/powercube.hpp"

namespace pc = lasercam::powercube;

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t chunk = 1 + (data[0] & 0x1f);
  const bool check_bcc = (data[0] & 0x80) == 0;
  pc::Decoder dec(check_bcc);
  auto on = [&](const pc::DecodeEvent& e) {
    if (e.kind != pc::DecodeEvent::kMessage) return;
    const pc::Message& m = e.message;
    check(m.size <= pc::kMaxData && m.module_id < 32);
    const auto w = pc::encode(m);
    check(w.size >= 5 && w.size <= pc::kMaxWire);
    pc::Decoder again;
    int n = 0;
    again.feed(w.bytes(), [&](const pc::DecodeEvent& e2) {
      check(e2.kind == pc::DecodeEvent::kMessage);
      check(e2.message.size == m.size && e2.message.module_id == m.module_id &&
            e2.message.direction == m.direction &&
            std::memcmp(e2.message.data.data(), m.data.data(), m.size) == 0);
      ++n;
    });
    check(n == 1);
    if (auto r = pc::decode_reply(m)) {
      check(r->value_size <= r->value.size());
      (void)r->as_f32();
      (void)r->as_u32();
      (void)r->as_u16();
    }
    const auto q = pc::decode_request(m);
    (void)q.value_f32();
  };
  for (std::size_t i = 1; i < size; i += chunk) dec.feed({data + i, std::min(chunk, size - i)}, on);
  dec.flush(on);
  return 0;
}

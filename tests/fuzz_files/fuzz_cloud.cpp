// libFuzzer target: the workstation's cloud readers on arbitrary file bytes, PCD (ascii,
// binary, binary_compressed with its LZF decoder) or PLY (ascii, binary little and big
// endian), chosen at build time (LASERCAM_FUZZ_PCD or LASERCAM_FUZZ_PLY).
// The PCD reader takes a path, so each PCD input is written to a memfd first; PLY inputs go
// straight to parse_ply (the bytes in memory). The round trip goes through files.
// Invariants (cloud_io.hpp): a cloud read has finite points and every attribute empty or one
// entry per point; written back in the same format it reads back with the same points and
// the same attributes.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "lasercam/ws/cloud_io.hpp"
#include "memfile.hpp"

namespace ws = lasercam::ws;

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}

#if defined(LASERCAM_FUZZ_PCD)
lasercam::Result<ws::Cloud> parse(lasercam::fuzz::MemFile& in, const std::uint8_t* data, std::size_t size) {
  return ws::read_pcd(in.write(data, size));
}
lasercam::Result<ws::Cloud> read(const std::string& path) { return ws::read_pcd(path); }
lasercam::Result<void> write(const std::string& path, const ws::Cloud& c) { return ws::write_pcd(path, c); }
#elif defined(LASERCAM_FUZZ_PLY)
lasercam::Result<ws::Cloud> parse(lasercam::fuzz::MemFile&, const std::uint8_t* data, std::size_t size) {
  return ws::parse_ply(std::string(reinterpret_cast<const char*>(data), size), "input");
}
lasercam::Result<ws::Cloud> read(const std::string& path) { return ws::read_ply(path); }
lasercam::Result<void> write(const std::string& path, const ws::Cloud& c) { return ws::write_ply(path, c); }
#else
#error "define LASERCAM_FUZZ_PCD or LASERCAM_FUZZ_PLY"
#endif

template <typename V>
bool fits(const V& v, std::size_t n) {
  return v.empty() || v.size() == n;
}

template <typename V>
bool same_bytes(const V& a, const V& b) {
  return a.size() == b.size() &&
         (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0);
}

void check_cloud(const ws::Cloud& c) {
  const std::size_t n = c.size();
  for (const auto& p : c.xyz) check(p.allFinite());
  check(fits(c.intensity, n) && fits(c.row, n) && fits(c.col, n) && fits(c.time_s, n) &&
        fits(c.rgb, n) && fits(c.weight, n) && fits(c.capture, n));
  check(c.row.empty() == c.col.empty());
  check(c.grid_rows >= 0 && c.grid_cols >= 0);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static lasercam::fuzz::MemFile in("fuzz-cloud-in");
  static lasercam::fuzz::MemFile out("fuzz-cloud-out");
  auto cloud = parse(in, data, size);
  if (!cloud) {
    check(!cloud.error().message.empty());
    return 0;
  }
  check_cloud(*cloud);
  // Round trip through our writer (binary) and reader, an empty cloud included (it writes a
  // valid empty file; regress-empty-cloud-write.* in the corpora).
  const std::string& path = out.write(nullptr, 0);
  check(write(path, *cloud).has_value());
  auto back = read(path);
  if (!back) std::fprintf(stderr, "reading back what we wrote: %s\n", back.error().message.c_str());
  check(back.has_value());
  check_cloud(*back);
  check(back->size() == cloud->size());
  check(same_bytes(back->xyz, cloud->xyz));
  check(same_bytes(back->intensity, cloud->intensity));
  check(same_bytes(back->time_s, cloud->time_s));
  check(same_bytes(back->capture, cloud->capture));
  check(back->has_grid() == cloud->has_grid() && back->has_colour() == cloud->has_colour());
  return 0;
}

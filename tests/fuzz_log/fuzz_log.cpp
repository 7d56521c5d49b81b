// libFuzzer target for the log reader and what follows it: arbitrary bytes through
// parse_log (framing, resynchronisation, the decoders' prechecks), then sweep assembly on
// whatever decoded (hostile scan geometry, tilt readings, rigs). Invariants: problems lie
// inside the input, and nothing crashes, leaks or trips a sanitizer.
#include <cstdint>
#include <cstdlib>
#include <span>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/sweeps.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace lasercam::ws;
  const Log log = parse_log(std::span<const std::uint8_t>(data, size), "fuzz.lcmlog");
  std::uint64_t covered = 0;
  for (const LogProblem& p : log.problems) {
    if (p.offset > size || p.bytes > size - p.offset) std::abort();
    covered += p.bytes;
    if (describe(p).empty()) std::abort();
  }
  if (covered > size) std::abort();
  if (log.scans.size() + log.tilts.size() + log.images.size() + log.sweeps.size() +
          log.statuses.size() + log.rigs.size() > log.events)
    std::abort();
  SweepOptions opt;
  if (log.rigs.empty()) opt.rig = lasercam::Rig{};  // exercise assembly without a rig too
  auto set = assemble_sweeps(log, opt);
  if (set) {
    for (const Sweep& s : set->sweeps) {
      if (s.cloud.row.size() != s.cloud.size() || s.cloud.time_s.size() != s.cloud.size()) std::abort();
    }
  }
  return 0;
}

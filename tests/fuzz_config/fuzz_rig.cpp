// libFuzzer target: rig TOML, through lasercam::parse_rig (common, what the daemon and the
// simulator use) and through the workstation's ws::load_rig (`--rig FILE`: the [rig] table
// when there is one, else the whole file; it takes a path, so the input goes to a memfd).
// Invariants: an accepted rig has a unit tilt axis, a rigid T_arm_laser, a valid scan
// geometry, a measuring mode 0..6 and tilt_min < tilt_max; on a file without a [rig] table
// both readers agree on whether it is valid and on what it says.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "memfile.hpp"

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}

void check_rig(const lasercam::Rig& r) {
  check(std::abs(r.tilt_axis.norm() - 1.0) < 1e-9);
  const Eigen::Matrix3d R = r.T_arm_laser.linear();
  check(r.T_arm_laser.matrix().allFinite());
  check((R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3);
  check(lasercam::scan_geometry(r.fov_deg, r.resolution_cdeg).has_value());
  check(r.measuring_mode >= 0 && r.measuring_mode <= 6);
  check(r.tilt_min_rad < r.tilt_max_rad);
}

bool same(const lasercam::Rig& a, const lasercam::Rig& b) {
  return a.T_arm_laser.matrix() == b.T_arm_laser.matrix() && a.tilt_axis == b.tilt_axis &&
         a.fov_deg == b.fov_deg && a.resolution_cdeg == b.resolution_cdeg &&
         a.measuring_mode == b.measuring_mode && a.units_mm == b.units_mm &&
         a.tilt_min_rad == b.tilt_min_rad && a.tilt_max_rad == b.tilt_max_rad &&
         a.laser_model == b.laser_model;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static lasercam::fuzz::MemFile file("fuzz-rig");
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto direct = lasercam::config::load_string<lasercam::Rig>(
      text, "fuzz.toml", [](lasercam::config::Table& t) { return lasercam::parse_rig(t); });
  if (direct) check_rig(*direct);
  else check(!direct.error().message.empty());

  const auto loaded = lasercam::ws::load_rig(file.write(data, size));
  if (loaded) check_rig(*loaded);
  else check(!loaded.error().message.empty());

  auto doc = lasercam::config::Document::parse_string(text, "fuzz.toml");
  if (direct) check(doc.has_value());  // what parses as a rig parses as TOML
  if (doc && !doc->root().has("rig")) {
    check(direct.has_value() == loaded.has_value());
    if (direct) check(same(*direct, *loaded));
  }
  return 0;
}

// libFuzzer target: the simulator's scene files (sim::parse_scene, TOML through
// lasercam::config), with the rig file they name resolved against sim/scenes (robot.toml).
// Invariants: an error says what is wrong; a scene accepted has at least one pose, finite
// robot poses, and every primitive belongs to an object of the scene.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "lasercam/sim/scene.hpp"

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto scene = lasercam::sim::parse_scene(text, "fuzz.toml", LASERCAM_SCENE_DIR);
  if (!scene) {
    check(!scene.error().message.empty());
    return 0;
  }
  check(!scene->poses.empty());
  for (const auto& p : scene->poses) check(p.T_world_base.matrix().allFinite());
  for (const auto& prim : scene->primitives) {
    check(prim.object >= 0 && prim.object < static_cast<int>(scene->objects.size()));
  }
  return 0;
}

// Every scene in sim/scenes/ parses, and every pose stands in free space: not inside a box,
// and clear of every surface. The mapping scenes (docs/simulator.md) keep their promises:
// steps of 1.5-2.5 m and turns of at most 20 degrees between sweeps, the loop closes, the
// odometry tables are what the documents say.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"

namespace {
namespace sim = lasercam::sim;
const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";

// Inside a box: behind all six of its (outward-facing) faces.
bool inside_box(const sim::Scene& s, int object, const Eigen::Vector3d& p) {
  int faces = 0;
  for (const auto& prim : s.primitives) {
    if (prim.object != object) continue;
    ++faces;
    if ((p - prim.centre).dot(prim.normal) >= 0.0) return false;
  }
  return faces == 6;
}

std::vector<std::string> scene_files() {
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(kScenes)) {
    // The rig file robot.toml is not a scene.
    const auto name = e.path().filename();
    if (e.path().extension() != ".toml" || name == "robot.toml") continue;
    out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(Scenes, EveryScenePoseIsInFreeSpace) {
  const auto files = scene_files();
  ASSERT_GE(files.size(), 9u) << "the five scenes before issue 15 and its four";
  for (const auto& f : files) {
    auto s = sim::load_scene(f);
    ASSERT_TRUE(s) << s.error().message;
    const sim::RayCaster caster(*s);
    for (std::size_t k = 0; k < s->poses.size(); ++k) {
      const Eigen::Vector3d p = s->poses[k].T_world_base.translation();
      for (std::size_t o = 0; o < s->objects.size(); ++o) {
        if (s->objects[o].kind != sim::Object::Kind::Box) continue;
        EXPECT_FALSE(inside_box(*s, static_cast<int>(o), p))
            << f << ": pose " << k << " is inside box " << s->objects[o].name;
      }
      // The laser and the camera sit within 0.25 m of the tilt axis.
      EXPECT_GT(caster.distance_to_surface(p), 0.3) << f << ": pose " << k;
    }
  }
}

TEST(Scenes, InsideBoxIsNotVacuous) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  int block = -1;
  for (std::size_t o = 0; o < s->objects.size(); ++o) {
    if (s->objects[o].name == "block") block = static_cast<int>(o);
  }
  ASSERT_GE(block, 0);
  EXPECT_TRUE(inside_box(*s, block, Eigen::Vector3d(10, 6, 1)));
  EXPECT_FALSE(inside_box(*s, block, Eigen::Vector3d(1.5, 6, 1)));
}

TEST(Scenes, MappingScenesHaveRealisticPaths) {
  struct Want {
    std::size_t min_poses, max_poses;
    bool odometry;
  };
  const std::map<std::string, Want> want = {
      {"repeated-hall", {12, 16, true}},  // odometry for the with-prior case; map --no-odometry without
      {"long-corridor", {20, 20, false}},
      {"loop", {20, 24, true}},
      {"floor", {60, 64, true}},
  };
  for (const auto& [name, w] : want) {
    auto s = sim::load_scene(kScenes + "/" + name + ".toml");
    ASSERT_TRUE(s) << name << ": " << s.error().message;
    EXPECT_GE(s->poses.size(), w.min_poses) << name;
    EXPECT_LE(s->poses.size(), w.max_poses) << name;
    EXPECT_EQ(s->odometry.has_value(), w.odometry) << name;
    if (s->odometry) {
      EXPECT_DOUBLE_EQ(s->odometry->drift_translation, 0.02) << name;
    }
    for (std::size_t k = 1; k < s->poses.size(); ++k) {
      const auto& a = s->poses[k - 1].T_world_base;
      const auto& b = s->poses[k].T_world_base;
      const double step = (b.translation() - a.translation()).norm();
      const double turn = Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
      EXPECT_GE(step, 1.5 - 1e-6) << name << " step " << k;
      EXPECT_LE(step, 2.5 + 1e-6) << name << " step " << k;
      EXPECT_LE(turn, lasercam::deg_to_rad(20.0) + 1e-9) << name << " step " << k;
    }
  }
  // The loop returns to within 0.5 m of where it began, facing the same way.
  auto loop = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(loop);
  const auto& first = loop->poses.front().T_world_base;
  const auto& last = loop->poses.back().T_world_base;
  EXPECT_LT((last.translation() - first.translation()).norm(), 0.5);
  EXPECT_LT(Eigen::AngleAxisd(first.linear().transpose() * last.linear()).angle(),
            lasercam::deg_to_rad(20.0));
  // The floor varies its lighting from pose to pose.
  auto floor = sim::load_scene(kScenes + "/floor.toml");
  ASSERT_TRUE(floor);
  double lo = 10, hi = 0;
  for (const auto& p : floor->poses) {
    lo = std::min(lo, p.light.gain);
    hi = std::max(hi, p.light.gain);
  }
  EXPECT_GT(hi - lo, 0.3);
}

// repeated-hall: straight ahead, along the hall, nothing is within the laser's 16 m from any
// pose (no end wall pins the motion along the hall); sideways the repeated bays are.
TEST(Scenes, RepeatedHallHasNoEndWallInRange) {
  auto s = sim::load_scene(kScenes + "/repeated-hall.toml");
  ASSERT_TRUE(s) << s.error().message;
  const sim::RayCaster caster(*s);
  for (std::size_t k = 0; k < s->poses.size(); ++k) {
    const auto& T = s->poses[k].T_world_base;
    const Eigen::Vector3d o = T * Eigen::Vector3d(0, 0, 0.1);
    const auto ahead = caster.cast(o, T.linear() * Eigen::Vector3d::UnitX(), 80.0);
    ASSERT_TRUE(ahead) << k;
    EXPECT_GT(ahead->distance, 16.0) << "pose " << k;
    const auto left = caster.cast(o, T.linear() * Eigen::Vector3d::UnitY(), 80.0);
    ASSERT_TRUE(left) << k;
    EXPECT_LT(left->distance, 6.5) << "pose " << k;
  }
}

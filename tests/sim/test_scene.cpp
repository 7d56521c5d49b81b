#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>

#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/sim/scene.hpp"
#include "../scratch_dir.hpp"

using lasercam::sim::parse_scene;

namespace {
const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";

std::string with_pose(const std::string& body) {
  return "rig = \"robot.toml\"\n" + body +
         "\n[[pose]]\ntranslation = [0, 0, 0.8]\n"
         "[[plane]]\ncenter = [3, 0, 1]\nnormal = [-1, 0, 0]\nsize = [4, 2]\n";
}
}  // namespace

TEST(Scene, ShippedScenesLoad) {
  for (const char* name : {"calibration-room", "corridor-loop", "outdoor-yard", "occlusion", "chessboard"}) {
    auto s = lasercam::sim::load_scene(kScenes + "/" + name + ".toml");
    ASSERT_TRUE(s) << name << ": " << s.error().message;
    EXPECT_FALSE(s->poses.empty());
    EXPECT_FALSE(s->primitives.empty());
    EXPECT_EQ(s->camera.width, 640);
    EXPECT_EQ(s->camera.height, 480);
    EXPECT_DOUBLE_EQ(s->camera.fps, 10.0);
    // The camera is about 10 cm from the laser.
    const Eigen::Vector3d cam = s->camera.T_camera_arm.inverse().translation();
    const double d = (cam - s->rig.T_arm_laser.translation()).norm();
    EXPECT_GT(d, 0.08) << name;
    EXPECT_LT(d, 0.12) << name;
  }
}

TEST(Scene, CalibrationRoomHasSixReflectorsAtDifferentDepths) {
  auto s = lasercam::sim::load_scene(kScenes + "/calibration-room.toml");
  ASSERT_TRUE(s) << s.error().message;
  std::vector<double> depth;
  for (const auto& o : s->objects) {
    if (o.kind == lasercam::sim::Object::Kind::Reflector) depth.push_back(o.centre.x());
  }
  ASSERT_GE(depth.size(), 6u);
  std::sort(depth.begin(), depth.end());
  EXPECT_GT(depth.back() - depth.front(), 2.5);
  EXPECT_GE(s->poses.size(), 3u);
}

TEST(Scene, CorridorLoopStepsAndLighting) {
  auto s = lasercam::sim::load_scene(kScenes + "/corridor-loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_GE(s->poses.size(), 10u);
  bool light_changes = false;
  for (std::size_t k = 1; k < s->poses.size(); ++k) {
    const auto& a = s->poses[k - 1].T_world_base;
    const auto& b = s->poses[k].T_world_base;
    EXPECT_LE(lasercam::translation_between(a, b), 2.0 + 1e-9) << k;
    EXPECT_LE(lasercam::rad_to_deg(lasercam::rotation_angle_between(a, b)), 15.0 + 1e-9) << k;
    if (std::abs(s->poses[k].light.gain - s->poses[k - 1].light.gain) > 0.01) light_changes = true;
  }
  EXPECT_TRUE(light_changes);
}

TEST(Scene, ErrorsNameFileLineAndKey) {
  auto r = parse_scene(with_pose("[[plane]]\ncenter = [1, 2]\nnormal = [0, 0, 1]\nsize = [1, 1]\n"),
                       "bad.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("bad.toml:3"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("center"), std::string::npos) << r.error().message;

  r = parse_scene(with_pose("[[plane]]\ncenter = [1, 2, 3]\nnormal = [0, 0, 1]\nsize = [1, 1]\ncolor = [1, 0, 0]\n"),
                  "typo.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("color"), std::string::npos) << r.error().message;

  r = parse_scene(with_pose("[[reflector]]\ncenter = [1, 2, 3]\nnormal = [0, 0, 0]\nsize = 0.2\n"),
                  "zero.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("normal"), std::string::npos) << r.error().message;

  r = parse_scene(with_pose("[[plane]]\ncenter = [1, 2, 3]\nnormal = [0, 0, 1]\nsize = [1, 1]\n"
                            "texture = { kind = \"plaid\" }\n"),
                  "tex.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("kind"), std::string::npos) << r.error().message;

  r = parse_scene(with_pose("[[box]]\ncenter = [1, 2, 3]\nsize = [1, -1, 1]\nmaterial = \"shiny\"\n"),
                  "box.toml", kScenes);
  ASSERT_FALSE(r);

  r = parse_scene("rig = \"no-such-rig.toml\"\n", "norig.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("no-such-rig.toml"), std::string::npos) << r.error().message;

  r = parse_scene("rig = \"robot.toml\"\n[[plane]]\ncenter = [3, 0, 1]\nnormal = [-1, 0, 0]\nsize = [4, 2]\n",
                  "nopose.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pose"), std::string::npos) << r.error().message;

  r = parse_scene("rig = \"robot.toml\"\n[[pose]\n", "syntax.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("syntax.toml:2"), std::string::npos) << r.error().message;
}

// Fuzzer reproducer (tests/fuzz_config/corpus/scene/regress-pose-rpy-nan.toml, docs/fuzzing.md):
// rpy_deg = [nan, 0.0, 15.0] was accepted and made the pose NaN.
TEST(Scene, NonFiniteVectorsAreErrors) {
  const std::string regress =
      std::string(LASERCAM_SOURCE_DIR) + "/tests/fuzz_config/corpus/scene/regress-pose-rpy-nan.toml";
  std::ifstream in(regress);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_FALSE(text.empty()) << regress;
  auto r = parse_scene(text, "regress.toml", kScenes);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("regress.toml:66"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("rpy_deg"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("must be finite"), std::string::npos) << r.error().message;
  for (auto [body, line] :
       {std::pair{"[[plane]]\ncenter = [1, inf, 3]\nnormal = [0, 0, 1]\nsize = [1, 1]\n", "bad.toml:3"},
        std::pair{"[[plane]]\ncenter = [1, 2, 3]\nnormal = [0, nan, 1]\nsize = [1, 1]\n", "bad.toml:4"}}) {
    auto e = parse_scene(with_pose(body), "bad.toml", kScenes);
    ASSERT_FALSE(e) << body;
    EXPECT_NE(e.error().message.find(line), std::string::npos) << e.error().message;
    EXPECT_NE(e.error().message.find("must be finite"), std::string::npos) << e.error().message;
  }
}

TEST(Scene, RigFileErrorsNameTheRigFile) {
  const auto dir = ::lasercam::test::scratch_dir("scene");
  std::ofstream(dir / "rig.toml") << "[rig]\nfov_deg = 90\n[camera]\nfx = 500\nfy = 500\ncx = 320\ncy = 240\n"
                                     "T_arm_camera = { translation = [0, 0, 0.2], rpy_deg = [-90, 0, -90] }\n";
  auto r = parse_scene(with_pose("").replace(0, 18, "rig = \"rig.toml\"\n"), "s.toml", dir.string());
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("rig.toml:2"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("fov_deg"), std::string::npos) << r.error().message;
  std::filesystem::remove_all(dir);
}

TEST(Scene, Textures) {
  lasercam::sim::Texture t;
  t.kind = lasercam::sim::Texture::Kind::Checker;
  t.period_m = 0.5;
  EXPECT_EQ(t.at(0.1, 0.1), t.colour);
  EXPECT_EQ(t.at(0.6, 0.1), t.colour2);
  EXPECT_EQ(t.at(0.6, 0.6), t.colour);
  t.kind = lasercam::sim::Texture::Kind::Stripes;
  EXPECT_EQ(t.at(0.6, 0.1), t.colour2);
  EXPECT_EQ(t.at(0.6, 0.9), t.colour2);
  t.kind = lasercam::sim::Texture::Kind::Noise;
  t.amplitude = 0.3;
  const auto a = t.at(1.234, 5.678), b = t.at(1.234, 5.678);
  EXPECT_EQ(a, b) << "deterministic";
  EXPECT_LE((a - t.colour).cwiseAbs().maxCoeff(), 0.3 * t.colour.maxCoeff() + 1e-12);
}

#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/raycast.hpp"

namespace {
lasercam::Isometry camera_pose(const lasercam::sim::Scene& s, int pose, double tilt_deg) {
  return s.poses[static_cast<std::size_t>(pose)].T_world_base *
         s.rig.T_base_arm(lasercam::deg_to_rad(tilt_deg)) * s.camera.T_camera_arm.inverse();
}
}  // namespace

TEST(Scene, CalibrationRoomReflectorsVisibleAndSpread) {
  auto s = lasercam::sim::load_scene(kScenes + "/calibration-room.toml");
  ASSERT_TRUE(s) << s.error().message;
  const lasercam::sim::RayCaster rc(*s);
  const lasercam::sim::CameraRenderer cam(*s, rc);
  for (int pose = 0; pose < static_cast<int>(s->poses.size()); ++pose) {
    for (double tilt : {s->rig.tilt_min_rad, s->rig.tilt_max_rad}) {
      const lasercam::Isometry T = camera_pose(*s, pose, lasercam::rad_to_deg(tilt));
      std::vector<Eigen::Vector2d> seen;
      for (std::size_t i = 0; i < s->objects.size(); ++i) {
        const auto& o = s->objects[i];
        if (o.kind != lasercam::sim::Object::Kind::Reflector) continue;
        const Eigen::Vector3d pc = T.inverse() * o.centre;
        if (pc.z() <= 0.1) continue;
        const Eigen::Vector2d uv = cam.project(pc);
        if (uv.x() < 25 || uv.y() < 25 || uv.x() > 615 || uv.y() > 455) continue;  // well inside
        // Unoccluded: the ray to the centre ends on the reflector itself.
        const auto hit = rc.cast(T.translation(), o.centre - T.translation());
        if (!hit || hit->object != static_cast<int>(i)) continue;
        seen.push_back(uv);
      }
      EXPECT_GE(seen.size(), 8u) << "pose " << pose << " tilt " << tilt;
      // With ten or more targets in view some triples lie near a line; the calibration needs
      // them spread over the image, not on one line: most triples (90 %) are at least 6 px
      // off the line through the other two, and the layout spans both image axes.
      int triples = 0, near_line = 0;
      for (std::size_t a = 0; a < seen.size(); ++a) {
        for (std::size_t b = a + 1; b < seen.size(); ++b) {
          const Eigen::Vector2d d = (seen[b] - seen[a]).normalized();
          for (std::size_t c = b + 1; c < seen.size(); ++c) {
            const Eigen::Vector2d r = seen[c] - seen[a];
            ++triples;
            if (std::abs(d.x() * r.y() - d.y() * r.x()) <= 6.0) ++near_line;
          }
        }
      }
      EXPECT_LE(near_line, triples / 10) << "pose " << pose << " tilt " << tilt;
      Eigen::Vector2d lo = seen.front(), hi = seen.front();
      for (const auto& p : seen) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      EXPECT_GT(hi.x() - lo.x(), 0.4 * 640) << "pose " << pose << " tilt " << tilt;
      EXPECT_GT(hi.y() - lo.y(), 0.25 * 480) << "pose " << pose << " tilt " << tilt;
      std::printf("pose %d tilt %+.0f deg: %zu targets in view, %d of %d triples within 6 px of a line\n", pose,
                  lasercam::rad_to_deg(tilt), seen.size(), near_line, triples);
    }
  }
}

TEST(Scene, OcclusionSceneHidesWallFromTheCameraOnly) {
  auto s = lasercam::sim::load_scene(kScenes + "/occlusion.toml");
  ASSERT_TRUE(s) << s.error().message;
  const lasercam::sim::RayCaster rc(*s);
  int wall = -1, pillar = -1;
  for (std::size_t i = 0; i < s->objects.size(); ++i) {
    if (s->objects[i].name == "wall") wall = static_cast<int>(i);
    if (s->objects[i].name == "pillar") pillar = static_cast<int>(i);
  }
  ASSERT_GE(wall, 0);
  ASSERT_GE(pillar, 0);
  // Laser beams over a nod that land on the wall, whose point the camera sees as the pillar.
  int laser_wall = 0, hidden = 0;
  for (double tilt_deg = -15; tilt_deg <= 15; tilt_deg += 0.5) {
    const lasercam::Isometry Ta = s->poses[0].T_world_base * s->rig.T_base_arm(lasercam::deg_to_rad(tilt_deg));
    const lasercam::Isometry Tl = Ta * s->rig.T_arm_laser;
    const Eigen::Vector3d cam = (Ta * s->camera.T_camera_arm.inverse()).translation();
    for (double a = -30; a <= 30; a += 0.5) {
      const double r = lasercam::deg_to_rad(a);
      const auto h = rc.cast(Tl.translation(), Tl.linear() * Eigen::Vector3d(std::cos(r), std::sin(r), 0));
      if (!h || h->object != wall) continue;
      ++laser_wall;
      const auto c = rc.cast(cam, h->point - cam);
      if (c && c->object == pillar) ++hidden;
    }
  }
  EXPECT_GT(laser_wall, 1000);
  EXPECT_GT(hidden, 20) << "wall points the laser sees and the camera does not";
}

TEST(Scene, DaemonSimConfigRigAgreesWithTheRobot) {
  const std::string daemon_cfg = std::string(LASERCAM_SOURCE_DIR) + "/sim/lasercamd-sim.toml";
  if (!std::filesystem::exists(daemon_cfg)) GTEST_SKIP() << daemon_cfg << " not there yet";
  auto doc = lasercam::config::Document::parse_file(daemon_cfg);
  ASSERT_TRUE(doc) << doc.error().to_string();
  auto root = doc->root();
  auto t = root.table("rig");
  const lasercam::Rig d = lasercam::parse_rig(t);
  ASSERT_FALSE(doc->error()) << doc->error()->to_string();
  auto s = lasercam::sim::load_scene(kScenes + "/calibration-room.toml");
  ASSERT_TRUE(s) << s.error().message;
  const lasercam::Rig& r = s->rig;
  EXPECT_TRUE(d.T_arm_laser.isApprox(r.T_arm_laser, 1e-12));
  EXPECT_TRUE(d.tilt_axis.isApprox(r.tilt_axis, 1e-12));
  EXPECT_EQ(d.fov_deg, r.fov_deg);
  EXPECT_EQ(d.resolution_cdeg, r.resolution_cdeg);
  EXPECT_EQ(d.measuring_mode, r.measuring_mode);
  EXPECT_EQ(d.units_mm, r.units_mm);
  EXPECT_DOUBLE_EQ(d.tilt_min_rad, r.tilt_min_rad);
  EXPECT_DOUBLE_EQ(d.tilt_max_rad, r.tilt_max_rad);
}

// Colour accuracy on the real chain's corridor-loop log (fixture log_corridor_loop:
// lasercam-sim + lasercamd + lcm-logger): the log's sweeps are assembled, coloured with the
// true calibration (truth/rig.yaml) from their JPEG images, and merged with the true poses
// (truth/poses.tum, matched to the sweeps by start time). Each point's true colour comes
// from the scene: the surface a ray from the arm origin meets at the point, shaded by the
// scene's light at gain 1 and neutral white balance.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "../e2e/fixture_state.hpp"
#include "colour_metrics.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/fusion.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::ws {
namespace {

struct TumPose {
  double t = 0.0;
  Isometry T = Isometry::Identity();
};

std::vector<TumPose> read_tum(const std::string& path) {
  std::vector<TumPose> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    TumPose p;
    double tx, ty, tz, qx, qy, qz, qw;
    if (!(ss >> p.t >> tx >> ty >> tz >> qx >> qy >> qz >> qw)) continue;
    p.T.linear() = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
    p.T.translation() = Eigen::Vector3d(tx, ty, tz);
    out.push_back(p);
  }
  return out;
}

// The scene pose of truth sweep 0 (sweeps.csv: sweep,start,end,start_tilt,end_tilt,pose).
int first_pose_index(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  if (!std::getline(in, line)) return 0;
  return std::stoi(line.substr(line.rfind(',') + 1));
}

TEST(ColourE2e, CorridorLoopLogErrorAndSpreadDrop) {
  const std::string dir = std::string(LASERCAM_BINARY_DIR) + "/e2e/corridor-loop";
  const std::string log_path = dir + "/lasercam.lcmlog";
  if (const auto f = e2e::fixture_state(dir, "log_corridor_loop"); !f.have_log) GTEST_SKIP() << f.why_not;
  auto scene = sim::load_scene(std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/corridor-loop.toml");
  ASSERT_TRUE(scene.has_value()) << scene.error().message;
  const sim::RayCaster caster(*scene);
  auto cal = read_calibration(dir + "/truth/rig.yaml");
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  const std::vector<TumPose> poses = read_tum(dir + "/truth/poses.tum");
  ASSERT_FALSE(poses.empty());
  const Isometry T_world_first = scene->pose(first_pose_index(dir + "/truth/sweeps.csv")).T_world_base;

  auto log = read_log(log_path);
  ASSERT_TRUE(log.has_value()) << log.error().message;
  auto set = assemble_sweeps(*log);
  ASSERT_TRUE(set.has_value()) << set.error().message;

  Cloud map;
  std::vector<test::Truth> truth;
  std::size_t captures = 0, occluded = 0, no_truth = 0;
  const sim::CameraModel& sc = scene->camera;
  for (const Sweep& sw : set->sweeps) {
    if (!sw.image || !sw.reference_is_image || !sw.image->is_jpeg()) continue;
    auto decoded = decode_rgb(sw.image->data);
    ASSERT_TRUE(decoded.has_value()) << decoded.error().message;
    const RgbImage& rgb = *decoded;
    // The true pose whose start time is nearest the sweep's.
    const double t0 = static_cast<double>(sw.start_utime) * 1e-6;
    const TumPose* best = &poses.front();
    for (const auto& p : poses) {
      if (std::abs(p.t - t0) < std::abs(best->t - t0)) best = &p;
    }
    if (std::abs(best->t - t0) > 0.5) continue;
    ColourOptions opt;
    opt.capture = static_cast<std::uint16_t>(sw.id);
    const ColourResult r = colorize(sw.cloud, rgb.view(), cal->camera, cal->T_camera_arm, opt);
    occluded += r.stats.n_occluded;
    const Isometry T_world_arm = T_world_first * best->T * set->rig.T_base_arm(sw.reference_tilt_rad);
    const std::size_t first = map.size();
    map.append(r.cloud, T_world_arm.matrix().cast<float>());
    const Eigen::Vector3d o = T_world_arm.translation();
    for (std::size_t i = first; i < map.size(); ++i) {
      const Eigen::Vector3d p = map.xyz[i].cast<double>();
      const double d = (p - o).norm();
      const auto hit = caster.cast(o, p - o, d + 0.15);
      test::Truth t{Eigen::Vector3f::Zero(), -1, false};
      if (hit && std::abs(hit->distance - d) < 0.1 && hit->material == sim::Material::Ordinary) {
        const double shade = sc.ambient + (1.0 - sc.ambient) * std::max(0.0, hit->normal.dot(sc.light_dir));
        t.rgb = (255.0 * hit->colour * shade).cwiseMin(255.0).cast<float>();
        t.primitive = hit->primitive;
        t.uniform = scene->objects[static_cast<std::size_t>(hit->object)].texture.kind ==
                    sim::Texture::Kind::Solid;
      } else {
        ++no_truth;
        if (map.coloured(i)) map.weight[i] = Cloud::kNoColour;  // not measurable: left out
      }
      truth.push_back(t);
    }
    ++captures;
  }
  ASSERT_GE(captures, 5u);
  FusionOptions fo;
  fo.radius_m = 0.05f;
  fo.colour_uncoloured = false;
  GainOptions go;
  go.radius_m = 0.05f;
  const CaptureGains gains = estimate_gains(map, go);
  const Cloud compensated = apply_gains(map, gains);
  const test::Metrics raw = test::measure(map, truth);
  const test::Metrics mf = test::measure(fuse(map, fo), truth);
  const test::Metrics mg = test::measure(compensated, truth);
  const test::Metrics mgf = test::measure(fuse(compensated, fo), truth);
  std::printf("corridor-loop chain log: %zu captures, %zu points, %zu coloured, %zu hidden, %zu "
              "without a true surface; %zu uniform surfaces; %zu overlapping capture pairs\n",
              captures, map.size(), raw.n, occluded, no_truth, raw.surfaces, gains.n_pairs);
  test::print_table(raw, mf, mg, mgf);
  EXPECT_LT(mf.spread_de, raw.spread_de);
  EXPECT_LT(mgf.spread_de, mf.spread_de);
  EXPECT_LT(mf.error_de, raw.error_de);
  EXPECT_LT(mgf.error_de, mf.error_de);
  // docs/colour.md, "Colour accuracy on the real chain's corridor-loop log". Each recording
  // differs (scan times against the tilt, which sweeps get which frame), so each figure is
  // held within 10% of the published one (relative), which covers the runs measured for it.
  constexpr double kRelative = 0.10;
  const test::DocRow published[] = {{"before fusion", 17.47, 5.67, 2.81},
                                    {"fusion (r = 5 cm)", 15.43, 4.99, 1.50},
                                    {"gain compensation only", 10.52, 2.99, 1.35},
                                    {"gain compensation + fusion (r = 5 cm)", 9.05, 2.58, 0.95}};
  const test::Metrics* measured[] = {&raw, &mf, &mg, &mgf};
  for (int k = 0; k < 4; ++k) {
    const test::Metrics& m = *measured[k];
    const test::DocRow& d = published[k];
    EXPECT_NEAR(m.error_rgb, d.error_rgb, kRelative * d.error_rgb) << d.stage << ": colour error (RGB)";
    EXPECT_NEAR(m.error_de, d.error_de, kRelative * d.error_de) << d.stage << ": colour error (dE76)";
    EXPECT_NEAR(m.spread_de, d.spread_de, kRelative * d.spread_de) << d.stage << ": dE76 spread";
  }
  // Its counts: 16 captures, 106730 points coloured, 26 uniform surfaces, 82 overlapping
  // capture pairs (the same 10% on the coloured points; the others are the scene's). How many
  // sweeps a 40 s recording holds depends on the real chain's timing (16 or 17 were seen: the
  // last pose repeats), so the captures are bounded below and the pairs scale with them.
  EXPECT_GE(captures, 16u);
  EXPECT_LE(captures, 17u);
  // The points coloured scale with the captures (each capture colours its own sweep): the
  // published 106,730 is for 16. A 17-capture log of 2026-12-17 coloured 117,529 (113,401
  // expected by this scaling), which the unscaled bound failed by 126 points.
  const double coloured_expected = 106730.0 * static_cast<double>(captures) / 16.0;
  EXPECT_NEAR(static_cast<double>(raw.n), coloured_expected, kRelative * coloured_expected);
  EXPECT_EQ(raw.surfaces, 26u);
  EXPECT_GE(static_cast<double>(gains.n_pairs), 0.9 * 82.0);
  EXPECT_LE(static_cast<double>(gains.n_pairs), 1.1 * 82.0 * (static_cast<double>(captures) / 16.0) * (static_cast<double>(captures) / 16.0));
}

}  // namespace
}  // namespace lasercam::ws

// The simulator's corridor-loop scene through the real chain (fixture log_corridor_loop:
// lasercam-sim + lasercamd + lcm-logger): sweeps from the log, registered with planes, icp and
// planes+icp, against the true poses (relative pose error per pair, absolute trajectory
// error), and the merged map's points against the scene's true surfaces. Then `lasercam map`
// on the same log.
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>

#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"
#include "sweeps_in_base.hpp"

namespace lasercam {
namespace {

const std::string kDir = std::string(LASERCAM_BINARY_DIR) + "/e2e/corridor-loop";
const std::string kScene = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/corridor-loop.toml";

using Loaded = test::SweepsInBase;

// Loaded once for all tests (the log is a few MB; assembling it takes a moment).
const Loaded* load() {
  static std::optional<Loaded> cache;
  static bool tried = false;
  if (tried) return cache ? &*cache : nullptr;
  tried = true;
  if (!std::filesystem::exists(kDir + "/lasercam.lcmlog")) return nullptr;
  std::string why;
  cache = test::load_sweeps_in_base(kDir, &why);
  return cache ? &*cache : nullptr;
}

using test::trajectory;

class CorridorLoop : public ::testing::TestWithParam<ws::RegistrationMethod> {};

TEST_P(CorridorLoop, PosesAgainstTheTruth) {
  const Loaded* l = load();
  if (l == nullptr) GTEST_SKIP() << "no corridor-loop log in " << kDir << " (fixture log_corridor_loop)";
  ASSERT_GE(l->base.size(), 10u);
  ws::RegistrationOptions opt;
  opt.method = GetParam();
  const ws::SequenceResult s = ws::register_sequence(l->base, opt);
  auto err = ws::compare_trajectories(trajectory(*l, s), l->truth);
  ASSERT_TRUE(err) << err.error().message;
  std::printf("corridor-loop %-10s: %d poses; RPE rmse %.4f m %.4f deg, max %.4f m %.4f deg; "
              "ATE rmse %.4f m (aligned %.4f), max %.4f m\n",
              ws::method_name(opt.method), err->matched, err->rpe_trans_rmse_m, err->rpe_rot_rmse_deg,
              err->rpe_trans_max_m, err->rpe_rot_max_deg, err->ate_rmse_m, err->ate_aligned_rmse_m,
              err->ate_max_m);
  for (std::size_t k = 0; k < err->rpe.size(); ++k) {
    const auto& r = s.pairs[std::min(k, s.pairs.size() - 1)];
    const Eigen::Vector3d t = r.T_target_source.translation();
    std::printf("  pair %2zu: %.4f m %.4f deg  (planes %zu/%zu matched %zu%s%s, %zu hyp, it %d, "
                "t %.3f %.3f %.3f, overlap %.3f)\n",
                k, err->rpe[k].translation_m, err->rpe[k].rotation_deg, r.planes_source,
                r.planes_target, r.planes_matched, r.degenerate ? ", degenerate" : "",
                r.used_prior ? ", prior" : "", r.hypotheses, r.iterations, t.x(), t.y(), t.z(), r.overlap);
  }
  EXPECT_EQ(err->matched, static_cast<int>(l->base.size()));
  if (opt.method == ws::RegistrationMethod::kPlanesIcp) {
    // The aim per pair is 2 cm and 0.3 degree: met in RMS; the worst pair within
    // 5 cm and 0.6 degree; ATE within 5 cm (docs/registration.md, "Corridor loop").
    EXPECT_LT(err->rpe_trans_rmse_m, 0.02);
    EXPECT_LT(err->rpe_rot_rmse_deg, 0.3);
    EXPECT_LT(err->rpe_trans_max_m, 0.05);
    EXPECT_LT(err->rpe_rot_max_deg, 0.6);
    EXPECT_LT(err->ate_rmse_m, 0.05);
  } else {
    // Planes alone (no point refinement): docs/registration.md, "Corridor loop": the worst
    // pair 1.6 cm and 0.18 degree on the real chain's log, 2.0 cm and 0.14 degree over 17
    // offline seeds (test_corridor_seeds); bounds with a margin of 3 for the log's variety.
    // Without points the offsets' small errors add up along the corridor, so the ATE is not
    // bounded here.
    EXPECT_LT(err->rpe_trans_rmse_m, 0.03);
    EXPECT_LT(err->rpe_trans_max_m, 0.06);
    EXPECT_LT(err->rpe_rot_max_deg, 0.5);
  }
}

// ICP alone is measured against the others in bench/registration (docs/registration.md,
// "Benchmark"), not here: from no prior it converges or not depending on the recorded path's
// steps, so no bound of ours would hold it.
INSTANTIATE_TEST_SUITE_P(Methods, CorridorLoop,
                         ::testing::Values(ws::RegistrationMethod::kPlanes, ws::RegistrationMethod::kPlanesIcp),
                         [](const auto& info) {
                           std::string n = ws::method_name(info.param);
                           std::replace(n.begin(), n.end(), '+', '_');
                           return n;
                         });

TEST(CorridorLoopMap, PointsLieOnTheTrueSurfaces) {
  const Loaded* l = load();
  if (l == nullptr) GTEST_SKIP() << "no corridor-loop log in " << kDir;
  auto scene = sim::load_scene(kScene);
  ASSERT_TRUE(scene) << scene.error().message;
  const sim::RayCaster caster(*scene);
  ws::RegistrationOptions opt;
  const ws::SequenceResult s = ws::register_sequence(l->base, opt);
  // The map frame is the first sweep's base; the scene's pose 0 puts it in the world.
  const Isometry T_world_map = scene->pose(0).T_world_base;
  std::vector<double> d;
  std::size_t total = 0;
  for (std::size_t k = 0; k < l->base.size(); ++k) {
    const Isometry T = T_world_map * s.T_first_k[k];
    const auto& c = l->base[k];
    total += c.size();
    for (std::size_t i = 0; i < c.size(); i += 23) d.push_back(caster.distance_to_surface(T * c.xyz[i].cast<double>()));
  }
  std::sort(d.begin(), d.end());
  const double median = d[d.size() / 2];
  const double p90 = d[d.size() * 9 / 10];
  std::printf("corridor-loop map: %zu points (%zu sampled): distance to the true surfaces median %.4f m, "
              "90%% %.4f m\n", total, d.size(), median, p90);
  EXPECT_LT(median, 0.02);
}

TEST(CorridorLoopMap, MapCommandWritesAFusedColouredMap) {
  const std::string exe = LASERCAM_EXE;
  if (!std::filesystem::exists(exe)) GTEST_SKIP() << "lasercam not built (" << exe << ")";
  if (!std::filesystem::exists(kDir + "/lasercam.lcmlog")) GTEST_SKIP() << "no corridor-loop log";
  const std::string out = std::string(LASERCAM_BINARY_DIR) + "/tests/registration/map_corridor_loop";
  std::filesystem::remove_all(out);
  const std::string cmd = exe + " map -q " + kDir + "/lasercam.lcmlog --calib " + kDir +
                          "/truth/rig.yaml --out " + out;
  // 0: every pose verified; 6: the map and every file written, some poses flagged (the
  // first room of corridor-loop is nearly four-fold symmetric and its first pair has no
  // prior, docs/registration.md). Either way the poses are then held to the truth below.
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status)) << cmd;
  ASSERT_TRUE(WEXITSTATUS(status) == 0 || WEXITSTATUS(status) == 6) << cmd << ": exit " << WEXITSTATUS(status);
  RecordProperty("map_exit_status", WEXITSTATUS(status));
  for (const char* f : {"map.pcd", "map.ply", "trajectory.tum", "map.json", "pairs.jsonl"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  auto map = ws::read_cloud(out + "/map.pcd");
  ASSERT_TRUE(map) << map.error().message;
  ASSERT_TRUE(map->has_colour());
  std::size_t coloured = 0;
  for (std::size_t i = 0; i < map->size(); ++i) coloured += map->coloured(i) ? 1 : 0;
  std::printf("lasercam map: %zu points, %zu coloured\n", map->size(), coloured);
  EXPECT_GT(coloured, map->size() / 2);
  auto traj = ws::read_tum(out + "/trajectory.tum");
  ASSERT_TRUE(traj);
  auto truth = ws::read_tum(kDir + "/truth/poses.tum");
  ASSERT_TRUE(truth);
  auto err = ws::compare_trajectories(*traj, *truth);
  ASSERT_TRUE(err);
  EXPECT_LT(err->rpe_trans_rmse_m, 0.02);
  EXPECT_LT(err->rpe_trans_max_m, 0.05);

  // map.json's stage times (issue 19): every stage of the chain, none negative, adding up to
  // the total, registration the largest; and the peak memory.
  std::ifstream jf(out + "/map.json");
  const std::string json((std::istreambuf_iterator<char>(jf)), std::istreambuf_iterator<char>());
  const auto number_after = [&](const std::string& key, std::size_t from) {
    const std::size_t at = json.find("\"" + key + "\"", from);
    const std::size_t colon = at == std::string::npos ? at : json.find(':', at);
    if (colon == std::string::npos) return std::numeric_limits<double>::quiet_NaN();
    return std::strtod(json.c_str() + colon + 1, nullptr);  // strtod skips the spaces
  };
  for (const char* object : {"stage_seconds", "stage_cpu_seconds"}) {
    const std::size_t obj = json.find(std::string("\"") + object + "\"");
    ASSERT_NE(obj, std::string::npos) << object;
    double sum = 0.0;
    for (const char* stage : {"read", "assembly", "colour", "register", "loops", "graph", "merge", "write", "gains", "fusion"}) {
      const double v = number_after(stage, obj);
      EXPECT_GE(v, 0.0) << object << "." << stage;
      sum += v;
    }
    EXPECT_GT(number_after("register", obj), number_after("colour", obj)) << object;
    const double total = number_after(std::string("total_") + (object == std::string("stage_seconds") ? "seconds" : "cpu_seconds"), 0);
    EXPECT_NEAR(sum, total, 1e-6 + 1e-9 * total) << object;
  }
  EXPECT_GT(number_after("peak_rss_bytes", 0), 1e7);
}

}  // namespace
}  // namespace lasercam

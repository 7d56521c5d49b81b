// The corridor-loop scene under several noise seeds, recorded by the simulator's offline
// recorder (no real time, a few seconds each) with the nominal robot, as the real chain's
// fixture records it: registration with planes alone and with planes+icp against the truth on
// every seed. The real chain's log differs from run to run (docs/registration.md, "Corridor
// loop"), and planes alone once left a pair 1.47 degrees off on one of them; the seeds make
// that variety deterministic, so that a fault which shows on some recordings shows here on
// every run.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/trajectory.hpp"
#include "sweeps_in_base.hpp"

namespace lasercam {
namespace {

namespace fs = std::filesystem;

// The scene with its noise seed replaced and its rig file named by absolute path; recorded
// into BINARY_DIR/offline/corridor-loop-seed-N. Returns the folder, or "" with *why.
std::string record_seed(int seed, std::string* why) {
  const std::string src = LASERCAM_SOURCE_DIR;
  const fs::path dir = fs::path(LASERCAM_BINARY_DIR) / "offline" / ("corridor-loop-seed-" + std::to_string(seed));
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ifstream in(src + "/sim/scenes/corridor-loop.toml");
  std::ostringstream scene;
  bool seeded = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("seed = ", 0) == 0) {
      line = "seed = " + std::to_string(seed);
      seeded = true;
    } else if (line.rfind("rig = ", 0) == 0) {
      line = "rig = \"" + src + "/sim/scenes/robot.toml\"";
    }
    scene << line << "\n";
  }
  if (!seeded) {
    *why = "sim/scenes/corridor-loop.toml has no `seed = ` line";
    return "";
  }
  std::ofstream(dir / "scene.toml") << scene.str();
  const std::string cmd = std::string(LASERCAM_SIM) + " record --scene " + (dir / "scene.toml").string() +
                          " --nominal-rig --out " + (dir / "lasercam.lcmlog").string() + " --truth " +
                          (dir / "truth").string() + " --tilt-accel 40 --quiet";
  if (std::system(cmd.c_str()) != 0) {
    *why = "recording failed: " + cmd;
    return "";
  }
  return dir.string();
}

class CorridorSeeds : public ::testing::TestWithParam<int> {};

TEST_P(CorridorSeeds, EveryPairAgainstTheTruth) {
  std::string why;
  const std::string dir = record_seed(GetParam(), &why);
  ASSERT_FALSE(dir.empty()) << why;
  const auto l = test::load_sweeps_in_base(dir, &why);
  ASSERT_TRUE(l) << dir << ": " << why;
  ASSERT_GE(l->base.size(), 10u);
  // planes, planes+icp, and planes+icp with the planes as ICP terms (plane_terms).
  for (int variant = 0; variant < 3; ++variant) {
    const ws::RegistrationMethod method = variant == 0 ? ws::RegistrationMethod::kPlanes : ws::RegistrationMethod::kPlanesIcp;
    const std::string name = variant == 2 ? "planes+icp+terms" : ws::method_name(method);
    SCOPED_TRACE(name);
    ws::RegistrationOptions opt;
    opt.method = method;
    opt.plane_terms = variant == 2;
    const ws::SequenceResult s = ws::register_sequence(l->base, opt);
    const auto err = ws::compare_trajectories(test::trajectory(*l, s), l->truth);
    ASSERT_TRUE(err) << err.error().message;
    std::printf("seed %2d %-16s: RPE rmse %.4f m %.4f deg, max %.4f m %.4f deg; ATE rmse %.4f m\n", GetParam(),
                name.c_str(), err->rpe_trans_rmse_m, err->rpe_rot_rmse_deg, err->rpe_trans_max_m,
                err->rpe_rot_max_deg, err->ate_rmse_m);
    const std::string key = variant == 0 ? "planes" : variant == 1 ? "planes_icp" : "planes_icp_terms";
    RecordProperty(key + "_rpe_max_deg", std::to_string(err->rpe_rot_max_deg));
    RecordProperty(key + "_rpe_max_m", std::to_string(err->rpe_trans_max_m));
    RecordProperty(key + "_ate_m", std::to_string(err->ate_rmse_m));
    EXPECT_EQ(err->matched, static_cast<int>(l->base.size()));
    // docs/registration.md, "Corridor loop": worst pair over the seeds 2.0 cm and 0.14
    // degree with planes, 1.0 cm and 0.13 degree with planes+icp (0.9 cm and 0.10 degree
    // with the plane terms); ATE at most 3.5 cm, 2.0 cm (1.6 cm). Bounds: the aim of 2 cm /
    // 0.3 degree per pair for planes+icp, twice the measured worst for planes, and the 5 cm
    // ATE aim.
    if (method == ws::RegistrationMethod::kPlanes) {
      EXPECT_LT(err->rpe_trans_max_m, 0.04);
      EXPECT_LT(err->rpe_rot_max_deg, 0.3);
    } else {
      EXPECT_LT(err->rpe_trans_max_m, 0.02);
      EXPECT_LT(err->rpe_rot_max_deg, 0.3);
    }
    EXPECT_LT(err->ate_rmse_m, 0.05);
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, CorridorSeeds, ::testing::Range(1, 9));

}  // namespace
}  // namespace lasercam

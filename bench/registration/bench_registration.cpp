// Registration benchmark, one binary, one run: lasercam's planes, planes+icp and icp beside
// PCL's ICP and GICP on the same pairs: the small_gicp pair (reference transform), the PCL
// room scans (no reference: inlier RMSE and overlap), and synthetic 80,000-point organised
// sweep pairs with known motion. Prints time per pair (median of --repeat runs), error against
// the truth, and the time ratios to PCL's GICP.
//
//   bench_registration [--repeat N] [--check]
// --check: one run each, exits 1 unless planes+icp meets the accuracy bounds (small_gicp
// within 5 cm / 1 deg, the synthetic pairs within 2 cm / 0.3 deg). No time is checked.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "../../tests/registration/synthetic_scene.hpp"
#include "lasercam/transform.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/registration.hpp"
#include "pcl_baselines.hpp"

namespace {

using namespace lasercam;

struct Pair {
  std::string name;
  ws::Cloud source, target;
  std::optional<Eigen::Isometry3d> truth;
  double trans_tol_m = 0.0, rot_tol_deg = 0.0;  // --check bounds for planes+icp
};

struct Outcome {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  double seconds = 0.0;
  bool converged = false;
};

const char* kShared = LASERCAM_SHARED_DATA_DIR;

std::vector<Pair> load_pairs() {
  std::vector<Pair> pairs;
  const std::string sg = std::string(kShared) + "/small-gicp-pair";
  if (std::filesystem::exists(sg + "/source.ply")) {
    auto s = ws::read_cloud(sg + "/source.ply");
    auto t = ws::read_cloud(sg + "/target.ply");
    std::ifstream f(sg + "/T_target_source.txt");
    double m[16];
    bool ok = static_cast<bool>(s) && static_cast<bool>(t);
    for (double& v : m) ok = ok && static_cast<bool>(f >> v);
    if (ok) pairs.push_back({"small_gicp", std::move(*s), std::move(*t), transform_from_row_major(m), 0.05, 1.0});
    else std::printf("small_gicp pair: unreadable, skipped\n");
  } else {
    std::printf("small_gicp pair: not found in %s, skipped\n", kShared);
  }
  const std::string pr = std::string(kShared) + "/pcl-room-scans";
  if (std::filesystem::exists(pr + "/room_scan1.pcd")) {
    auto t = ws::read_cloud(pr + "/room_scan1.pcd");
    auto s = ws::read_cloud(pr + "/room_scan2.pcd");
    if (s && t) pairs.push_back({"pcl_room", std::move(*s), std::move(*t), std::nullopt, 0, 0});
  } else {
    std::printf("pcl room scans: not found, skipped\n");
  }
  // Synthetic organised sweeps of ~80,000 points (361 beams x 223 tilt steps).
  const auto scene = test::room();
  test::Scanner sc;
  sc.el_min_deg = -45.0;
  sc.el_max_deg = 43.8;
  sc.el_step_deg = 0.4;
  const Eigen::Isometry3d T_w_a = test::pose(0, 0, 1, 0, 0, 0);
  for (const auto& [name, T_a_b] :
       {std::pair<std::string, Eigen::Isometry3d>{"synth80k_0.3m_3deg", test::pose(0.3, 0.1, 0, 0, 0, 3)},
        std::pair<std::string, Eigen::Isometry3d>{"synth80k_2m_15deg", test::pose(1.8, -0.8, 0, 0, 0, 15)}}) {
    sc.seed = 11;
    ws::Cloud a = test::sweep(scene, T_w_a, sc);
    sc.seed = 12;
    ws::Cloud b = test::sweep(scene, T_w_a * T_a_b, sc);
    pairs.push_back({name, std::move(b), std::move(a), T_a_b, 0.02, 0.3});
  }
  return pairs;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 3;
  bool check = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--check")) check = true;
    else if (!std::strcmp(argv[i], "--repeat") && i + 1 < argc) repeat = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: %s [--repeat N] [--check]\n", argv[0]);
      return 2;
    }
  }
  if (check) repeat = 1;
  const std::vector<Pair> pairs = load_pairs();

  struct Method {
    std::string name;
    std::function<Outcome(const Pair&)> run;
  };
  auto ours = [](ws::RegistrationMethod m) {
    return [m](const Pair& p) {
      ws::RegistrationOptions o;
      o.method = m;
      o.measure = false;  // measured below, the same way for every method
      const auto t0 = std::chrono::steady_clock::now();
      const ws::RegistrationResult r = ws::register_pair(p.source, p.target, std::nullopt, o);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return Outcome{r.T_target_source, s, r.converged};
    };
  };
  const double pcl_voxel = 0.1, pcl_corr = 1.0;
  const std::vector<Method> methods = {
      {"planes", ours(ws::RegistrationMethod::kPlanes)},
      {"planes+icp", ours(ws::RegistrationMethod::kPlanesIcp)},
      {"icp", ours(ws::RegistrationMethod::kIcp)},
      {"pcl_icp", [&](const Pair& p) {
         const auto r = bench::pcl_icp(p.source, p.target, pcl_voxel, pcl_corr);
         return Outcome{r.T_target_source, r.seconds, r.converged};
       }},
      {"pcl_gicp", [&](const Pair& p) {
         const auto r = bench::pcl_gicp(p.source, p.target, pcl_voxel, pcl_corr);
         return Outcome{r.T_target_source, r.seconds, r.converged};
       }},
  };

  std::printf("registration benchmark: median of %d run(s) per method and pair; all from the identity, "
              "no prior; PCL on %.2f m voxel-downsampled clouds, max correspondence %.1f m\n",
              repeat, pcl_voxel, pcl_corr);
  std::printf("%-20s %-11s %8s %9s %9s %9s %8s %9s\n", "pair", "method", "points", "ms", "err_m",
              "err_deg", "overlap", "rmse_m");
  int failures = 0;
  for (const Pair& p : pairs) {
    // A common yardstick for every method's result: exact nearest neighbours, 0.1 m.
    const ws::IcpTarget exact(p.target, {}, 0.1, 0.0);
    {
      const auto t0 = std::chrono::steady_clock::now();
      const ws::PlaneExtraction ex = ws::extract_planes(p.target);
      const double te = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("%-20s (plane extraction of the target: %zu patches, %.1f ms, %s)\n", p.name.c_str(),
                  ex.patches.size(), 1e3 * te, ex.organised ? "grid" : "voxels");
    }
    double t_gicp = 0.0, t_pi = 0.0;
    for (const Method& m : methods) {
      std::vector<double> times;
      Outcome o;
      for (int k = 0; k < repeat; ++k) {
        o = m.run(p);
        times.push_back(o.seconds);
      }
      const double ms = 1e3 * median(times);
      ws::RegistrationResult meas;
      ws::measure_alignment(p.source, exact, o.T, 0.1, meas);
      double et = -1, er = -1;
      if (p.truth) {
        et = test::trans_err_m(o.T, *p.truth);
        er = test::rot_err_deg(o.T, *p.truth);
      }
      std::printf("%-20s %-11s %8zu %9.1f %9.4f %9.4f %8.3f %9.4f%s\n", p.name.c_str(), m.name.c_str(),
                  p.source.size(), ms, et, er, meas.overlap, meas.inlier_rmse_m,
                  o.converged ? "" : "  (not converged)");
      if (m.name == "pcl_gicp") t_gicp = ms;
      if (m.name == "planes+icp") {
        t_pi = ms;
        if (check && p.truth && (et > p.trans_tol_m || er > p.rot_tol_deg || !o.converged)) {
          std::printf("CHECK FAILED: %s planes+icp %.4f m %.4f deg, bounds %.3f m %.2f deg\n",
                      p.name.c_str(), et, er, p.trans_tol_m, p.rot_tol_deg);
          ++failures;
        }
        if (check && !p.truth && (meas.overlap < 0.5 || meas.inlier_rmse_m > 0.05)) {
          std::printf("CHECK FAILED: %s planes+icp overlap %.3f rmse %.4f\n", p.name.c_str(),
                      meas.overlap, meas.inlier_rmse_m);
          ++failures;
        }
      }
    }
    if (t_pi > 0.0)
      std::printf("%-20s ratio: pcl_gicp / planes+icp time = %.1fx\n", p.name.c_str(), t_gicp / t_pi);
  }
  if (check) std::printf(failures == 0 ? "accuracy check: ok\n" : "accuracy check: %d failure(s)\n", failures);
  return failures == 0 ? 0 : 1;
}

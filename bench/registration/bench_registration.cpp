// Registration benchmark, one binary, one run: lasercam's planes, planes+icp and icp beside
// PCL's ICP and GICP on the same pairs: the small_gicp pair (reference transform), the PCL
// room scans (no reference: inlier RMSE and overlap), and synthetic 80,000-point organised
// sweep pairs with known motion. Prints time per pair (median of --repeat runs), error against
// the truth, and the time ratios to PCL's GICP.
//
// Two blocks per pair:
//  - as used: ours on all cores with their own downsampling (source: one point per 0.1 m
//    voxel, at most 8,000; target: cell / 4), PCL on one thread (PCL 1.13's ICP and GICP are
//    single-threaded) on every point pcl::VoxelGrid (0.1 m) keeps;
//  - equal terms ("1core"): the process pinned to one CPU, ICP on one thread, and both sides
//    given the same points, those pcl::VoxelGrid keeps (ours without the 8,000 cap or any
//    further downsampling; PCL without downsampling again), timed from those clouds.
//
//   bench_registration [--repeat N] [--check]
// --check: one run each, exits 1 unless planes+icp (as used) meets the accuracy bounds
// (small_gicp within 5 cm / 1 deg, the synthetic pairs within 2 cm / 0.3 deg). No time is
// checked. Without the shared real data (small_gicp pair, PCL room scans) the synthetic pairs
// are still checked, and the run then exits 77 (ctest: skipped) saying what was missing.
#include <sched.h>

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

// What of the shared real data was not found (empty when all was).
std::vector<std::string> missing_shared;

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
    else {
      std::printf("small_gicp pair: unreadable, skipped\n");
      missing_shared.push_back("small_gicp pair unreadable in " + sg);
    }
  } else {
    std::printf("small_gicp pair: not found in %s, skipped\n", kShared);
    missing_shared.push_back("small_gicp pair not found in '" + std::string(kShared) + "'");
  }
  const std::string pr = std::string(kShared) + "/pcl-room-scans";
  if (std::filesystem::exists(pr + "/room_scan1.pcd")) {
    auto t = ws::read_cloud(pr + "/room_scan1.pcd");
    auto s = ws::read_cloud(pr + "/room_scan2.pcd");
    if (s && t) pairs.push_back({"pcl_room", std::move(*s), std::move(*t), std::nullopt, 0, 0});
    else missing_shared.push_back("PCL room scans unreadable in " + pr);
  } else {
    std::printf("pcl room scans: not found, skipped\n");
    missing_shared.push_back("PCL room scans not found in '" + std::string(kShared) + "'");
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

// Pins the process to the CPU it runs on for its lifetime, then restores the old affinity,
// so that every thread of both sides shares one core.
class OneCpu {
 public:
  OneCpu() {
    ok_ = sched_getaffinity(0, sizeof(saved_), &saved_) == 0;
    const int cpu = sched_getcpu();
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(cpu < 0 ? 0 : cpu, &one);
    ok_ = ok_ && sched_setaffinity(0, sizeof(one), &one) == 0;
  }
  ~OneCpu() {
    if (ok_) sched_setaffinity(0, sizeof(saved_), &saved_);
  }
  OneCpu(const OneCpu&) = delete;
  OneCpu& operator=(const OneCpu&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  cpu_set_t saved_{};
  bool ok_ = false;
};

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
  // `equal`: the equal-terms block (one ICP thread; every given point, no cap).
  auto ours = [](ws::RegistrationMethod m, bool equal = false) {
    return [m, equal](const Pair& p) {
      ws::RegistrationOptions o;
      o.method = m;
      o.measure = false;  // measured below, the same way for every method
      if (equal) {
        o.icp.threads = 1;
        o.icp.max_source_points = 0;
        o.icp.source_voxel_m = 0.0;
        o.icp.target_spacing_m = 0.0;
      }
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
  // Equal terms: the pair's clouds already voxelised by pcl::VoxelGrid, given to both sides.
  const std::vector<Method> equal_methods = {
      {"planes/1c", ours(ws::RegistrationMethod::kPlanes, true)},
      {"planes+icp/1c", ours(ws::RegistrationMethod::kPlanesIcp, true)},
      {"icp/1c", ours(ws::RegistrationMethod::kIcp, true)},
      {"pcl_icp/1c", [&](const Pair& p) {
         const auto r = bench::pcl_icp(p.source, p.target, 0.0, pcl_corr);
         return Outcome{r.T_target_source, r.seconds, r.converged};
       }},
      {"pcl_gicp/1c", [&](const Pair& p) {
         const auto r = bench::pcl_gicp(p.source, p.target, 0.0, pcl_corr);
         return Outcome{r.T_target_source, r.seconds, r.converged};
       }},
  };

  std::printf("registration benchmark: median of %d run(s) per method and pair; all from the identity, "
              "no prior; PCL on %.2f m voxel-downsampled clouds, max correspondence %.1f m\n",
              repeat, pcl_voxel, pcl_corr);
  std::printf("/1c rows: equal terms, one CPU, one ICP thread, both sides on the same %.2f m "
              "pcl::VoxelGrid points (points = source points given)\n", pcl_voxel);
  std::printf("%-20s %-13s %8s %9s %9s %9s %8s %9s\n", "pair", "method", "points", "ms", "err_m",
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
    // Median time of `repeat` runs; the result measured against the full target.
    struct Row {
      Outcome o;
      double ms = 0, et = -1, er = -1;
      ws::RegistrationResult meas;
    };
    auto run_method = [&](const Method& m, const Pair& given) {
      Row row;
      std::vector<double> times;
      for (int k = 0; k < repeat; ++k) {
        row.o = m.run(given);
        times.push_back(row.o.seconds);
      }
      row.ms = 1e3 * median(times);
      ws::measure_alignment(p.source, exact, row.o.T, 0.1, row.meas);
      if (p.truth) {
        row.et = test::trans_err_m(row.o.T, *p.truth);
        row.er = test::rot_err_deg(row.o.T, *p.truth);
      }
      std::printf("%-20s %-13s %8zu %9.1f %9.4f %9.4f %8.3f %9.4f%s\n", p.name.c_str(),
                  m.name.c_str(), given.source.size(), row.ms, row.et, row.er, row.meas.overlap,
                  row.meas.inlier_rmse_m, row.o.converged ? "" : "  (not converged)");
      return row;
    };
    double t_gicp = 0.0, t_pi = 0.0;
    for (const Method& m : methods) {
      const Row row = run_method(m, p);
      const Outcome& o = row.o;
      const double ms = row.ms, et = row.et, er = row.er;
      const ws::RegistrationResult& meas = row.meas;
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
      std::printf("%-20s ratio: pcl_gicp / planes+icp time = %.1fx (ours on all cores)\n",
                  p.name.c_str(), t_gicp / t_pi);
    if (check) continue;  // accuracy only: the equal-terms block is timing
    Pair same{p.name, bench::pcl_voxelise(p.source, pcl_voxel), bench::pcl_voxelise(p.target, pcl_voxel),
              p.truth, p.trans_tol_m, p.rot_tol_deg};
    const OneCpu pin;
    if (!pin.ok()) std::printf("%-20s (could not pin to one CPU: the /1c rows use all cores)\n", p.name.c_str());
    double t1_gicp = 0.0, t1_icp = 0.0, t1_pi = 0.0, t1_ours_icp = 0.0;
    for (const Method& m : equal_methods) {
      const double ms = run_method(m, same).ms;
      if (m.name == "pcl_gicp/1c") t1_gicp = ms;
      if (m.name == "pcl_icp/1c") t1_icp = ms;
      if (m.name == "planes+icp/1c") t1_pi = ms;
      if (m.name == "icp/1c") t1_ours_icp = ms;
    }
    if (t1_pi > 0.0 && t1_ours_icp > 0.0)
      std::printf("%-20s ratio at equal terms (1 core, same points): pcl_gicp / planes+icp = %.1fx, "
                  "pcl_icp / icp = %.1fx\n", p.name.c_str(), t1_gicp / t1_pi, t1_icp / t1_ours_icp);
  }
  if (check) std::printf(failures == 0 ? "accuracy check: ok\n" : "accuracy check: %d failure(s)\n", failures);
  if (failures != 0) return 1;
  if (check && !missing_shared.empty()) {
    std::printf("SKIPPED: the real pairs were not checked (");
    for (std::size_t i = 0; i < missing_shared.size(); ++i)
      std::printf("%s%s", i ? "; " : "", missing_shared[i].c_str());
    std::printf("); only the synthetic pairs passed. Set LASERCAM_SHARED_DATA_DIR.\n");
    return 77;
  }
  return 0;
}

// Registration benchmark, one binary, one run: lasercam's planes, planes+icp and icp beside
// PCL 1.13's ICP and GICP and small_gicp's GICP on the same pairs: the small_gicp pair
// (reference transform), the PCL room scans (no reference: inlier RMSE and overlap), and
// synthetic 80,000-point organised sweep pairs with known motion. Prints, per pair and
// method, the time per pair (min / median / max of --repeat runs), the error against the
// truth and the same yardstick for all (overlap and inlier RMSE, exact neighbours, 0.1 m),
// and the time ratios to ours in the same block. cpu_ms: the median CPU time of a run, every
// thread summed (on a shared machine, less sensitive to the load than the wall-clock time).
//
// Blocks: every method of a block gets the same input and the same number of threads.
//  - input "full": the pair's clouds as they are; each method does its own downsampling
//    inside its time (ours: source the centroid of each 0.1 m voxel, at most 8,000, target cell/4;
//    PCL: pcl::VoxelGrid 0.1 m on both; small_gicp: its voxel grid 0.1 m on both);
//  - input "same": both clouds already voxelised by pcl::VoxelGrid (0.1 m) outside the time,
//    and no method downsamples again (ours without the 8,000 cap).
//  - threads T (--threads, default 2,1): ours (normals and ICP) and small_gicp on T threads;
//    PCL's ICP and GICP are single-threaded in 1.13 and run in the T = 1 blocks only. A
//    T = 1 block pins the whole process (and the Python driver it starts) to one CPU.
// small_gicp runs in bench/registration/peers/gicp_pairs.py (the project's .venv, or
// --python), started once per pair and block on the block's clouds, written to a temporary
// folder; its import is not timed.
//
//   bench_registration [--repeat N] [--pcl-repeat N] [--threads 2,1] [--inputs full,same]
//                      [--pairs a,b] [--methods a,b] [--seeds K] [--no-pcl] [--no-small-gicp]
//                      [--python PATH] [--check]
// --seeds: K realisations of each synthetic pair's range noise (default 1; the others are
// named ..._noise2 to ..._noiseK), for accuracy figures that are not one draw's.
// --pairs: substrings of the pair names to run (small_gicp, pcl_room, synth80k_...);
// --methods: the methods to run, by name (planes, planes+icp, icp, small_gicp, pcl_icp, pcl_gicp).
// --check: one run each, exits 1 unless planes+icp (full input, all cores) meets the accuracy
// bounds (small_gicp within 5 cm / 1 deg, the synthetic pairs within 2 cm / 0.3 deg, the room
// scans overlap > 0.5). No time is checked and no peer is run. Without the shared real data
// (small_gicp pair, PCL room scans) the synthetic pairs are still checked, and the run then
// exits 77 (ctest: skipped) saying what was missing.
#include <sched.h>
#include <time.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <optional>
#include <sstream>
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

std::vector<Pair> load_pairs(int seeds) {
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
    // Realisation r of the range noise: seeds 11 and 12 for the first (the pair's plain
    // name), 11 + 100 (r - 1) and 12 + 100 (r - 1) for the others.
    for (int r = 1; r <= seeds; ++r) {
      sc.seed = static_cast<unsigned>(11 + 100 * (r - 1));
      ws::Cloud a = test::sweep(scene, T_w_a, sc);
      sc.seed = static_cast<unsigned>(12 + 100 * (r - 1));
      ws::Cloud b = test::sweep(scene, T_w_a * T_a_b, sc);
      pairs.push_back({r == 1 ? name : name + "_noise" + std::to_string(r), std::move(b),
                       std::move(a), T_a_b, 0.02, 0.3});
    }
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


namespace {

// One method's runs on one pair: the last run's result and every run's time.
struct Runs {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  bool converged = false;
  std::vector<double> seconds;
  std::vector<double> cpu_seconds;  // the process's CPU time in each run, every thread summed
};

double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Returns nothing (and says why in `why`) when the method cannot run here.
using Runner = std::function<std::optional<Runs>(const Pair&, int repeat, std::string& why)>;

struct Block {
  bool same = false;  // the same pcl::VoxelGrid points for every method
  int threads = 1;
  [[nodiscard]] std::string name() const {
    return std::string(same ? "same" : "full") + "/" + std::to_string(threads) + "t";
  }
};

Runs run_ours(ws::RegistrationMethod m, const Block& b, const Pair& p, int repeat) {
  ws::RegistrationOptions o;
  o.method = m;
  o.measure = false;  // measured afterwards, the same way for every method
  o.icp.threads = b.threads;
  o.planes.threads = b.threads;
  if (b.same) {
    o.icp.max_source_points = 0;
    o.icp.source_voxel_m = 0.0;
    o.icp.target_spacing_m = 0.0;
  }
  Runs r;
  for (int k = 0; k < repeat; ++k) {
    const double c0 = cpu_now();
    const auto t0 = std::chrono::steady_clock::now();
    const ws::RegistrationResult res = ws::register_pair(p.source, p.target, std::nullopt, o);
    r.seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    r.cpu_seconds.push_back(cpu_now() - c0);
    r.T = res.T_target_source;
    r.converged = res.converged;
  }
  return r;
}

bool write_xyz32(const std::string& path, const ws::Cloud& c) {
  std::ofstream f(path, std::ios::binary);
  for (const auto& p : c.xyz) {
    if (!p.allFinite()) continue;
    f.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  }
  return static_cast<bool>(f);
}

// small_gicp's GICP through gicp_pairs.py on this pair's clouds, b.threads threads.
struct SmallGicp {
  std::string python, script, dir;

  std::optional<Runs> operator()(const Block& b, const Pair& p, int repeat, std::string& why) const {
    if (access(python.c_str(), X_OK) != 0) {
      why = "no Python at " + python + " (run scripts/setup, or pass --python)";
      return std::nullopt;
    }
    const std::string src = dir + "/source.f32", tgt = dir + "/target.f32", man = dir + "/pairs.txt";
    if (!write_xyz32(src, p.source) || !write_xyz32(tgt, p.target)) {
      why = "cannot write the clouds into " + dir;
      return std::nullopt;
    }
    std::ofstream(man) << p.name << " source.f32 target.f32\n";
    const std::string cmd = "'" + python + "' '" + script + "' '" + man + "' --threads " +
                            std::to_string(b.threads) + " --repeat " + std::to_string(repeat) +
                            " --downsampling " + (b.same ? "0" : "0.1");
    FILE* pipe = popen(cmd.c_str(), "r");
    if (pipe == nullptr) {
      why = "cannot start " + cmd;
      return std::nullopt;
    }
    std::string out;
    char buf[4096];
    while (std::fgets(buf, sizeof buf, pipe) != nullptr) out += buf;
    const int rc = pclose(pipe);
    std::istringstream lines(out);
    for (std::string line; std::getline(lines, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream w(line);
      std::string name, secs, cpus;
      int conv = 0, iters = 0;
      long used = 0;
      double m[16];
      w >> name >> conv >> iters >> used >> secs >> cpus;
      for (double& v : m) w >> v;
      if (!w || name != p.name) break;
      Runs r;
      r.converged = conv != 0;
      r.T = transform_from_row_major(m);
      std::istringstream s(secs);
      for (std::string t; std::getline(s, t, ',');) r.seconds.push_back(std::stod(t));
      std::istringstream c(cpus);
      for (std::string t; std::getline(c, t, ',');) r.cpu_seconds.push_back(std::stod(t));
      return r;
    }
    why = "gicp_pairs.py exit " + std::to_string(rc) + ", no result line for " + p.name + ": " + cmd;
    return std::nullopt;
  }
};

struct Row {
  std::string method;
  bool ran = false;
  double ms_min = 0, ms_med = 0, ms_max = 0, cpu_ms_med = 0, et = -1, er = -1, overlap = 0, rmse = 0;
  bool converged = false;
};

void print_row(const Pair& p, const Block& b, std::size_t points, const Row& r) {
  std::printf("%-20s %-7s %-12s %7zu %8.1f %8.1f %8.1f %8.1f %8.4f %8.4f %7.3f %7.4f%s\n", p.name.c_str(),
              b.name().c_str(), r.method.c_str(), points, r.ms_min, r.ms_med, r.ms_max, r.cpu_ms_med, r.et, r.er,
              r.overlap, r.rmse, r.converged ? "" : "  (not converged)");
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string w; std::getline(in, w, ',');)
    if (!w.empty()) out.push_back(w);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  int repeat = 3, pcl_repeat = -1, seeds = 1;
  bool check = false, with_pcl = true, with_sg = true;
  std::vector<int> thread_counts{2, 1};
  std::vector<std::string> inputs{"full", "same"}, pair_filter, method_filter;
  std::string python;
  if (const char* e = std::getenv("LASERCAM_PYTHON")) python = e;
  if (python.empty()) python = std::string(LASERCAM_SOURCE_DIR) + "/.venv/bin/python";
  auto usage = [&] {
    std::fprintf(stderr,
                 "usage: %s [--repeat N] [--pcl-repeat N] [--threads 2,1] [--inputs full,same] "
                 "[--pairs a,b] [--methods a,b] [--seeds K] [--no-pcl] [--no-small-gicp] [--python "
                 "PATH] [--check]\n",
                 argv[0]);
    return 2;
  };
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--check") check = true;
    else if (a == "--no-pcl") with_pcl = false;
    else if (a == "--no-small-gicp") with_sg = false;
    else if (a == "--repeat" && has) repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--pcl-repeat" && has) pcl_repeat = std::max(1, std::atoi(argv[++i]));
    else if (a == "--seeds" && has)
      seeds = std::max(1, std::atoi(argv[++i]));
    else if (a == "--python" && has) python = argv[++i];
    else if (a == "--pairs" && has) pair_filter = split(argv[++i]);
    else if (a == "--methods" && has) method_filter = split(argv[++i]);
    else if (a == "--inputs" && has) {
      inputs = split(argv[++i]);
      for (const auto& s : inputs)
        if (s != "full" && s != "same") return usage();
    } else if (a == "--threads" && has) {
      thread_counts.clear();
      for (const auto& s : split(argv[++i])) thread_counts.push_back(std::atoi(s.c_str()));
      for (int t : thread_counts)
        if (t < 1) return usage();
    } else return usage();
  }
  if (check) repeat = 1;
  if (pcl_repeat < 0) pcl_repeat = repeat;
  std::vector<Pair> pairs = load_pairs(seeds);
  if (!pair_filter.empty())
    std::erase_if(pairs, [&](const Pair& p) {
      return std::none_of(pair_filter.begin(), pair_filter.end(),
                          [&](const std::string& f) { return p.name.find(f) != std::string::npos; });
    });

  if (check) {
    // Accuracy only: planes+icp on the full clouds, all cores, against the truth.
    int failures = 0;
    for (const Pair& p : pairs) {
      const Runs r = run_ours(ws::RegistrationMethod::kPlanesIcp, Block{false, 0}, p, 1);
      ws::RegistrationResult meas;
      ws::measure_alignment(p.source, ws::IcpTarget(p.target, {}, 0.1, 0.0), r.T, 0.1, meas);
      if (p.truth) {
        const double et = test::trans_err_m(r.T, *p.truth), er = test::rot_err_deg(r.T, *p.truth);
        std::printf("%-20s planes+icp %.4f m %.4f deg (bounds %.3f m %.2f deg)\n", p.name.c_str(), et,
                    er, p.trans_tol_m, p.rot_tol_deg);
        if (et > p.trans_tol_m || er > p.rot_tol_deg || !r.converged) {
          std::printf("CHECK FAILED: %s\n", p.name.c_str());
          ++failures;
        }
      } else {
        std::printf("%-20s planes+icp overlap %.3f rmse %.4f m (bounds > 0.5, <= 0.05)\n",
                    p.name.c_str(), meas.overlap, meas.inlier_rmse_m);
        if (meas.overlap < 0.5 || meas.inlier_rmse_m > 0.05) {
          std::printf("CHECK FAILED: %s\n", p.name.c_str());
          ++failures;
        }
      }
    }
    std::printf(failures == 0 ? "accuracy check: ok\n" : "accuracy check: %d failure(s)\n", failures);
    if (failures != 0) return 1;
    if (!missing_shared.empty()) {
      std::printf("SKIPPED: the real pairs were not checked (");
      for (std::size_t i = 0; i < missing_shared.size(); ++i)
        std::printf("%s%s", i ? "; " : "", missing_shared[i].c_str());
      std::printf("); only the synthetic pairs passed. Set LASERCAM_SHARED_DATA_DIR.\n");
      return 77;
    }
    return 0;
  }

  char tmpl[] = "/tmp/lasercam-bench-registration-XXXXXX";
  const char* tmp = mkdtemp(tmpl);
  if (tmp == nullptr) {
    std::perror("bench_registration: mkdtemp");
    return 1;
  }
  const SmallGicp small_gicp{python, std::string(LASERCAM_SOURCE_DIR) + "/bench/registration/peers/gicp_pairs.py", tmp};
  const double voxel = 0.1, corr = 1.0;

  std::vector<Block> blocks;
  for (const auto& in : inputs)
    for (int t : thread_counts) blocks.push_back({in == "same", t});

  // Every method of a block: name, runner.
  auto methods = [&](const Block& b) {
    std::vector<std::pair<std::string, Runner>> m;
    for (const auto& [name, meth] : {std::pair{"planes", ws::RegistrationMethod::kPlanes},
                                     std::pair{"planes+icp", ws::RegistrationMethod::kPlanesIcp},
                                     std::pair{"icp", ws::RegistrationMethod::kIcp}})
      m.emplace_back(name, [b, meth](const Pair& p, int n, std::string&) {
        return std::optional<Runs>(run_ours(meth, b, p, n));
      });
    if (with_sg)
      m.emplace_back("small_gicp", [b, &small_gicp](const Pair& p, int n, std::string& why) {
        return small_gicp(b, p, n, why);
      });
    if (with_pcl && b.threads == 1) {
      const double v = b.same ? 0.0 : voxel;
      for (const bool gicp : {false, true})
        m.emplace_back(gicp ? "pcl_gicp" : "pcl_icp", [v, gicp, corr, pcl_repeat](const Pair& p, int, std::string&) {
          Runs r;
          for (int k = 0; k < pcl_repeat; ++k) {
            const double c0 = cpu_now();
            const auto o = gicp ? bench::pcl_gicp(p.source, p.target, v, corr)
                                : bench::pcl_icp(p.source, p.target, v, corr);
            r.seconds.push_back(o.seconds);
            r.cpu_seconds.push_back(cpu_now() - c0);
            r.T = o.T_target_source;
            r.converged = o.converged;
          }
          return std::optional<Runs>(r);
        });
    }
    if (!method_filter.empty())
      std::erase_if(m, [&](const auto& e) {
        return std::find(method_filter.begin(), method_filter.end(), e.first) == method_filter.end();
      });
    return m;
  };

  std::printf("registration benchmark: min / median / max of %d run(s) per method, pair and block "
              "(PCL: %d); all from the identity, no prior; max correspondence %.1f m for PCL and small_gicp\n",
              repeat, pcl_repeat, corr);
  std::printf("blocks: full = the clouds as they are, each method downsampling inside its time; same = "
              "every method given the pcl::VoxelGrid %.2f m points, none downsampling again; Nt = N "
              "threads (1t: the process pinned to one CPU)\n", voxel);
  {
    double load[3] = {0, 0, 0};
    if (getloadavg(load, 3) == 3)
      std::printf("machine: %ld CPUs online, load average %.2f %.2f %.2f at the start\n",
                  sysconf(_SC_NPROCESSORS_ONLN), load[0], load[1], load[2]);
  }
  std::printf("%-20s %-7s %-12s %7s %8s %8s %8s %8s %8s %8s %7s %7s\n", "pair", "block", "method", "points",
              "ms_min", "ms_med", "ms_max", "cpu_ms", "err_m", "err_deg", "overlap", "rmse_m");
  struct Summary {
    std::string pair, block;
    std::map<std::string, Row> rows;
  };
  std::vector<Summary> summary;
  for (const Pair& full : pairs) {
    const ws::IcpTarget exact(full.target, {}, 0.1, 0.0);  // the common yardstick
    std::optional<Pair> same;
    for (const Block& b : blocks) {
      if (b.same && !same)
        same = Pair{full.name, bench::pcl_voxelise(full.source, voxel), bench::pcl_voxelise(full.target, voxel),
                    full.truth, full.trans_tol_m, full.rot_tol_deg};
      const Pair& given = b.same ? *same : full;
      std::optional<OneCpu> pin;
      if (b.threads == 1) {
        pin.emplace();
        if (!pin->ok()) std::printf("(could not pin to one CPU: the 1t block is not confined)\n");
      }
      Summary sum{full.name, b.name(), {}};
      for (const auto& [name, run] : methods(b)) {
        std::string why;
        const std::optional<Runs> runs = run(given, repeat, why);
        Row row;
        row.method = name;
        if (!runs || runs->seconds.empty()) {
          std::printf("%-20s %-7s %-12s not run: %s\n", full.name.c_str(), b.name().c_str(), name.c_str(),
                      why.c_str());
          sum.rows[name] = row;
          continue;
        }
        row.ran = true;
        row.converged = runs->converged;
        row.ms_min = 1e3 * *std::min_element(runs->seconds.begin(), runs->seconds.end());
        row.ms_med = 1e3 * median(runs->seconds);
        row.ms_max = 1e3 * *std::max_element(runs->seconds.begin(), runs->seconds.end());
        row.cpu_ms_med = 1e3 * median(runs->cpu_seconds);
        ws::RegistrationResult meas;
        ws::measure_alignment(full.source, exact, runs->T, 0.1, meas);
        row.overlap = meas.overlap;
        row.rmse = meas.inlier_rmse_m;
        if (full.truth) {
          row.et = test::trans_err_m(runs->T, *full.truth);
          row.er = test::rot_err_deg(runs->T, *full.truth);
        }
        print_row(full, b, given.source.size(), row);
        sum.rows[name] = row;
      }
      const Row& pi = sum.rows["planes+icp"];
      std::string ratios;
      for (const char* peer : {"small_gicp", "pcl_gicp", "pcl_icp"}) {
        const auto it = sum.rows.find(peer);
        if (it == sum.rows.end() || !it->second.ran || pi.ms_med <= 0) continue;
        char buf[96];
        std::snprintf(buf, sizeof buf, "%s%s %.2fx", ratios.empty() ? "" : ", ", peer, it->second.ms_med / pi.ms_med);
        ratios += buf;
      }
      if (!ratios.empty())
        std::printf("%-20s %-7s ratio, median time / planes+icp's: %s\n", full.name.c_str(), b.name().c_str(),
                    ratios.c_str());
      summary.push_back(std::move(sum));
    }
  }
  std::filesystem::remove_all(tmp);

  // One Markdown table: planes+icp beside small_gicp and PCL's GICP in every block.
  std::printf("\n| pair | block | planes+icp ms min / med / max | err cm / deg | small_gicp ms min / med / max "
              "| err cm / deg | small_gicp / ours | pcl_gicp ms med | err cm / deg | pcl_gicp / ours |\n");
  std::printf("| --- | --- | ---: | --- | ---: | --- | ---: | ---: | --- | ---: |\n");
  auto cell = [](const Row& r, bool times) {
    char buf[96];
    if (!r.ran) return std::string("n/a");
    if (times) std::snprintf(buf, sizeof buf, "%.1f / %.1f / %.1f", r.ms_min, r.ms_med, r.ms_max);
    else if (r.et >= 0) std::snprintf(buf, sizeof buf, "%.2f / %.3f", 100 * r.et, r.er);
    else std::snprintf(buf, sizeof buf, "overlap %.3f", r.overlap);
    return std::string(buf);
  };
  for (auto& s : summary) {
    const Row& pi = s.rows["planes+icp"];
    const Row& sg = s.rows["small_gicp"];
    const Row& pg = s.rows["pcl_gicp"];
    auto ratio = [&](const Row& r) {
      char buf[32];
      if (!r.ran || !pi.ran) return std::string("n/a");
      std::snprintf(buf, sizeof buf, "%.2fx", r.ms_med / pi.ms_med);
      return std::string(buf);
    };
    char pgm[32];
    std::snprintf(pgm, sizeof pgm, "%.1f", pg.ms_med);
    std::printf("| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", s.pair.c_str(), s.block.c_str(),
                cell(pi, true).c_str(), cell(pi, false).c_str(), cell(sg, true).c_str(), cell(sg, false).c_str(),
                ratio(sg).c_str(), pg.ran ? pgm : "n/a", cell(pg, false).c_str(), ratio(pg).c_str());
  }
  return 0;
}

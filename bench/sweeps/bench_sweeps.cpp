// Sweep assembly throughput (points per second, one core) on a synthetic sweep of the real
// LMS geometry (361 beams at 0.5 deg, interlaced), against a baseline in the same run that
// does the textbook computation per beam: binary-search the tilt, build T_base_arm(phi)
// from an angle-axis, and chain the full transforms. Also: without per-beam tilt, without
// the mixed-pixel filter. Prints one line per variant and the ratio to the baseline.
//   bench_sweeps [--seconds S]
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "lasercam/ws/sweeps.hpp"
#include "synthetic_log.hpp"

namespace {

using namespace lasercam;
using Clock = std::chrono::steady_clock;

// The baseline: the same points, computed the obvious way.
std::size_t baseline(const std::vector<const laser_scan_t*>& scans, const ws::TiltTrack& tilt,
                     const Rig& rig, double phi_ref, std::vector<Eigen::Vector3f>& out) {
  out.clear();
  const Isometry T_ref_base = rig.T_base_arm(phi_ref).inverse();
  for (const auto* s : scans) {
    for (int j = 0; j < s->nbeams; ++j) {
      const auto uj = static_cast<std::size_t>(j);
      if (s->code[uj] != 0 || !(s->range_m[uj] > 0.0f)) continue;
      const double t = static_cast<double>(s->utime) +
                       1e6 * ((j % s->interlace) * static_cast<double>(s->revolution_s) +
                              (j / s->interlace) * static_cast<double>(s->beam_dt_s));
      const double a = static_cast<double>(s->start_angle_rad) + j * static_cast<double>(s->angle_step_rad);
      const double r = s->range_m[uj];
      const Eigen::Vector3d p = T_ref_base * rig.T_base_arm(tilt.at(t)) * rig.T_arm_laser *
                                Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0);
      out.push_back(p.cast<float>());
    }
  }
  return out.size();
}

// This thread's CPU time: on a shared machine, wall time measures the neighbours too.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Points per second of CPU time (one core), and of wall time.
template <typename F>
std::pair<double, double> points_per_second(F&& f, double seconds, std::size_t& points_out) {
  std::size_t points = 0;
  int reps = 0;
  const auto start = Clock::now();
  const double cpu0 = thread_cpu_s();
  double elapsed = 0.0;
  do {
    points += f();
    ++reps;
    elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  } while (elapsed < seconds || reps < 3);
  points_out = points / static_cast<std::size_t>(reps);
  const double cpu = thread_cpu_s() - cpu0;
  return {static_cast<double>(points) / cpu, static_cast<double>(points) / elapsed};
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 2.0;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--seconds") == 0) seconds = std::stod(argv[i + 1]);
  }
  testing::SynthConfig cfg;
  cfg.rig = testing::make_rig();
  cfg.sweeps = 1;
  cfg.tilt_speed_rad_s = 0.1;  // a slow sweep: ~300 scans, ~108k points
  cfg.range_noise_m = 0.01;
  cfg.inject_mixed = true;
  const testing::SynthLog synth = make_synthetic(cfg);
  std::vector<const laser_scan_t*> scans;
  for (const auto& s : synth.scans) {
    if (s.sweep_id == 0) scans.push_back(&s);
  }
  const ws::TiltTrack tilt(synth.tilts);
  const Rig& rig = cfg.rig;
  const auto* image = &synth.images[0];
  const auto* msg = &synth.sweeps[0];

  auto run = [&](bool per_beam, bool mixed) {
    ws::SweepOptions opt;
    opt.per_beam_tilt = per_beam;
    opt.mixed.enabled = mixed;
    opt.keep_image_data = false;
    return [&, opt]() -> std::size_t {
      auto sw = ws::assemble_sweep(0, scans, msg, image, tilt, rig, opt);
      return sw ? sw->cloud.size() : 0;
    };
  };
  std::vector<Eigen::Vector3f> out;
  std::size_t n_base = 0, n_full = 0, n_mid = 0, n_nofilter = 0;
  const auto base = points_per_second(
      [&] { return baseline(scans, tilt, rig, image->tilt_rad, out); }, seconds, n_base);
  const auto full = points_per_second(run(true, true), seconds, n_full);
  const auto mid = points_per_second(run(false, true), seconds, n_mid);
  const auto nofilter = points_per_second(run(true, false), seconds, n_nofilter);

  std::printf("sweep: %zu scans x 361 beams; Mpoints per CPU-second of one core (wall in brackets)\n",
              scans.size());
  auto line = [&](const char* name, std::pair<double, double> v, std::size_t n) {
    std::printf("%-46s %7.2f (%6.2f) Mpoints/s  %6zu points  %.2fx baseline\n", name, v.first / 1e6,
                v.second / 1e6, n, v.first / base.first);
  };
  line("baseline (binary search, angle-axis per beam)", base, n_base);
  line("assemble_sweep (per-beam tilt, mixed filter)", full, n_full);
  line("assemble_sweep (mid-scan tilt, mixed filter)", mid, n_mid);
  line("assemble_sweep (per-beam tilt, no filter)", nofilter, n_nofilter);
  return 0;
}

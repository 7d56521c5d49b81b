// lasercam-sim: the robot without hardware. See docs/simulator.md.
//   lasercam-sim --scene FILE [--rig FILE] [--nominal-rig] --sick PATH --powercube PATH --camera PATH
//                [--truth DIR] [--save-frames DIR] [--fault SPEC]... [--duration S]
//   lasercam-sim render --scene FILE [--rig FILE] [--nominal-rig] --out DIR [--tilt DEG]... [--pose K]...
//                [--supersample N]
//   lasercam-sim record --scene FILE [--rig FILE] [--nominal-rig] --out LOG.lcmlog [--truth DIR] [--sweeps N]
//                [--tilt-speed DEG_S] [--tilt-accel DEG_S2] [--no-images] [--start-utime US]
// --rig FILE replaces the rig file the scene names; --nominal-rig makes the true robot exactly
// what its rig file's [rig] says (its [rig_error] ignored), for tests that isolate a stage.
#include <signal.h>
#include <sys/signalfd.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "lasercam/sim/beam_geometry.hpp"
#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/recorder.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/simulator.hpp"
#include "lasercam/sim/truth.hpp"

namespace {

constexpr const char* kUsage =
    "usage: lasercam-sim --scene FILE [--rig FILE] [--nominal-rig] --sick PATH --powercube PATH --camera PATH\n"
    "                    [--truth DIR] [--save-frames DIR] [--fault SPEC]... [--duration SECONDS]\n"
    "                    [--powercube-baud 9600|38400] [--powercube-id N]... [--sick-boot S]\n"
    "                    [--lenient-baud] [--lcm-url URL] [--quiet]\n"
    "       lasercam-sim render --scene FILE [--rig FILE] [--nominal-rig] --out DIR [--pose K]... [--tilt DEG]...\n"
    "                    [--supersample N] [--format png|jpg]\n"
    "       lasercam-sim record --scene FILE [--rig FILE] [--nominal-rig] --out LOG.lcmlog [--truth DIR]\n"
    "                    [--sweeps N] [--tilt-speed DEG_S] [--tilt-accel DEG_S2] [--no-images]\n"
    "                    [--start-utime US] [--quiet]\n"
    "--rig FILE: this rig file instead of the scene's; --nominal-rig (every mode): the true robot\n"
    "           is exactly its rig file's [rig] (its [rig_error] ignored: no mount, encoder,\n"
    "           backlash, lag, range-bias or camera-latency errors)\n"
    "faults: corrupt:DEV:RATE drop:DEV:RATE garbage:DEV:EVERY_S:BYTES vanish:DEV:AT_S:FOR_S\n"
    "        powercube-error:AT_S camera-stall:AT_S:FOR_S   (DEV = sick | powercube)\n";

int usage(const std::string& why) {
  std::fprintf(stderr, "lasercam-sim: %s\n%s", why.c_str(), kUsage);
  return 2;
}

// --scene, --rig and --nominal-rig, which every mode takes.
struct SceneArgs {
  std::string scene_path, rig_path;
  bool nominal = false;
  std::string error;  // set by take() on a bad value

  // Consumes argv[i] (and its value) when it is one of ours.
  bool take(const std::string& a, int& i, int argc, char** argv) {
    if (a == "--scene") {
      scene_path = i + 1 < argc ? argv[++i] : "";
    } else if (a == "--rig") {
      rig_path = i + 1 < argc ? argv[++i] : "";
      if (rig_path.empty()) error = "--rig needs a rig file";
    } else if (a == "--nominal-rig") {
      nominal = true;
    } else {
      return false;
    }
    return true;
  }
  // The scene; with --nominal-rig the true robot is its rig file's [rig] exactly.
  [[nodiscard]] lasercam::Result<lasercam::sim::Scene> load() const {
    auto scene = lasercam::sim::load_scene(scene_path, rig_path);
    if (scene && nominal) scene->rig_error = lasercam::sim::RigError{};
    return scene;
  }
};

bool number(const std::string& s, double* out) {
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && !s.empty();
}

int render_main(int argc, char** argv) {
  SceneArgs sa;
  std::string out_dir, format = "png";
  std::vector<int> poses;
  std::vector<double> tilts;
  int ss = 3;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    double v = 0;
    if (sa.take(a, i, argc, argv)) {
      if (!sa.error.empty()) return usage(sa.error);
    }
    else if (a == "--out") out_dir = value();
    else if (a == "--format") format = value();
    else if (a == "--pose" && number(value(), &v)) poses.push_back(static_cast<int>(v));
    else if (a == "--tilt" && number(value(), &v)) tilts.push_back(v);
    else if (a == "--supersample" && number(value(), &v) && v >= 1 && v <= 8) ss = static_cast<int>(v);
    else if (a == "-h" || a == "--help") { std::printf("%s", kUsage); return 0; }
    else return usage("render: bad argument '" + a + "'");
  }
  if (sa.scene_path.empty() || out_dir.empty()) return usage("render needs --scene and --out");
  if (format != "png" && format != "jpg") return usage("--format must be png or jpg");
  auto scene = sa.load();
  if (!scene) {
    std::fprintf(stderr, "lasercam-sim: %s\n", scene.error().message.c_str());
    return 3;
  }
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    std::fprintf(stderr, "lasercam-sim: %s: %s\n", out_dir.c_str(), ec.message().c_str());
    return 1;
  }
  if (poses.empty()) {
    for (int k = 0; k < static_cast<int>(scene->poses.size()); ++k) poses.push_back(k);
  }
  if (tilts.empty()) tilts.push_back(0.0);
  const lasercam::sim::RayCaster caster(*scene);
  const lasercam::sim::CameraRenderer renderer(*scene, caster, ss, 2);
  int n = 0;
  for (int k : poses) {
    if (k < 0 || k >= static_cast<int>(scene->poses.size())) return usage("--pose out of range");
    for (double tilt : tilts) {
      const auto& pose = scene->pose(k);
      // --tilt is the arm's true angle (the encoder would read it plus [rig_error]'s offsets).
      const lasercam::Isometry T_base_arm =
          lasercam::sim::arm_in_base(scene->rig.tilt_axis, lasercam::deg_to_rad(tilt));
      const lasercam::Isometry T =
          pose.T_world_base * T_base_arm * scene->camera.T_camera_arm.inverse();
      const auto img = renderer.render(T, pose.light, scene->seed * 7919u + static_cast<std::uint64_t>(n));
      char name[96];
      std::snprintf(name, sizeof name, "/pose%03d_tilt%+06.1f.%s", k, tilt, format.c_str());
      if (auto r = lasercam::sim::save_image(out_dir + name, img); !r) {
        std::fprintf(stderr, "lasercam-sim: %s\n", r.error().message.c_str());
        return 1;
      }
      ++n;
    }
  }
  if (auto r = lasercam::sim::write_rig_yaml(out_dir + "/rig.yaml", *scene); !r) {
    std::fprintf(stderr, "lasercam-sim: %s\n", r.error().message.c_str());
    return 1;
  }
  std::printf("lasercam-sim: rendered %d images to %s (with rig.yaml)\n", n, out_dir.c_str());
  return 0;
}

int record_main(int argc, char** argv) {
  SceneArgs sa;
  lasercam::sim::RecordOptions opt;
  bool quiet = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    auto value = [&]() -> std::string { return has_value ? argv[++i] : ""; };
    double v = 0;
    if (sa.take(a, i, argc, argv)) {
      if (!sa.error.empty()) return usage(sa.error);
    }
    else if (a == "--out") opt.log_path = value();
    else if (a == "--truth") opt.truth_dir = value();
    else if (a == "--no-images") opt.images = false;
    else if (a == "--quiet") quiet = true;
    else if (a == "--sweeps") {
      if (!number(value(), &v) || v < 1 || v > 100000 || v != std::floor(v)) {
        return usage("record: --sweeps needs a whole number of sweeps >= 1");
      }
      opt.sweeps = static_cast<int>(v);
    } else if (a == "--tilt-speed") {
      if (!number(value(), &v) || !(v > 0) || v > 200) return usage("record: --tilt-speed needs degrees per second in (0, 200]");
      opt.tilt_speed_rad_s = lasercam::deg_to_rad(v);
    } else if (a == "--tilt-accel") {
      if (!number(value(), &v) || !(v > 0) || v > 2000) return usage("record: --tilt-accel needs degrees per second squared in (0, 2000]");
      opt.tilt_accel_rad_s2 = lasercam::deg_to_rad(v);
    } else if (a == "--start-utime") {
      if (!number(value(), &v) || !(v > 0) || v > 9e15 || v != std::floor(v)) {
        return usage("record: --start-utime needs microseconds since the epoch");
      }
      opt.start_utime = static_cast<std::int64_t>(v);
    } else if (a == "-h" || a == "--help") {
      std::printf("%s", kUsage);
      return 0;
    } else {
      return usage("record: bad argument '" + a + "'");
    }
  }
  if (sa.scene_path.empty() || opt.log_path.empty()) return usage("record needs --scene and --out");
  auto scene = sa.load();
  if (!scene) {
    std::fprintf(stderr, "lasercam-sim: %s\n", scene.error().message.c_str());
    return 3;
  }
  auto r = lasercam::sim::record_offline(*scene, opt);
  if (!r) {
    std::fprintf(stderr, "lasercam-sim: %s\n", r.error().message.c_str());
    return 1;
  }
  if (!quiet) {
    std::printf("lasercam-sim: recorded %d sweeps, %.1f s of daemon time, %lld bytes to %s\n",
                r->sweeps, r->duration_s, static_cast<long long>(r->log_bytes), opt.log_path.c_str());
    for (const auto& [ch, n] : r->messages) std::printf("  %-18s %lld\n", ch.c_str(), static_cast<long long>(n));
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 2 && std::string(argv[1]) == "render") return render_main(argc, argv);
  if (argc >= 2 && std::string(argv[1]) == "record") return record_main(argc, argv);
  SceneArgs sa;
  lasercam::sim::SimOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    double v = 0;
    if (sa.take(a, i, argc, argv)) {
      if (!sa.error.empty()) return usage(sa.error);
    }
    else if (a == "--sick") opt.sick_path = value();
    else if (a == "--powercube") opt.powercube_path = value();
    else if (a == "--camera") opt.camera_path = value();
    else if (a == "--truth") opt.truth_dir = value();
    else if (a == "--save-frames") opt.save_frames_dir = value();
    else if (a == "--lenient-baud") opt.strict_baud = false;
    else if (a == "--lcm-url") opt.lcm_url = value();
    else if (a == "--quiet") opt.quiet = true;
    else if (a == "--duration") {
      if (!number(value(), &v) || v <= 0) return usage("--duration needs positive seconds");
      opt.duration_s = v;
    } else if (a == "--powercube-baud") {
      if (!number(value(), &v) || (v != 9600 && v != 38400)) return usage("--powercube-baud: 9600 or 38400");
      opt.powercube_baud = static_cast<int>(v);
    } else if (a == "--powercube-id") {
      if (!number(value(), &v) || v < 1 || v > 31) return usage("--powercube-id: 1..31");
      static bool first = true;
      if (first) opt.powercube_ids.clear();
      first = false;
      opt.powercube_ids.push_back(static_cast<int>(v));
    } else if (a == "--sick-boot") {
      if (!number(value(), &v) || v < 0 || v > 60) return usage("--sick-boot: 0..60 seconds");
      opt.sick_boot_s = v;
    } else if (a == "--fault") {
      auto f = lasercam::sim::parse_fault(value());
      if (!f) return usage(f.error().message);
      opt.faults.push_back(*f);
    } else if (a == "-h" || a == "--help") {
      std::printf("%s", kUsage);
      return 0;
    } else {
      return usage("unknown argument '" + a + "'");
    }
  }
  if (sa.scene_path.empty() || opt.sick_path.empty() || opt.powercube_path.empty() ||
      opt.camera_path.empty()) {
    return usage("--scene, --sick, --powercube and --camera are required");
  }
  auto scene = sa.load();
  if (!scene) {
    std::fprintf(stderr, "lasercam-sim: %s\n", scene.error().message.c_str());
    return 3;
  }
  // Signals arrive on a signalfd polled by the loop (blocked before any thread starts).
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGHUP);
  pthread_sigmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  opt.signal_fd = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  lasercam::sim::Simulator sim(*scene, opt);
  auto r = sim.run();
  if (!r) {
    std::fprintf(stderr, "lasercam-sim: %s\n", r.error().message.c_str());
    return 1;
  }
  return 0;
}

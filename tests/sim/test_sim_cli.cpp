// lasercam-sim as a process: the ready line, the links, a clean exit; errors and exit codes.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "lasercam/odometry_t.hpp"

namespace {
const std::string kSim = LASERCAM_SIM_EXE;
const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";

struct Outcome {
  int code = -1;
  std::string out;
};
Outcome run(const std::string& args) {
  Outcome r;
  FILE* p = ::popen((kSim + " " + args + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}
}  // namespace

TEST(SimCli, ReadyLinksAndCleanExit) {
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-simcli-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string d = dir.string();
  const Outcome r = run("--scene " + kScenes + "/calibration-room.toml --sick " + d + "/sick --powercube " + d +
                    "/pc --camera " + d + "/cam.sock --truth " + d + "/truth --duration 1 --quiet");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("ready"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(dir / "sick")));
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(dir / "pc")));
  EXPECT_FALSE(std::filesystem::exists(dir / "cam.sock"));
  for (const char* f : {"rig.yaml", "poses.tum", "scans.csv", "sweeps.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "truth" / f)) << f;
  }
  std::ifstream rig(dir / "truth" / "rig.yaml");
  const std::string text((std::istreambuf_iterator<char>(rig)), std::istreambuf_iterator<char>());
  for (const char* key : {"camera_matrix", "distortion_coefficients", "image_width", "image_height",
                          "T_camera_arm", "T_arm_laser", "tilt_axis"}) {
    EXPECT_NE(text.find(key), std::string::npos) << key;
  }
  // A regular file where a link should go is never replaced.
  std::ofstream(dir / "taken") << "x";
  const Outcome taken = run("--scene " + kScenes + "/calibration-room.toml --sick " + d + "/taken --powercube " + d +
                        "/pc --camera " + d + "/cam.sock --duration 1 --quiet");
  EXPECT_EQ(taken.code, 1) << taken.out;
  EXPECT_NE(taken.out.find("not a symlink"), std::string::npos) << taken.out;
  std::filesystem::remove_all(dir);
}

TEST(SimCli, ErrorsAndExitCodes) {
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-simcli-bad-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::filesystem::copy_file(kScenes + "/robot.toml", dir / "robot.toml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir / "bad.toml") << "rig = \"robot.toml\"\n[[pose]]\ntranslation = [0, 0]\n";
  const std::string d = dir.string();
  Outcome r = run("--scene " + d + "/bad.toml --sick " + d + "/s --powercube " + d + "/p --camera " + d + "/c");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("bad.toml:3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("translation"), std::string::npos) << r.out;
  r = run("--scene x.toml --sick a --powercube b --camera c --fault melt:sick:1");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("melt"), std::string::npos) << r.out;
  r = run("--scene x.toml");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("render --scene " + kScenes + "/occlusion.toml --out " + d + "/frames --supersample 1 --tilt 5");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "pose000_tilt+005.0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "pose001_tilt+005.0.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "rig.yaml"));
  std::filesystem::remove_all(dir);
}

// The real-time simulator publishes ODOMETRY on --lcm-url when the scene has [odometry] (here
// LCM's file provider, which writes what is published to a log), and odometry.tum says what.
TEST(SimCli, RealTimeOdometryOverLcm) {
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-simcli-odo-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string d = dir.string();
  const std::string log = d + "/odo.lcmlog";
  const Outcome r = run("--scene " + kScenes + "/loop.toml --sick " + d + "/sick --powercube " + d + "/pc --camera " +
                        d + "/cam.sock --truth " + d + "/truth --duration 1.5 --quiet --lcm-url 'file://" + log +
                        "?mode=w'");
  ASSERT_EQ(r.code, 0) << r.out;
  int odometry = 0, other = 0;
  std::int64_t first = 0, last = 0;
  {
    lcm::LogFile f(log, "r");
    ASSERT_TRUE(f.good());
    while (const lcm::LogEvent* e = f.readNextEvent()) {
      if (e->channel != "ODOMETRY") {
        ++other;
        continue;
      }
      lasercam::odometry_t m;
      ASSERT_EQ(m.decode(e->data, 0, e->datalen), e->datalen);
      EXPECT_EQ(m.seq, odometry);
      EXPECT_EQ(m.frame, "odom");
      if (odometry == 0) first = m.utime;
      last = m.utime;
      ++odometry;
    }
  }
  EXPECT_EQ(other, 0);
  EXPECT_GE(odometry, 13);  // 10 Hz for 1.5 s
  EXPECT_LE(odometry, 17);
  EXPECT_NEAR(static_cast<double>(last - first), (odometry - 1) * 1e5, 1.0);
  std::ifstream tum(dir / "truth" / "odometry.tum");
  int rows = 0;
  for (std::string line; std::getline(tum, line);) rows += !line.empty() && line[0] != '#';
  EXPECT_EQ(rows, odometry);
  std::filesystem::remove_all(dir);
}

TEST(SimCli, RecordWritesALogAndRejectsBadArguments) {
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-simcli-rec-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string d = dir.string();
  Outcome r = run("record --scene " + kScenes + "/long-corridor.toml --out " + d + "/c.lcmlog --truth " + d +
                  "/truth --sweeps 1 --no-images --tilt-speed 40");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("recorded 1 sweeps"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("LASER_SCAN"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("CAMERA_IMAGE"), std::string::npos) << r.out;
  EXPECT_GT(std::filesystem::file_size(dir / "c.lcmlog"), 10000u);
  for (const char* f : {"rig.yaml", "poses.tum", "scans.csv", "sweeps.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / "truth" / f)) << f;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "truth" / "odometry.tum")) << "long-corridor has no [odometry]";
  r = run("record --scene " + kScenes + "/loop.toml");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--out"), std::string::npos) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out " + d + "/x.lcmlog --sweeps 0");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out " + d + "/x.lcmlog --tilt-speed fast");
  EXPECT_EQ(r.code, 2) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out " + d + "/x.lcmlog --tilt-speed 150");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("max_velocity"), std::string::npos) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out " + d + "/x.lcmlog --tilt-accel 1000");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("max_acceleration"), std::string::npos) << r.out;
  r = run("record --scene " + d + "/missing.toml --out " + d + "/x.lcmlog");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("missing.toml"), std::string::npos) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out /proc/lasercam/x.lcmlog --sweeps 1 --no-images");
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_NE(r.out.find("/proc/lasercam/x.lcmlog"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

// The scenes' robot.toml has errors (its [rig_error]): the truth's rig.yaml holds them and
// rig.toml is the true rig. --nominal-rig drops them in every mode, and --rig FILE replaces
// the scene's rig file in every mode; a missing rig file is a scene error naming it.
TEST(SimCli, RigOptionReplacesTheScenesRigFile) {
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-simcli-rig-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string d = dir.string();
  auto slurp = [](const std::filesystem::path& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  Outcome r = run("record --scene " + kScenes + "/long-corridor.toml --out " + d +
                  "/c.lcmlog --truth " + d + "/truth --sweeps 1 --no-images --quiet");
  EXPECT_EQ(r.code, 0) << r.out;
  std::string yaml = slurp(dir / "truth" / "rig.yaml");
  EXPECT_NE(yaml.find("T_arm_laser_nominal"), std::string::npos) << yaml;
  EXPECT_NE(yaml.find("encoder_zero_rad: 4.36"), std::string::npos) << yaml;
  // The true rig as a rig file: the encoder zero (0.25 deg) and backlash (0.1 deg).
  const std::string toml = slurp(dir / "truth" / "rig.toml");
  EXPECT_NE(toml.find("encoder_offset_deg = 0.25"), std::string::npos) << toml;
  EXPECT_NE(toml.find("backlash_deg = 0.1"), std::string::npos) << toml;
  r = run("render --scene " + kScenes + "/occlusion.toml --out " + d + "/frames --supersample 1 --pose 0");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(slurp(dir / "frames" / "rig.yaml").find("camera_latency_s: 1.2"), std::string::npos);
  // --nominal-rig: no errors, in either mode.
  r = run("render --scene " + kScenes + "/occlusion.toml --nominal-rig --out " + d + "/nominal --supersample 1 --pose 0");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(slurp(dir / "nominal" / "rig.yaml").find("following_lag_s: 0."), std::string::npos);
  r = run("record --scene " + kScenes + "/long-corridor.toml --nominal-rig --out " + d +
          "/n.lcmlog --truth " + d + "/ntruth --sweeps 1 --no-images --quiet");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(slurp(dir / "ntruth" / "rig.yaml").find("encoder_zero_rad: 0."), std::string::npos);
  EXPECT_NE(slurp(dir / "ntruth" / "rig.toml").find("encoder_offset_deg = 0\n"), std::string::npos);
  // --rig: another rig file (robot.toml without its [rig_error]).
  const std::string robot = slurp(kScenes + "/robot.toml");
  std::ofstream(dir / "plain.toml") << robot.substr(0, robot.find("\n[rig_error]")) << "\n";
  r = run("render --scene " + kScenes + "/occlusion.toml --rig " + d + "/plain.toml --out " + d +
          "/plain --supersample 1 --pose 0");
  EXPECT_EQ(r.code, 0) << r.out;
  EXPECT_NE(slurp(dir / "plain" / "rig.yaml").find("camera_latency_s: 0."), std::string::npos);
  r = run("record --scene " + kScenes + "/loop.toml --rig " + d + "/no-such-rig.toml --out " + d + "/x.lcmlog");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("no-such-rig.toml"), std::string::npos) << r.out;
  r = run("--scene " + kScenes + "/loop.toml --rig " + d + "/no-such-rig.toml --sick " + d + "/s --powercube " + d +
          "/p --camera " + d + "/c");
  EXPECT_EQ(r.code, 3) << r.out;
  EXPECT_NE(r.out.find("no-such-rig.toml"), std::string::npos) << r.out;
  r = run("record --scene " + kScenes + "/loop.toml --out " + d + "/x.lcmlog --rig");
  EXPECT_EQ(r.code, 2) << r.out;
  EXPECT_NE(r.out.find("--rig"), std::string::npos) << r.out;
  std::filesystem::remove_all(dir);
}

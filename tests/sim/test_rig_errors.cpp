// [rig_error] (issue 16, docs/simulator.md "Rig errors"): the true robot differs from the
// nominal rig the daemon knows. The rig file's table is parsed and checked; the PowerCube
// reports its encoder, which lags the command and is off the arm's true angle by the encoder
// zero and half the backlash on the side of the last motion; rig.yaml holds the true and
// nominal values; every recorded beam is the ray cast from the true pose (rebuilt from the
// truth files alone) plus the range bias; image stamps are late by the camera latency; and
// without [rig_error] everything is bit for bit what the nominal robot gives.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "lasercam/camera_socket.hpp"
#include "lasercam/channels.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/powercube.hpp"
#include "lasercam/sim/motion.hpp"
#include "lasercam/sim/powercube_emulator.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/recorder.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/sim/simulator.hpp"
#include "lasercam/sim/truth.hpp"
#include "lasercam/sim/world.hpp"

namespace {
namespace sim = lasercam::sim;
namespace pc = lasercam::powercube;
using lasercam::deg_to_rad;
using lasercam::Isometry;

const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";
const std::string kRoom = kScenes + "/calibration-room.toml";
const std::string kErrors = kScenes + "/robot.toml";  // the shipped robot has errors
constexpr std::int64_t kStart = 1700000000000000;

// robot.toml's [rig_error] (written out here so that a change there is a change here).
const double kZero = deg_to_rad(0.25);
const double kBacklash = deg_to_rad(0.1);
constexpr double kLag = 0.015;
constexpr double kLatency = 0.012;

std::string scratch(const std::string& name) {
  const auto d = std::filesystem::path(LASERCAM_BINARY_DIR) / "test-tmp" /
                 (name + "." + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::vector<double>> read_rows(const std::string& path, char sep) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  bool header = sep == ',';
  while (std::getline(in, line)) {
    if (header || line.empty() || line[0] == '#') {
      header = false;
      continue;
    }
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, sep);) {
      if (!cell.empty()) row.push_back(std::stod(cell));
    }
    rows.push_back(row);
  }
  return rows;
}

template <typename Msg>
std::vector<Msg> read_channel(const std::string& log_path, const std::string& channel) {
  std::vector<Msg> out;
  lcm::LogFile log(log_path, "r");
  EXPECT_TRUE(log.good()) << log_path;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    if (e->channel != channel) continue;
    Msg m;
    EXPECT_EQ(m.decode(e->data, 0, e->datalen), e->datalen);
    out.push_back(std::move(m));
  }
  return out;
}

// robot.toml without its [rig_error] table: the nominal robot.
std::string robot_without_errors() {
  const std::string text = slurp(kScenes + "/robot.toml");
  const auto at = text.find("\n[rig_error]");
  EXPECT_NE(at, std::string::npos) << "robot.toml has no [rig_error]";
  return text.substr(0, at) + "\n";
}

// The nominal robot as a rig file (written once per run).
const std::string& nominal_rig() {
  static const std::string path = [] {
    const std::string p = scratch("robot-nominal") + "/robot.toml";
    std::ofstream(p) << robot_without_errors();
    return p;
  }();
  return path;
}

// The nominal robot with this [rig_error] body, as a rig file in dir; a scene naming it.
std::string scene_with_rig_error(const std::string& dir, const std::string& name, const std::string& body) {
  std::ofstream(dir + "/" + name) << robot_without_errors() << "\n[rig_error]\n" << body << "\n";
  return "rig = \"" + name + "\"\n[[pose]]\ntranslation = [0, 0, 0.8]\n"
         "[[plane]]\ncenter = [3, 0, 1]\nnormal = [-1, 0, 0]\nsize = [4, 2]\n";
}

// A wall 4 m ahead (normal -x) and a retro-reflective disc stuck on it to the right, the
// laser on the tilt axis, level: beam a meets the wall at incidence a.
sim::Scene wall_scene(const sim::RigError& e) {
  sim::Scene s;
  s.poses.push_back({});
  s.laser.range_noise_m = 0.0;
  s.rig_error = e;
  s.objects.push_back({});
  sim::add_rect(s, 0, {4, 0, 0}, {-1, 0, 0}, {0, 1, 0}, 20, 20);
  sim::Object disc;
  disc.kind = sim::Object::Kind::Reflector;
  disc.material = sim::Material::Retro;
  s.objects.push_back(disc);
  sim::add_disc(s, 1, {3.99, -1.5, 0}, {-1, 0, 0}, 0.3);
  return s;
}

}  // namespace

// ---------------------------------------------------------------------------------------
// The rig file.

TEST(SimRigErrors, TheShippedRobotIsTheNominalOneWithErrors) {
  auto nominal = sim::load_scene(kRoom, nominal_rig());
  auto errors = sim::load_scene(kRoom);
  ASSERT_TRUE(nominal) << nominal.error().message;
  ASSERT_TRUE(errors) << errors.error().message;
  EXPECT_EQ(errors->rig_file, kErrors);
  // Everything but [rig_error] is the nominal robot's.
  const sim::Scene& a = *nominal;
  const sim::Scene& b = *errors;
  EXPECT_TRUE(a.rig.T_arm_laser.matrix() == b.rig.T_arm_laser.matrix());
  EXPECT_TRUE(a.rig.tilt_axis == b.rig.tilt_axis);
  EXPECT_EQ(a.rig.fov_deg, b.rig.fov_deg);
  EXPECT_EQ(a.rig.resolution_cdeg, b.rig.resolution_cdeg);
  EXPECT_EQ(a.rig.measuring_mode, b.rig.measuring_mode);
  EXPECT_EQ(a.rig.tilt_min_rad, b.rig.tilt_min_rad);
  EXPECT_EQ(a.rig.tilt_max_rad, b.rig.tilt_max_rad);
  EXPECT_TRUE(a.camera.T_camera_arm.matrix() == b.camera.T_camera_arm.matrix());
  EXPECT_EQ(a.camera.fx, b.camera.fx);
  EXPECT_EQ(a.camera.distortion, b.camera.distortion);
  EXPECT_EQ(a.camera.exposure_us, b.camera.exposure_us);
  EXPECT_EQ(a.laser.range_noise_m, b.laser.range_noise_m);
  EXPECT_EQ(a.laser.beam_divergence_rad, b.laser.beam_divergence_rad);
  EXPECT_EQ(a.powercube.ramp_velocity, b.powercube.ramp_velocity);
  EXPECT_EQ(a.powercube.ramp_acceleration, b.powercube.ramp_acceleration);
  EXPECT_EQ(a.powercube.min_position, b.powercube.min_position);
  // Without [rig_error], no errors.
  EXPECT_TRUE(a.rig_error.mount.matrix() == Isometry::Identity().matrix());
  EXPECT_EQ(a.rig_error.encoder_zero_rad, 0.0);
  EXPECT_EQ(a.rig_error.backlash_rad, 0.0);
  EXPECT_EQ(a.rig_error.following_lag_s, 0.0);
  EXPECT_EQ(a.rig_error.range_bias_m, 0.0);
  EXPECT_EQ(a.rig_error.camera_latency_s, 0.0);
  EXPECT_TRUE(a.T_arm_laser_true().matrix() == a.rig.T_arm_laser.matrix());
  // robot.toml's, in SI units.
  const sim::RigError& e = b.rig_error;
  EXPECT_NEAR(e.encoder_zero_rad, kZero, 1e-15);
  EXPECT_NEAR(e.backlash_rad, kBacklash, 1e-15);
  EXPECT_NEAR(e.following_lag_s, kLag, 1e-15);
  EXPECT_NEAR(e.camera_latency_s, kLatency, 1e-15);
  EXPECT_NEAR(e.range_bias_m, 0.003, 1e-15);
  EXPECT_NEAR(e.range_bias_incidence_m, 0.010, 1e-15);
  EXPECT_NEAR(e.range_bias_retro_m, -0.012, 1e-15);
  EXPECT_LT((e.mount.translation() - Eigen::Vector3d(0.003, -0.002, 0.0025)).norm(), 1e-15);
  const Isometry R = lasercam::make_transform_rpy(deg_to_rad(0.25), deg_to_rad(-0.2), deg_to_rad(0.3),
                                                  Eigen::Vector3d::Zero());
  EXPECT_LT((e.mount.linear() - R.linear()).cwiseAbs().maxCoeff(), 1e-15);
  // The true mount: the nominal (0.1 m up, level) times the error in the laser frame.
  EXPECT_LT((b.T_arm_laser_true().translation() - Eigen::Vector3d(0.003, -0.002, 0.1025)).norm(), 1e-15);
}

TEST(SimRigErrors, BadValuesNameTheFileAndTheKey) {
  const std::string dir = scratch("rig-error-bad");
  const std::pair<const char*, const char*> cases[] = {
      {"backlash_deg = 2.5", "rig_error.backlash_deg"},
      {"following_lag_ms = -1", "rig_error.following_lag_ms"},
      {"following_lag_ms = 250", "rig_error.following_lag_ms"},
      {"following_lag_ms = \"15\"", "rig_error.following_lag_ms"},
      {"encoder_zero_deg = 7", "rig_error.encoder_zero_deg"},
      {"range_bias_mm = 150", "rig_error.range_bias_mm"},
      {"range_bias_retro_mm = -100", "rig_error.range_bias_retro_mm"},
      {"range_bias_incidence_mm = nan", "rig_error.range_bias_incidence_mm"},
      {"camera_latency_ms = 500", "rig_error.camera_latency_ms"},
      {"mount = { translation = [0.1, 0, 0] }", "rig_error.mount.translation"},
      {"mount = { translation = [0, 0] }", "rig_error.mount.translation"},
      {"mount = { rpy_deg = [0, 9, 0] }", "rig_error.mount.rpy_deg"},
      {"mount = { rotation = [0, 0, 0] }", "rig_error.mount.rotation"},
      {"backlash = 0.1", "rig_error.backlash"},
  };
  int k = 0;
  for (const auto& [line, key] : cases) {
    const std::string rig = "bad" + std::to_string(k++) + ".toml";
    auto r = sim::parse_scene(scene_with_rig_error(dir, rig, line), "scene.toml", dir);
    ASSERT_FALSE(r) << line;
    EXPECT_NE(r.error().message.find(rig), std::string::npos) << line << ": " << r.error().message;
    EXPECT_NE(r.error().message.find(key), std::string::npos) << line << ": " << r.error().message;
  }
  // Every key optional; all of them together at the limits' inside parse.
  auto ok = sim::parse_scene(
      scene_with_rig_error(dir, "ok.toml",
                           "mount = { rpy_deg = [0, 0.5, 0] }\nencoder_zero_deg = -1.0\nbacklash_deg = 1.9\n"
                           "following_lag_ms = 200\nrange_bias_mm = -99\nrange_bias_incidence_mm = 99\n"
                           "range_bias_retro_mm = 0\ncamera_latency_ms = -200"),
      "scene.toml", dir);
  ASSERT_TRUE(ok) << ok.error().message;
  EXPECT_NEAR(ok->rig_error.following_lag_s, 0.2, 1e-15);
  EXPECT_TRUE(ok->rig_error.mount.translation().isZero(0.0));
  // --rig with a file that is not there names it.
  auto missing = sim::load_scene(kRoom, dir + "/no-such-rig.toml");
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("no-such-rig.toml"), std::string::npos) << missing.error().message;
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------
// The tilt: command, encoder, true angle.

TEST(SimRigErrors, PowerCubeReportsTheEncoderOffTheTrueAngleAndLate) {
  sim::RigError e;
  e.encoder_zero_rad = kZero;
  e.backlash_rad = kBacklash;
  e.following_lag_s = kLag;
  const sim::Scene s = wall_scene(e);
  sim::World w(s);
  sim::PowerCubeEmulator emu(w, {});
  double t = 10.0;
  emu.power_up(t);
  pc::Decoder dec;
  std::vector<pc::Reply> replies;
  auto ask = [&](const pc::Message& m, double wait) {
    emu.receive(t, pc::encode(m).bytes(), 38400);
    const double end = t + wait;
    for (; t < end; t += 0.0005) {
      emu.tick(t);
      for (auto& seg : emu.line().take_due(t)) {
        dec.feed(seg.bytes, [&](const pc::DecodeEvent& ev) {
          if (ev.kind == pc::DecodeEvent::kMessage) replies.push_back(*pc::decode_reply(ev.message));
        });
      }
    }
  };
  // What the module answers for its actual position, asked now (it samples 2 ms later).
  auto reported = [&](double* sampled_at) {
    *sampled_at = t + 0.002;
    ask(pc::get_extended(11, pc::par::kActualPosition), 0.03);
    return static_cast<double>(*replies.back().as_f32());
  };
  ask(pc::home(11), 1.5);
  ASSERT_TRUE(emu.state(t) & pc::state::kHomeOk);
  EXPECT_EQ(w.backlash_side(t), -1) << "homing from power_up_position 0.05 down to 0";

  // Checks every 0.5 ms over [from, to]: the encoder is the command lag late, exactly; the
  // encoder less the true angle is encoder_zero + s * backlash / 2, s the move's side.
  auto check_move = [&](double from, double to, int side) {
    int n = 0;
    for (double x = from; x < to; x += 0.0005, ++n) {
      ASSERT_EQ(w.encoder_tilt(x), w.commanded_tilt(x - kLag)) << x;
      ASSERT_EQ(w.backlash_side(x), side) << x;
      ASSERT_NEAR(w.encoder_tilt(x) - w.true_tilt(x), kZero + side * 0.5 * kBacklash, 1e-15) << x;
    }
    EXPECT_GT(n, 100);
  };

  // Up: 0 -> 0.3 rad.
  const double up_cmd = t + 0.002;  // the module acts when it has parsed the request
  ask(pc::set_motion_framp(11, 0.3f), 0.0);
  const double up_end = w.tilt().end_time();
  // The command moves at once; the encoder (and the arm) lag later.
  EXPECT_GT(w.commanded_tilt(up_cmd + 0.5 * kLag), 0.0);
  EXPECT_EQ(w.encoder_tilt(up_cmd + 0.5 * kLag), 0.0);
  EXPECT_EQ(w.backlash_side(up_cmd + 0.5 * kLag), -1) << "the motor has not moved up yet";
  EXPECT_NEAR(w.true_tilt(up_cmd + 0.5 * kLag), -kZero + 0.5 * kBacklash, 1e-15);
  check_move(up_cmd + kLag + 1e-4, up_end + 3.0, +1);
  ask(pc::get_extended(11, pc::par::kState), 0.3);
  double at = 0;
  double r = reported(&at);
  EXPECT_NEAR(r - w.true_tilt(at), kZero + 0.5 * kBacklash, 2e-7) << "the float the module sends";
  EXPECT_NEAR(r, w.encoder_tilt(at), 1e-7);
  // The state machine follows the command: motion over at the command's end, while the
  // encoder still has lag to go.
  EXPECT_FALSE(emu.state(up_end + 0.5 * kLag) & pc::state::kMotion);
  EXPECT_LT(w.encoder_tilt(up_end + 0.5 * kLag), 0.3);
  ask(pc::get_extended(11, pc::par::kState), 1.5);  // well after the move
  r = reported(&at);
  EXPECT_NEAR(r, 0.3, 1e-7) << "the encoder arrives where it was commanded";
  EXPECT_NEAR(w.true_tilt(at), 0.3 - kZero - 0.5 * kBacklash, 1e-7) << "at rest, on the upper side";

  // Down: 0.3 -> -0.2 rad, from rest; mid-move the module's answer too.
  const double down_cmd = t + 0.002;
  ask(pc::set_motion_framp(11, -0.2f), 0.0);
  const double down_end = w.tilt().end_time();
  EXPECT_EQ(w.backlash_side(down_cmd + 0.5 * kLag), +1);
  check_move(down_cmd + kLag + 1e-4, down_end + 3.0, -1);
  ask(pc::get_extended(11, pc::par::kState), 0.5);
  r = reported(&at);
  EXPECT_LT(r, 0.2) << "mid-move";
  EXPECT_GT(r, -0.15);
  EXPECT_NEAR(r - w.true_tilt(at), kZero - 0.5 * kBacklash, 2e-7);
  EXPECT_NEAR(r, w.commanded_tilt(at - kLag), 1e-7);
  ask(pc::get_extended(11, pc::par::kState), 2.0);
  r = reported(&at);
  EXPECT_NEAR(r, -0.2, 1e-7);
  EXPECT_NEAR(w.true_tilt(at), -0.2 - kZero + 0.5 * kBacklash, 1e-7) << "at rest, on the lower side";
}

TEST(SimRigErrors, BacklashSideSurvivesForgettingTheHistory) {
  sim::TiltMotion m(0.0);
  EXPECT_EQ(m.direction(0.0), 1) << "+1 before any motion";
  const double end = m.ramp_to(1.0, -0.3, 0.5, 1.0);
  EXPECT_EQ(m.direction(1.0), 1) << "at the command's instant it has not moved yet";
  EXPECT_EQ(m.direction(1.0 + 1e-6), -1);
  EXPECT_EQ(m.direction(end + 100.0), -1) << "at rest, the side of the last motion";
  m.forget_before(end + 50.0);
  m.forget_before(end + 60.0);
  EXPECT_EQ(m.direction(end + 100.0), -1);
  m.reset(end + 200.0, 0.1);
  EXPECT_EQ(m.direction(end + 300.0), -1) << "a reset does not move the load across the play";
}

// ---------------------------------------------------------------------------------------
// The truth.

TEST(SimRigErrors, RigYamlHoldsTheTrueAndTheNominalRig) {
  const std::string dir = scratch("rig-error-yaml");
  for (const bool with_errors : {true, false}) {
    auto s = with_errors ? sim::load_scene(kRoom) : sim::load_scene(kRoom, nominal_rig());
    ASSERT_TRUE(s) << s.error().message;
    const std::string path = dir + (with_errors ? "/errors.yaml" : "/nominal.yaml");
    ASSERT_TRUE(sim::write_rig_yaml(path, *s));
    cv::FileStorage fs(path, cv::FileStorage::READ);
    ASSERT_TRUE(fs.isOpened());
    cv::Mat T, N;
    fs["T_arm_laser"] >> T;
    fs["T_arm_laser_nominal"] >> N;
    ASSERT_EQ(T.rows, 4);
    ASSERT_EQ(N.rows, 4);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        EXPECT_NEAR(T.at<double>(r, c), s->T_arm_laser_true().matrix()(r, c), 1e-15) << r << c;
        EXPECT_NEAR(N.at<double>(r, c), s->rig.T_arm_laser.matrix()(r, c), 1e-15) << r << c;
      }
    }
    auto real = [&](const char* key) {
      EXPECT_FALSE(fs[key].empty()) << key;
      return static_cast<double>(fs[key]);
    };
    if (with_errors) {
      EXPECT_NEAR(T.at<double>(0, 3), 0.003, 1e-15);
      EXPECT_NEAR(T.at<double>(1, 3), -0.002, 1e-15);
      EXPECT_NEAR(T.at<double>(2, 3), 0.1025, 1e-15);
      EXPECT_NEAR(N.at<double>(2, 3), 0.1, 1e-15);
      EXPECT_NEAR(real("encoder_zero_rad"), kZero, 1e-15);
      EXPECT_NEAR(real("backlash_rad"), kBacklash, 1e-15);
      EXPECT_NEAR(real("following_lag_s"), kLag, 1e-15);
      EXPECT_NEAR(real("camera_latency_s"), kLatency, 1e-15);
      EXPECT_NEAR(real("range_bias_m"), 0.003, 1e-15);
      EXPECT_NEAR(real("range_bias_incidence_m"), 0.010, 1e-15);
      EXPECT_NEAR(real("range_bias_retro_m"), -0.012, 1e-15);
    } else {
      for (const char* key : {"encoder_zero_rad", "backlash_rad", "following_lag_s", "camera_latency_s",
                              "range_bias_m", "range_bias_incidence_m", "range_bias_retro_m"}) {
        EXPECT_EQ(real(key), 0.0) << key;
      }
    }
  }
  std::filesystem::remove_all(dir);
}

// ---------------------------------------------------------------------------------------
// The range bias, beam by beam, without noise.

TEST(SimRigErrors, RangeBiasByIncidenceAndMaterial) {
  sim::RigError e;
  e.range_bias_m = 0.003;
  e.range_bias_incidence_m = 0.010;
  e.range_bias_retro_m = -0.012;
  const sim::Scene s = wall_scene(e);
  const sim::World w(s);
  const sim::Scene s0 = wall_scene({});
  const sim::World w0(s0);
  std::mt19937_64 rng(1);
  const Isometry I = Isometry::Identity();
  // Normal incidence: 4 m reads 4.003 m.
  auto b = w.cast_beam_from(I, 0.0, 16.0, rng);
  ASSERT_EQ(b.kind, sim::BeamSample::Kind::Valid);
  EXPECT_NEAR(b.true_range_m, 4.0, 1e-12);
  EXPECT_NEAR(b.range_m, 4.003, 1e-12);
  // 40 degrees to the left: the range 4 / cos 40, read long by 3 mm + 10 mm (1 - cos 40).
  const double a = deg_to_rad(40.0);
  b = w.cast_beam_from(I, a, 16.0, rng);
  ASSERT_EQ(b.kind, sim::BeamSample::Kind::Valid);
  EXPECT_NEAR(b.true_range_m, 4.0 / std::cos(a), 1e-12);
  EXPECT_NEAR(b.range_m - b.true_range_m, 0.003 + 0.010 * (1.0 - std::cos(a)), 1e-12);
  // The retro-reflector (the disc's centre, at bearing atan(-1.5 / 3.99)): its own bias.
  const double ar = std::atan2(-1.5, 3.99);
  b = w.cast_beam_from(I, ar, 16.0, rng);
  ASSERT_EQ(b.kind, sim::BeamSample::Kind::Valid);
  EXPECT_GT(b.reflect, 0.0);
  EXPECT_NEAR(b.true_range_m, std::hypot(3.99, 1.5), 1e-12);
  EXPECT_NEAR(b.range_m - b.true_range_m, -0.012 + 0.010 * (1.0 - std::cos(ar)), 1e-12);
  // Without errors: exactly the true range.
  for (const double x : {0.0, a, ar}) {
    const auto b0 = w0.cast_beam_from(I, x, 16.0, rng);
    EXPECT_EQ(b0.range_m, b0.true_range_m) << x;
  }
}

// ---------------------------------------------------------------------------------------
// Recordings of calibration-room (walls, floor, eight reflectors), noise-free: with
// robot.toml (with its errors), without its [rig_error], and with an all-zero [rig_error].

namespace {
struct Recording {
  sim::Scene scene;
  std::string dir, log, truth;
  bool ok = false;
};

Recording record(const std::string& tag, const std::string& rig, bool noise_free) {
  Recording r;
  auto s = sim::load_scene(kRoom, rig);
  EXPECT_TRUE(s) << s.error().message;
  if (!s) return r;
  r.scene = *s;
  if (noise_free) r.scene.laser.range_noise_m = 0.0;
  r.dir = scratch("rig-error-" + tag);
  r.log = r.dir + "/room.lcmlog";
  r.truth = r.dir + "/truth";
  sim::RecordOptions o;
  o.log_path = r.log;
  o.truth_dir = r.truth;
  o.sweeps = 2;
  o.start_utime = kStart;
  auto sum = sim::record_offline(r.scene, o);
  EXPECT_TRUE(sum) << sum.error().message;
  r.ok = static_cast<bool>(sum);
  return r;
}

const Recording& with_errors() {
  static const Recording r = record("errors", kErrors, true);
  return r;
}
const Recording& nominal() {
  static const Recording r = record("nominal", nominal_rig(), false);
  return r;
}

double seconds(double utime) { return (utime - static_cast<double>(kStart)) * 1e-6; }
}  // namespace

// Every beam of every sweep's scans against a ray cast from the true laser pose rebuilt from
// the truth files alone: the pose from poses.tum; the encoder's trapezoid between
// sweeps.csv's start and end (the arm's times); the true angle from rig.yaml's encoder zero
// and backlash (the side of the move, before its start the previous move's); rig.yaml's
// true T_arm_laser; plus rig.yaml's range bias by the hit's material and incidence. Without
// noise, each reading is that within the millimetre quantisation.
TEST(SimRigErrors, EveryRecordedBeamIsTheTrueCastPlusTheBias) {
  const Recording& r = with_errors();
  ASSERT_TRUE(r.ok);
  const sim::Scene& s = r.scene;
  cv::FileStorage fs(r.truth + "/rig.yaml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat M;
  fs["T_arm_laser"] >> M;
  Isometry T_arm_laser = Isometry::Identity();
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) T_arm_laser.matrix()(i, j) = M.at<double>(i, j);
  }
  const double zero = fs["encoder_zero_rad"], backlash = fs["backlash_rad"];
  const double bias = fs["range_bias_m"], bias_inc = fs["range_bias_incidence_m"],
               bias_retro = fs["range_bias_retro_m"];
  ASSERT_GT(zero, 0.0);
  ASSERT_GT(bias, 0.0);

  const auto sweeps = read_rows(r.truth + "/sweeps.csv", ',');
  const auto poses = read_rows(r.truth + "/poses.tum", ' ');
  ASSERT_EQ(sweeps.size(), 2u);
  ASSERT_EQ(poses.size(), 2u);
  std::vector<sim::TiltMotion> encoder;
  std::vector<Isometry> T_world_base;
  std::vector<int> side;
  for (std::size_t k = 0; k < 2; ++k) {
    const double t0 = seconds(sweeps[k][1]);
    sim::TiltMotion m(sweeps[k][3]);
    m.reset(t0, sweeps[k][3]);
    const double end = m.ramp_to(t0, sweeps[k][4], s.powercube.ramp_velocity, s.powercube.ramp_acceleration);
    EXPECT_NEAR(end, seconds(sweeps[k][2]), 2e-6) << "the arm's trapezoid ends as sweeps.csv says";
    encoder.push_back(m);
    side.push_back(sweeps[k][4] > sweeps[k][3] ? 1 : -1);
    Isometry T = Isometry::Identity();
    T.translation() = Eigen::Vector3d(poses[k][1], poses[k][2], poses[k][3]);
    T.linear() = Eigen::Quaterniond(poses[k][7], poses[k][4], poses[k][5], poses[k][6]).toRotationMatrix();
    T_world_base.push_back(s.poses.front().T_world_base * T);
  }
  // Before sweep 0: the positioning move from 0 down to the lower limit.
  ASSERT_LT(sweeps[0][3], 0.0);
  const sim::RayCaster caster(s);
  const double h = 0.5 * s.laser.beam_divergence_rad;
  const auto scans = read_channel<lasercam::laser_scan_t>(r.log, lasercam::channel::kLaserScan);
  std::int64_t checked = 0, retro = 0, skipped = 0;
  double worst = 0.0, sum_residual_bias = 0.0;
  for (const auto& scan : scans) {
    if (scan.sweep_id < 0) continue;
    const auto m = static_cast<std::size_t>(scan.sweep_id);
    const double t_move = seconds(sweeps[m][1]);
    for (int j = 0; j < scan.nbeams; ++j) {
      const double tj = seconds(static_cast<double>(scan.utime)) +
                        (j % scan.interlace) * static_cast<double>(scan.revolution_s) +
                        (j / scan.interlace) * static_cast<double>(scan.beam_dt_s);
      // The stamps are whole microseconds: a beam within 2 us of a move's start (where the
      // side of the play changes) or end (where the robot moves on) is ambiguous.
      bool near_switch = false;
      std::size_t pose = 0;
      for (std::size_t w = 0; w < sweeps.size(); ++w) {
        if (std::abs(tj - seconds(sweeps[w][1])) < 2e-6 || std::abs(tj - seconds(sweeps[w][2])) < 2e-6) near_switch = true;
        if (seconds(sweeps[w][2]) <= tj) pose = w + 1;
      }
      // After the last sweep's end the robot is at a pose poses.tum does not list.
      if (near_switch || pose >= poses.size()) {
        ++skipped;
        continue;
      }
      const int s_j = tj > t_move ? side[m] : (m == 0 ? -1 : side[m - 1]);
      const double enc = encoder[m].position(std::max(tj, t_move));
      const double tilt = enc - zero - s_j * 0.5 * backlash;
      Isometry T_base_arm = Isometry::Identity();
      T_base_arm.linear() = Eigen::AngleAxisd(tilt, s.rig.tilt_axis).toRotationMatrix();
      const Isometry T = T_world_base[pose] * T_base_arm * T_arm_laser;
      const double a = static_cast<double>(scan.start_angle_rad) + j * static_cast<double>(scan.angle_step_rad);
      auto ray = [&](double da, double de) {
        return Eigen::Vector3d(T.linear() * Eigen::Vector3d(std::cos(a + da) * std::cos(de),
                                                            std::sin(a + da) * std::cos(de), std::sin(de)));
      };
      const auto hit = caster.cast(T.translation(), ray(0, 0), 80.0);
      // The footprint (the simulator's seven rays) all on the centre ray's object: one
      // surface, whose range is the centre ray's. Anywhere else (depth edges, corners, a
      // reflector's rim) the scanner measures a blend.
      bool edge = !hit;
      for (const auto& [da, de] : {std::pair{-h, 0.0}, {h, 0.0}, {-0.5 * h, 0.0}, {0.5 * h, 0.0}, {0.0, -0.7 * h}, {0.0, 0.7 * h}}) {
        const auto sub = caster.cast(T.translation(), ray(da, de), 80.0);
        if (!sub || !hit || sub->object != hit->object || std::abs(sub->distance - hit->distance) > 0.05) edge = true;
      }
      const double cos_inc = hit ? std::abs(hit->normal.dot(ray(0, 0))) : 0.0;
      if (edge || cos_inc < 0.05 || hit->distance > 15.9) {
        ++skipped;
        continue;
      }
      const auto uj = static_cast<std::size_t>(j);
      ASSERT_EQ(scan.code[uj], 0) << "scan " << scan.seq << " beam " << j;
      const bool is_retro = hit->material == sim::Material::Retro;
      const double b = (is_retro ? bias_retro : bias) + bias_inc * (1.0 - cos_inc);
      const double err = static_cast<double>(scan.range_m[uj]) - (hit->distance + b);
      worst = std::max(worst, std::abs(err));
      // Half the millimetre, and a little for the truth files' microsecond stamps.
      ASSERT_LE(std::abs(err), 0.0005 + 5e-5) << "scan " << scan.seq << " beam " << j << " at "
                                               << hit->distance << " m" << (is_retro ? " (retro)" : "")
                                               << " t " << tj << " move " << t_move << " side " << s_j
                                               << " pose " << pose << " obj " << hit->object << " cos " << cos_inc
                                               << " err " << err;
      // The same reading against the cast without the bias: off by the bias.
      sum_residual_bias += static_cast<double>(scan.range_m[uj]) - hit->distance;
      ++checked;
      retro += is_retro ? 1 : 0;
    }
  }
  RecordProperty("beams_checked", std::to_string(checked));
  RecordProperty("retro_beams_checked", std::to_string(retro));
  EXPECT_GT(checked, 20000);
  EXPECT_GT(retro, 20) << "the reflectors are seen";
  EXPECT_LT(static_cast<double>(skipped), 0.2 * static_cast<double>(checked + skipped));
  EXPECT_GT(sum_residual_bias / static_cast<double>(checked), 0.0025) << "the bias is in the ranges";
  std::printf("beams checked %lld (retro %lld), skipped %lld, worst %.6f m\n", static_cast<long long>(checked),
              static_cast<long long>(retro), static_cast<long long>(skipped), worst);
}

// The scans' tilts: LASER_SCAN and scans.csv carry the encoder at mid-scan (what the daemon
// knows); scans.csv's true_tilt_mid_rad is the arm's, zero + s * backlash / 2 below it.
TEST(SimRigErrors, ScanTiltsAreTheEncodersAndTheTruthHasTheArms) {
  const Recording& r = with_errors();
  ASSERT_TRUE(r.ok);
  const auto scans = read_channel<lasercam::laser_scan_t>(r.log, lasercam::channel::kLaserScan);
  const auto rows = read_rows(r.truth + "/scans.csv", ',');
  ASSERT_EQ(rows.size(), scans.size());
  int up = 0, down = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ASSERT_EQ(rows[i].size(), 4u);
    EXPECT_NEAR(rows[i][1], scans[i].tilt_mid_rad, 1e-6) << i;
    const double d = rows[i][1] - rows[i][3];
    if (std::abs(d - (kZero + 0.5 * kBacklash)) < 1e-8) ++up;
    else if (std::abs(d - (kZero - 0.5 * kBacklash)) < 1e-8) ++down;
    else ADD_FAILURE() << "scan " << i << ": encoder - true = " << d;
  }
  EXPECT_GT(up, 50);
  EXPECT_GT(down, 50);
}

// Frames start on the 10 fps grid of true time; the stamp (mid-exposure) is 12 ms late.
TEST(SimRigErrors, RecordedImageStampsAreLateByTheLatency) {
  const Recording& e = with_errors();
  const Recording& n = nominal();
  ASSERT_TRUE(e.ok && n.ok);
  const auto ie = read_channel<lasercam::image_t>(e.log, lasercam::channel::kCameraImage);
  const auto in = read_channel<lasercam::image_t>(n.log, lasercam::channel::kCameraImage);
  ASSERT_EQ(ie.size(), 2u);
  ASSERT_EQ(in.size(), 2u);
  const std::int64_t half_exposure = e.scene.camera.exposure_us / 2;
  const auto latency_us = static_cast<std::int64_t>(std::llround(kLatency * 1e6));
  for (std::size_t k = 0; k < 2; ++k) {
    const std::int64_t phase_e = (ie[k].utime - kStart - half_exposure) % 100000;
    const std::int64_t phase_n = (in[k].utime - kStart - half_exposure) % 100000;
    EXPECT_NEAR(static_cast<double>(phase_n), 0.0, 1.0) << "nominal: on the grid";
    EXPECT_NEAR(static_cast<double>(phase_e), static_cast<double>(latency_us), 1.0) << "12 ms late";
    // At rest at the limit either way: the encoder's reading there.
    EXPECT_NEAR(ie[k].tilt_rad, k == 0 ? e.scene.rig.tilt_min_rad : e.scene.rig.tilt_max_rad, 1e-3);
  }
}

// The live camera: the socket's exposure start is the true start (on the 10 fps grid of
// CLOCK_MONOTONIC, as without errors) plus the latency.
TEST(SimRigErrors, LiveCameraStampsAreLateByTheLatency) {
  auto s = sim::load_scene(kRoom, kErrors);
  ASSERT_TRUE(s) << s.error().message;
  const auto dir = std::filesystem::temp_directory_path() / ("lasercam-rigerr-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  sim::SimOptions o;
  o.sick_path = (dir / "sick").string();
  o.powercube_path = (dir / "powercube").string();
  o.camera_path = (dir / "camera.sock").string();
  o.quiet = true;
  o.duration_s = 2.5;
  sim::Simulator simulator(*s, o);
  std::atomic<bool> ready{false}, done{false};
  std::string error;
  simulator.on_ready = [&] { ready = true; };
  std::thread th([&] {
    auto r = simulator.run();
    if (!r) error = r.error().message;
    done = true;
  });
  while (!ready && !done) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (!ready) {
    th.join();
    std::filesystem::remove_all(dir);
    if (error.find("posix_openpt") != std::string::npos) GTEST_SKIP() << "no pseudo-terminals here: " << error;
    FAIL() << error;
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, o.camera_path.c_str(), o.camera_path.size());
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  lasercam::camsock::FrameReader reader;
  std::vector<lasercam::camsock::FrameHeader> frames;
  while (!done) {
    pollfd p{fd, POLLIN, 0};
    ::poll(&p, 1, 5);
    if (!(p.revents & POLLIN)) continue;
    std::uint8_t buf[65536];
    const ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) break;
    reader.feed(std::span<const std::uint8_t>(buf, static_cast<std::size_t>(n)));
    for (;;) {
      auto f = reader.next();
      ASSERT_TRUE(f) << f.error().message;
      if (!*f) break;
      frames.push_back((*f)->header);
    }
  }
  ::close(fd);
  th.join();
  std::filesystem::remove_all(dir);
  ASSERT_TRUE(error.empty()) << error;
  ASSERT_GE(frames.size(), 2u);
  for (const auto& f : frames) {
    const std::int64_t phase = ((f.exposure_start_mono_us % 100000) + 100000) % 100000;
    EXPECT_NEAR(static_cast<double>(phase), kLatency * 1e6, 1.0) << "frame " << f.sequence;
  }
}

// ---------------------------------------------------------------------------------------
// No [rig_error] is the nominal robot, bit for bit.

TEST(SimRigErrors, WithoutErrorsEverythingIsTheNominalRobot) {
  const Recording& n = nominal();
  ASSERT_TRUE(n.ok);
  // The same recording with an explicit, all-zero [rig_error]: the same bytes.
  const std::string dir = scratch("rig-error-zero");
  std::ofstream(dir + "/robot-zero.toml")
      << robot_without_errors()
      << "\n[rig_error]\nmount = { translation = [0, 0, 0], rpy_deg = [0, 0, 0] }\nencoder_zero_deg = 0\n"
         "backlash_deg = 0\nfollowing_lag_ms = 0\nrange_bias_mm = 0\nrange_bias_incidence_mm = 0\n"
         "range_bias_retro_mm = 0\ncamera_latency_ms = 0\n";
  const Recording z = record("zero", dir + "/robot-zero.toml", false);
  ASSERT_TRUE(z.ok);
  EXPECT_TRUE(slurp(n.log) == slurp(z.log)) << "the log";
  for (const char* f : {"rig.yaml", "scans.csv", "sweeps.csv", "poses.tum"}) {
    EXPECT_TRUE(slurp(n.truth + "/" + f) == slurp(z.truth + "/" + f)) << f;
  }
  // In it, the encoder is the arm's true angle, the true mount the nominal one.
  for (const auto& row : read_rows(n.truth + "/scans.csv", ',')) ASSERT_EQ(row[1], row[3]);
  cv::FileStorage fs(n.truth + "/rig.yaml", cv::FileStorage::READ);
  cv::Mat T, N;
  fs["T_arm_laser"] >> T;
  fs["T_arm_laser_nominal"] >> N;
  EXPECT_EQ(cv::norm(T, N, cv::NORM_INF), 0.0);

  // The world: commanded, encoder and true tilt the same number; the laser where common/'s
  // nominal rig puts it (to rounding: the simulator's rotation is its own code).
  sim::World w(n.scene);
  const double end = w.tilt().ramp_to(1.0, 0.2, 0.35, 1.2);
  for (double t = 0.9; t < end + 0.1; t += 0.001) {
    ASSERT_EQ(w.encoder_tilt(t), w.commanded_tilt(t)) << t;
    ASSERT_EQ(w.true_tilt(t), w.commanded_tilt(t)) << t;
    ASSERT_EQ(w.encoder_velocity(t), w.tilt().velocity(t)) << t;
    const Isometry nominal_pose = w.T_world_base(t) * n.scene.rig.T_base_arm(w.commanded_tilt(t)) * n.scene.rig.T_arm_laser;
    ASSERT_LT((w.T_world_laser(t).matrix() - nominal_pose.matrix()).cwiseAbs().maxCoeff(), 1e-14) << t;
  }
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(z.dir);
}

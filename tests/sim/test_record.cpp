// lasercam-sim record (the offline recorder): a short log of corridor-loop.toml read back with
// lcm::LogFile. Channels and rates as the real chain records them; every scan stamped as the
// truth says; every beam's range against an independent ray cast from the truth files
// (poses.tum, sweeps.csv re-timed with the trapezoid); and the workstation's own reader and
// sweep assembler accept the log, its points lying on the scene's surfaces.
#include <gtest/gtest.h>
#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <unistd.h>

#include "lasercam/channels.hpp"
#include "lasercam/image_t.hpp"
#include "lasercam/laser_scan_t.hpp"
#include "lasercam/odometry_t.hpp"
#include "lasercam/sim/motion.hpp"
#include "lasercam/sim/odometry.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/recorder.hpp"
#include "lasercam/sim/scene.hpp"
#include "lasercam/status_t.hpp"
#include "lasercam/sweep_t.hpp"
#include "lasercam/tilt_state_t.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/odometry.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace {
namespace sim = lasercam::sim;
using lasercam::Isometry;
const std::string kScenes = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes";
constexpr std::int64_t kStart = 1700000000000000;
constexpr std::int8_t kValid = 0;  // laser_scan_t::CODE_VALID

std::string scratch(const std::string& name) {
  const auto d = std::filesystem::path(LASERCAM_BINARY_DIR) / "test-tmp" /
                 (name + "." + std::to_string(::getpid()));
  std::filesystem::create_directories(d);
  return d.string();
}

struct Event {
  std::int64_t timestamp;
  std::string channel;
  std::vector<std::uint8_t> data;
};

std::vector<Event> read_events(const std::string& path) {
  std::vector<Event> out;
  lcm::LogFile log(path, "r");
  EXPECT_TRUE(log.good()) << path;
  while (const lcm::LogEvent* e = log.readNextEvent()) {
    const auto* d = static_cast<const std::uint8_t*>(e->data);
    out.push_back({e->timestamp, e->channel, std::vector<std::uint8_t>(d, d + e->datalen)});
  }
  return out;
}

template <typename Msg>
std::vector<Msg> decode_all(const std::vector<Event>& events, const std::string& channel) {
  std::vector<Msg> out;
  for (const auto& e : events) {
    if (e.channel != channel) continue;
    Msg m;
    EXPECT_EQ(m.decode(e.data.data(), 0, static_cast<int>(e.data.size())), static_cast<int>(e.data.size()));
    out.push_back(std::move(m));
  }
  return out;
}

std::vector<std::vector<double>> read_rows(const std::string& path, char sep, bool header) {
  std::ifstream in(path);
  EXPECT_TRUE(in) << path;
  std::vector<std::vector<double>> rows;
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#' || (header && first)) {
      first = false;
      continue;
    }
    first = false;
    std::vector<double> row;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, sep);) {
      if (!cell.empty()) row.push_back(std::stod(cell));
    }
    rows.push_back(row);
  }
  return rows;
}

// One recording shared by the tests of this file (a few seconds of CPU).
struct Recording {
  sim::Scene scene;
  std::string dir, log, truth;
  sim::RecordSummary summary;
  std::vector<Event> events;
};

const Recording& corridor() {
  static Recording* r = [] {
    auto* rec = new Recording;
    auto s = sim::load_scene(kScenes + "/corridor-loop.toml");
    EXPECT_TRUE(s) << s.error().message;
    rec->scene = *s;
    // The nominal robot: these tests hold the recorder against the truth files and the
    // workstation's assembly, which models no range bias or lag (test_rig_errors has those).
    rec->scene.rig_error = sim::RigError{};
    rec->dir = scratch("record-corridor");
    rec->log = rec->dir + "/corridor.lcmlog";
    rec->truth = rec->dir + "/truth";
    sim::RecordOptions o;
    o.log_path = rec->log;
    o.truth_dir = rec->truth;
    o.sweeps = 3;
    o.start_utime = kStart;
    auto sum = sim::record_offline(rec->scene, o);
    EXPECT_TRUE(sum) << sum.error().message;
    if (sum) rec->summary = *sum;
    rec->events = read_events(rec->log);
    return rec;
  }();
  return *r;
}

// Intervals between consecutive utimes, microseconds.
template <typename Msg>
std::vector<std::int64_t> intervals(const std::vector<Msg>& ms) {
  std::vector<std::int64_t> d;
  for (std::size_t i = 1; i < ms.size(); ++i) d.push_back(ms[i].utime - ms[i - 1].utime);
  return d;
}

}  // namespace

TEST(Record, ChannelsCountsAndRates) {
  const Recording& r = corridor();
  std::map<std::string, int> count;
  std::int64_t prev = 0;
  for (const auto& e : r.events) {
    ++count[e.channel];
    EXPECT_GE(e.timestamp, prev) << "log events in receive order";
    prev = e.timestamp;
  }
  EXPECT_EQ(count.size(), 6u) << "no ODOMETRY: corridor-loop.toml has no [odometry]";
  EXPECT_EQ(count[lasercam::channel::kCameraImage], 3);
  EXPECT_EQ(count[lasercam::channel::kSweep], 3);
  for (const auto& [ch, n] : r.summary.messages) EXPECT_EQ(count[ch], n) << ch;

  const auto scans = decode_all<lasercam::laser_scan_t>(r.events, lasercam::channel::kLaserScan);
  ASSERT_GT(scans.size(), 200u);
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(scans[i].seq, static_cast<std::int64_t>(i)) << "no gaps";
    EXPECT_EQ(scans[i].nbeams, 361);
    EXPECT_EQ(scans[i].interlace, 2);
    EXPECT_NEAR(scans[i].revolution_s, 1.0 / 75.0, 1e-7);
    EXPECT_EQ(scans[i].measuring_mode, 3);
    EXPECT_EQ(scans[i].units_mm, 1);
    // 732 bytes at 500000 baud after the last beam.
    EXPECT_NEAR(scans[i].telegram_latency_us, 14640, 50);
  }
  for (auto d : intervals(scans)) EXPECT_NEAR(static_cast<double>(d), 1e6 / 37.5, 1.0);  // 37.5 Hz

  const auto tilts = decode_all<lasercam::tilt_state_t>(r.events, lasercam::channel::kTiltState);
  const double span_s = static_cast<double>(tilts.back().utime - tilts.front().utime) * 1e-6;
  const double tilt_hz = static_cast<double>(tilts.size() - 1) / span_s;
  EXPECT_GT(tilt_hz, 45.0);  // 50 Hz less the slots the FRAMP requests take
  EXPECT_LE(tilt_hz, 50.0);
  for (auto d : intervals(tilts)) {
    EXPECT_GE(d, 18'000);
    EXPECT_LE(d, 41'000);
  }

  const auto status = decode_all<lasercam::status_t>(r.events, lasercam::channel::kStatus);
  ASSERT_GE(status.size(), 7u);
  for (auto d : intervals(status)) EXPECT_EQ(d, 1'000'000);
  EXPECT_EQ(count[lasercam::channel::kRig], static_cast<int>(status.size()));
  EXPECT_NEAR(status[status.size() / 2].scan_rate_hz, 37.5, 1.01);
  EXPECT_NEAR(status[status.size() / 2].tilt_rate_hz, 50.0, 3.01);
  EXPECT_EQ(status.back().sick_baud, 500000);
  EXPECT_EQ(status.back().sweeps, 3);
  EXPECT_EQ(status.back().frames_published, 3);

  // SWEEP: ids 0..2, every scan of a sweep counted, each with its image.
  const auto sweeps = decode_all<lasercam::sweep_t>(r.events, lasercam::channel::kSweep);
  const auto images = decode_all<lasercam::image_t>(r.events, lasercam::channel::kCameraImage);
  ASSERT_EQ(sweeps.size(), 3u);
  ASSERT_EQ(images.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(sweeps[k].sweep_id, static_cast<int>(k));
    const auto n = std::count_if(scans.begin(), scans.end(), [&](const auto& s) { return s.sweep_id == static_cast<int>(k); });
    EXPECT_EQ(sweeps[k].nscans, n);
    EXPECT_GT(n, 40);  // 30 degrees at 20 deg/s: about 1.8 s of scans
    EXPECT_EQ(sweeps[k].image_utime, images[k].utime);
    EXPECT_EQ(images[k].sweep_id, static_cast<int>(k));
    EXPECT_LT(images[k].utime, sweeps[k].start_utime) << "taken at the limit before the sweep";
    EXPECT_NEAR(images[k].tilt_rad, sweeps[k].start_tilt_rad, 1e-3);
    ASSERT_GT(images[k].data.size(), 1000u);
    EXPECT_EQ(images[k].data[0], 0xFF);
    EXPECT_EQ(images[k].data[1], 0xD8);  // JPEG
    EXPECT_NEAR(std::abs(sweeps[k].end_tilt_rad - sweeps[k].start_tilt_rad), lasercam::deg_to_rad(30.0), 1e-4);
  }
}

TEST(Record, ScansMatchTheTruthFiles) {
  const Recording& r = corridor();
  const auto scans = decode_all<lasercam::laser_scan_t>(r.events, lasercam::channel::kLaserScan);
  const auto truth_scans = read_rows(r.truth + "/scans.csv", ',', true);
  ASSERT_EQ(truth_scans.size(), scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    EXPECT_EQ(static_cast<std::int64_t>(truth_scans[i][0]), scans[i].utime) << i;
    EXPECT_NEAR(truth_scans[i][1], scans[i].tilt_mid_rad, 1e-6) << i;
  }
  EXPECT_TRUE(std::filesystem::exists(r.truth + "/rig.yaml"));
  EXPECT_FALSE(std::filesystem::exists(r.truth + "/odometry.tum"));
  EXPECT_EQ(read_rows(r.truth + "/poses.tum", ' ', false).size(), 3u);
}

// Every beam against a ray cast from the truth: the pose from poses.tum, the tilt from the
// trapezoid between sweeps.csv's start and end (the scene's ramp velocity and acceleration).
TEST(Record, EveryBeamAgreesWithARayCastFromTheTruthPose) {
  const Recording& r = corridor();
  const sim::Scene& s = r.scene;
  const sim::RayCaster caster(s);
  const auto scans = decode_all<lasercam::laser_scan_t>(r.events, lasercam::channel::kLaserScan);
  const auto sweeps = read_rows(r.truth + "/sweeps.csv", ',', true);
  const auto poses = read_rows(r.truth + "/poses.tum", ' ', false);
  ASSERT_EQ(sweeps.size(), 3u);
  ASSERT_EQ(poses.size(), 3u);
  std::vector<sim::TiltMotion> motion;
  std::vector<Isometry> T_world_base;
  for (std::size_t k = 0; k < 3; ++k) {
    const double t0 = (sweeps[k][1] - static_cast<double>(kStart)) * 1e-6;
    sim::TiltMotion m(sweeps[k][3]);
    m.reset(t0, sweeps[k][3]);
    const double end = m.ramp_to(t0, sweeps[k][4], s.powercube.ramp_velocity, s.powercube.ramp_acceleration);
    EXPECT_NEAR(end, (sweeps[k][2] - static_cast<double>(kStart)) * 1e-6, 2e-6) << "the trapezoid's end";
    motion.push_back(m);
    Isometry T = Isometry::Identity();
    T.translation() = Eigen::Vector3d(poses[k][1], poses[k][2], poses[k][3]);
    T.linear() = Eigen::Quaterniond(poses[k][7], poses[k][4], poses[k][5], poses[k][6]).toRotationMatrix();
    T_world_base.push_back(s.poses.front().T_world_base * T);
  }
  const double sigma = s.laser.range_noise_m;
  const double h = 0.5 * s.laser.beam_divergence_rad;
  std::int64_t checked = 0, skipped = 0, no_return = 0, straddling = 0;
  double worst = 0.0;
  for (const auto& scan : scans) {
    if (scan.sweep_id < 0) continue;
    for (int j = 0; j < scan.nbeams; ++j) {
      const double tj = (static_cast<double>(scan.utime - kStart)) * 1e-6 +
                        (j % scan.interlace) * static_cast<double>(scan.revolution_s) +
                        (j / scan.interlace) * static_cast<double>(scan.beam_dt_s);
      // The robot is at pose k until sweep k's move ends (docs/simulator.md): the last scan
      // of a sweep can straddle the switch. The arm rests at the sweep's end tilt after it.
      std::size_t k = 0;
      for (std::size_t w = 0; w < sweeps.size(); ++w) {
        if ((sweeps[w][2] - static_cast<double>(kStart)) * 1e-6 <= tj) k = w + 1;
      }
      const std::size_t pose = std::min<std::size_t>(k, 2);
      const std::size_t m = std::min<std::size_t>(static_cast<std::size_t>(scan.sweep_id), 2);
      if (pose != m) ++straddling;
      // Before the move starts (the daemon opens the sweep when it decides on the FRAMP) the
      // arm rests at the start tilt.
      const double t_move = (sweeps[m][1] - static_cast<double>(kStart)) * 1e-6;
      const Isometry T = T_world_base[pose] * s.rig.T_base_arm(motion[m].position(std::max(tj, t_move))) *
                         s.rig.T_arm_laser;
      const double a = static_cast<double>(scan.start_angle_rad) + j * static_cast<double>(scan.angle_step_rad);
      auto ray = [&](double da, double de) {
        return Eigen::Vector3d(T.linear() * Eigen::Vector3d(std::cos(a + da) * std::cos(de),
                                                            std::sin(a + da) * std::cos(de), std::sin(de)));
      };
      const auto hit = caster.cast(T.translation(), ray(0, 0), 80.0);
      // The footprint on a depth edge measures a blend (mixed pixels): not a clean ray.
      bool edge = !hit;
      for (const auto& [da, de] : {std::pair{-h, 0.0}, {h, 0.0}, {0.0, -0.7 * h}, {0.0, 0.7 * h}}) {
        const auto sub = caster.cast(T.translation(), ray(da, de), 80.0);
        if (!sub || !hit || std::abs(sub->distance - hit->distance) > 0.05) edge = true;
      }
      if (hit && std::abs(hit->normal.dot(ray(0, 0))) < 0.05) edge = true;  // grazing
      if (edge) {
        ++skipped;
        continue;
      }
      const std::size_t uj = static_cast<std::size_t>(j);
      if (hit->distance > 16.0) {
        EXPECT_NE(scan.code[uj], kValid) << "beyond the 16 m of mode 3";
        ++no_return;
        continue;
      }
      ASSERT_EQ(scan.code[uj], kValid) << "scan " << scan.seq << " beam " << j;
      const double err = std::abs(static_cast<double>(scan.range_m[uj]) - hit->distance);
      worst = std::max(worst, err);
      EXPECT_LT(err, 5.0 * sigma + 0.0005) << "scan " << scan.seq << " beam " << j << " at " << hit->distance << " m";
      ++checked;
    }
  }
  EXPECT_GT(checked, 40000);
  EXPECT_LT(static_cast<double>(skipped), 0.15 * static_cast<double>(checked + skipped));
  EXPECT_GT(worst, 2.0 * sigma) << "the range noise is there";
  RecordProperty("beams_checked", std::to_string(checked));
  RecordProperty("beams_skipped", std::to_string(skipped));
  EXPECT_GT(straddling, 0) << "the last scan of a sweep ends after the pose switch";
  EXPECT_LT(straddling, 3 * 361);
  (void)no_return;
}

TEST(Record, TheWorkstationAssemblesItsSweepsOntoTheSurfaces) {
  const Recording& r = corridor();
  auto log = lasercam::ws::read_log(r.log);
  ASSERT_TRUE(log) << log.error().message;
  EXPECT_FALSE(log->damaged());
  auto set = lasercam::ws::assemble_sweeps(*log);
  ASSERT_TRUE(set) << set.error().message;
  EXPECT_TRUE(set->problems.empty());
  ASSERT_EQ(set->sweeps.size(), 3u);
  const sim::Scene& s = r.scene;
  const sim::RayCaster caster(s);
  for (const auto& sw : set->sweeps) {
    EXPECT_TRUE(sw.closed);
    ASSERT_TRUE(sw.image);
    EXPECT_TRUE(sw.image->is_jpeg());
    EXPECT_TRUE(sw.reference_is_image);
    ASSERT_GT(sw.cloud.size(), 15000u);
    const Isometry T = s.pose(sw.id).T_world_base * s.rig.T_base_arm(sw.reference_tilt_rad);
    std::size_t near = 0;
    for (const auto& p : sw.cloud.xyz) {
      if (caster.distance_to_surface(T * p.cast<double>()) < 0.05) ++near;
    }
    EXPECT_GT(static_cast<double>(near), 0.99 * static_cast<double>(sw.cloud.size())) << "sweep " << sw.id;
  }
}

TEST(Record, SameSeedSameLog) {
  const Recording& r = corridor();
  sim::RecordOptions o;
  o.log_path = r.dir + "/again.lcmlog";
  o.sweeps = 3;
  o.start_utime = kStart;
  auto sum = sim::record_offline(r.scene, o);
  ASSERT_TRUE(sum) << sum.error().message;
  std::ifstream a(r.log, std::ios::binary), b(o.log_path, std::ios::binary);
  const std::string sa((std::istreambuf_iterator<char>(a)), {}), sb((std::istreambuf_iterator<char>(b)), {});
  EXPECT_EQ(sa.size(), sb.size());
  EXPECT_TRUE(sa == sb);
}

// A scene with [odometry]: ODOMETRY at its rate, what odometry.tum says was published, the
// drift model's poses (within the white noise) and covariances; no images with --no-images.
namespace {
// The loop scene (it has [odometry]) recorded without images: its first `sweeps` sweeps.
sim::RecordOptions record_loop(const sim::Scene& scene, const std::string& name, int sweeps) {
  const std::string dir = scratch(name);
  sim::RecordOptions o;
  o.log_path = dir + "/loop.lcmlog";
  o.truth_dir = dir + "/truth";
  o.sweeps = sweeps;
  o.images = false;
  o.start_utime = kStart;
  auto sum = sim::record_offline(scene, o);
  EXPECT_TRUE(sum) << sum.error().message;
  return o;
}
}  // namespace

TEST(Record, OdometryWhenTheSceneHasIt) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  const sim::RecordOptions o = record_loop(*s, "record-loop", 2);
  ASSERT_FALSE(::testing::Test::HasFailure());
  const auto events = read_events(o.log_path);
  const auto odo = decode_all<lasercam::odometry_t>(events, lasercam::channel::kOdometry);
  EXPECT_TRUE(decode_all<lasercam::image_t>(events, lasercam::channel::kCameraImage).empty());
  const auto sweeps = decode_all<lasercam::sweep_t>(events, lasercam::channel::kSweep);
  ASSERT_EQ(sweeps.size(), 2u);
  EXPECT_EQ(sweeps[0].image_utime, 0);
  ASSERT_GT(odo.size(), 40u);
  for (auto d : intervals(odo)) EXPECT_EQ(d, 100'000);  // 10 Hz
  const auto rows = read_rows(o.truth_dir + "/odometry.tum", ' ', false);
  ASSERT_EQ(rows.size(), odo.size());
  const sim::OdometrySimulator model(*s, *s->odometry);
  const double noise = s->odometry->noise_m;
  for (std::size_t i = 0; i < odo.size(); ++i) {
    const auto& m = odo[i];
    EXPECT_EQ(m.seq, static_cast<std::int64_t>(i));
    EXPECT_EQ(m.frame, "odom");
    EXPECT_NEAR(rows[i][0], static_cast<double>(m.utime) * 1e-6, 1e-6);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(rows[i][1 + c], m.position[c], 1e-8);
    const double qn = std::hypot(std::hypot(m.orientation[0], m.orientation[1]), std::hypot(m.orientation[2], m.orientation[3]));
    EXPECT_NEAR(qn, 1.0, 1e-12);
    // The pose in force: before sweep 0 ends, pose 0; after, pose 1; ...
    int k = 0;
    for (const auto& sw : sweeps) k += m.utime >= sw.end_utime ? 1 : 0;
    const auto& p = model.drifted(k);
    // The message is the drifted pose with white noise applied in the base frame:
    // T_drift^-1 * T_msg is that noise alone.
    Isometry T_msg = Isometry::Identity();
    T_msg.translation() = Eigen::Vector3d(m.position[0], m.position[1], m.position[2]);
    T_msg.linear() = Eigen::Quaterniond(m.orientation[0], m.orientation[1], m.orientation[2], m.orientation[3])
                         .normalized().toRotationMatrix();
    const Isometry N = p.T_odom_base.inverse() * T_msg;
    for (int c = 0; c < 3; ++c) EXPECT_LT(std::abs(N.translation()[c]), 6.0 * noise) << i;
    EXPECT_LT(Eigen::AngleAxisd(N.linear()).angle(), 6.0 * std::sqrt(3.0) * s->odometry->noise_rad) << i;
    // Its covariance: the drift's, plus the noise moved into the odometry frame.
    sim::Matrix6 white = sim::Matrix6::Zero();
    white.diagonal() << Eigen::Vector3d::Constant(noise * noise),
        Eigen::Vector3d::Constant(s->odometry->noise_rad * s->odometry->noise_rad);
    const sim::Matrix6 A = sim::adjoint(p.T_odom_base);
    const sim::Matrix6 want = p.covariance + A * white * A.transpose();
    for (int a = 0; a < 36; ++a) EXPECT_NEAR(m.covariance[a], want(a / 6, a % 6), 1e-12) << i << " " << a;
  }
  EXPECT_GT(odo.back().covariance[0], odo.front().covariance[0]) << "uncertainty grows after the first step";
}

// The workstation's odometry at each sweep (ws/odometry.hpp) on a recorded log: the mean of
// the readings taken while the robot stood, nearer the drifted pose than one reading is,
// with their jitter measured as reading_noise; and the relative motion's covariance holds
// both sweeps' noise, so the error between two sweeps is consistent with it.
TEST(Record, TheWorkstationAveragesTheOdometryOfEachSweep) {
  auto s = sim::load_scene(kScenes + "/loop.toml");
  ASSERT_TRUE(s) << s.error().message;
  const sim::RecordOptions o = record_loop(*s, "record-loop-odometry", 8);
  ASSERT_FALSE(::testing::Test::HasFailure());
  auto log = lasercam::ws::read_log(o.log_path);
  ASSERT_TRUE(log) << log.error().message;
  auto set = lasercam::ws::assemble_sweeps(*log, {});
  ASSERT_TRUE(set) << set.error().message;
  ASSERT_EQ(set->sweeps.size(), 8u);
  const auto at = lasercam::ws::odometry_at_sweeps(*log, set->sweeps);
  ASSERT_EQ(at.size(), 8u);
  const sim::OdometrySimulator model(*s, *s->odometry);
  const double noise_m = s->odometry->noise_m, noise_rad = s->odometry->noise_rad;
  double d2 = 0.0;
  for (std::size_t k = 0; k < at.size(); ++k) {
    ASSERT_TRUE(at[k]) << k;
    const auto& p = *at[k];
    EXPECT_GE(p.readings, 10) << k << ": a sweep lasts seconds at 10 Hz";
    // In the base frame: the mean is off by the noise over the square root of the readings.
    const Isometry E = model.drifted(static_cast<int>(k)).T_odom_base.inverse() * p.T_odom_base;
    const double sigma_mean = noise_m / std::sqrt(static_cast<double>(p.readings));
    EXPECT_LT(E.translation().norm(), 4.0 * std::sqrt(3.0) * sigma_mean) << k;
    EXPECT_LT(Eigen::AngleAxisd(E.linear()).angle(),
              4.0 * std::sqrt(3.0) * noise_rad / std::sqrt(static_cast<double>(p.readings))) << k;
    // reading_noise: the jitter's variance over the readings (a sample variance of 10-20
    // readings: within a factor of 3), its trace invariant under the frame change of rotation.
    const double var_t = p.reading_noise.topLeftCorner<3, 3>().trace() / 3.0;
    const double var_r = p.reading_noise.bottomRightCorner<3, 3>().trace() / 3.0;
    EXPECT_GT(var_r, noise_rad * noise_rad / p.readings / 3.0) << k;
    EXPECT_LT(var_r, 3.0 * noise_rad * noise_rad / p.readings) << k;
    EXPECT_GT(var_t, noise_m * noise_m / p.readings / 3.0) << k;
    if (k == 0) continue;
    // Sweep k in sweep k-1's frame against the drift alone: its error under the covariance.
    const auto rel = lasercam::ws::odometry_between(*at[k - 1], p);
    const Isometry drift = model.drifted(static_cast<int>(k) - 1).T_odom_base.inverse() *
                           model.drifted(static_cast<int>(k)).T_odom_base;
    const Isometry Er = rel.T_odom_base * drift.inverse();
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = Er.translation();
    const Eigen::AngleAxisd aa(Er.linear());
    e.tail<3>() = aa.angle() * aa.axis();
    // The drift part of the covariance is zero in z, roll and pitch: only the readings' noise
    // is there, and without it this error would be hundreds of sigmas.
    Eigen::Matrix<double, 6, 6> C = rel.covariance;
    C.diagonal().array() += 1e-12;
    d2 += e.dot(C.ldlt().solve(e));
  }
  // Seven relative motions, six dimensions each, off by the readings' noise alone (the drift
  // is the reference here): at most a chi-square of 42 degrees of freedom, well under 100
  // (11.8 when this was written; over 2 million without the readings' noise).
  EXPECT_LT(d2, 100.0);
}

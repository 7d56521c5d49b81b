#include "lasercam/sim/truth.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>

namespace lasercam::sim {
namespace {
cv::Mat mat4(const Isometry& T) {
  cv::Mat m(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m.at<double>(r, c) = T.matrix()(r, c);
  }
  return m;
}
}  // namespace

Result<void> write_rig_yaml(const std::string& path, const Scene& s) {
  try {
    cv::FileStorage fs(path, cv::FileStorage::WRITE);
    if (!fs.isOpened()) return fail(path, ": cannot write");
    const CameraModel& c = s.camera;
    cv::Mat K = (cv::Mat_<double>(3, 3) << c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1);
    cv::Mat D(1, 5, CV_64F);
    for (int i = 0; i < 5; ++i) D.at<double>(0, i) = c.distortion[static_cast<std::size_t>(i)];
    fs << "camera_matrix" << K;
    fs << "distortion_coefficients" << D;
    fs << "image_width" << c.width;
    fs << "image_height" << c.height;
    fs << "T_camera_arm" << mat4(c.T_camera_arm);
    // The laser's TRUE mount; the nominal one is what the daemon is configured with.
    fs << "T_arm_laser" << mat4(s.T_arm_laser_true());
    fs << "T_arm_laser_nominal" << mat4(s.rig.T_arm_laser);
    cv::Mat axis = (cv::Mat_<double>(3, 1) << s.rig.tilt_axis.x(), s.rig.tilt_axis.y(),
                    s.rig.tilt_axis.z());
    fs << "tilt_axis" << axis;
    // [rig_error] (sign conventions: RigError, docs/simulator.md): encoder = true +
    // encoder_zero + s * backlash / 2; encoder(t) = commanded(t - following_lag); range
    // measured = true + bias (+ incidence term); image stamp = true exposure + latency.
    const RigError& e = s.rig_error;
    fs << "encoder_zero_rad" << e.encoder_zero_rad;
    fs << "backlash_rad" << e.backlash_rad;
    fs << "following_lag_s" << e.following_lag_s;
    fs << "camera_latency_s" << e.camera_latency_s;
    fs << "range_bias_m" << e.range_bias_m;
    fs << "range_bias_incidence_m" << e.range_bias_incidence_m;
    fs << "range_bias_retro_m" << e.range_bias_retro_m;
    fs.release();
  } catch (const cv::Exception& e) {
    return fail(path, ": ", e.what());
  }
  return ok();
}

Rig true_rig(const Scene& s) {
  Rig r = s.rig;
  r.T_arm_laser = s.T_arm_laser_true();
  r.encoder_offset_rad = s.rig_error.encoder_zero_rad;
  r.backlash_rad = s.rig_error.backlash_rad;
  return r;
}

Result<void> write_true_rig_toml(const std::string& path, const Scene& s) {
  std::ofstream f(path);
  f << rig_toml(true_rig(s),
                "The simulated robot's TRUE rig: the scene's [rig] with the true laser mount, encoder\n"
                "zero and backlash of its [rig_error] (lasercam-sim --truth). Give it to any --rig to\n"
                "isolate a stage from the rig's errors; the following lag, range bias and camera\n"
                "latency are not rig keys and stay in the data.");
  if (!f) return fail(path, ": cannot write");
  return ok();
}

TruthWriter::~TruthWriter() {
  for (std::FILE* f : {scans_, sweeps_, poses_, odometry_}) {
    if (f) std::fclose(f);
  }
}

Utime TruthWriter::utime(double t) const {
  return clock_.from_monotonic_us(static_cast<std::int64_t>(std::llround(t * 1e6)));
}

Result<void> TruthWriter::open(const std::string& dir, const Scene& scene, const DaemonClock& clock) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return fail(dir, ": ", ec.message());
  scene_ = &scene;
  clock_ = clock;
  if (auto r = write_rig_yaml(dir + "/rig.yaml", scene); !r) return r;
  if (auto r = write_true_rig_toml(dir + "/rig.toml", scene); !r) return r;
  scans_ = std::fopen((dir + "/scans.csv").c_str(), "w");
  sweeps_ = std::fopen((dir + "/sweeps.csv").c_str(), "w");
  poses_ = std::fopen((dir + "/poses.tum").c_str(), "w");
  if (!scans_ || !sweeps_ || !poses_) return fail(dir, ": cannot create the truth files");
  std::fprintf(scans_, "utime_first_beam,tilt_mid_rad,sweep,true_tilt_mid_rad\n");
  std::fprintf(sweeps_, "sweep,start_utime,end_utime,start_tilt_rad,end_tilt_rad,pose\n");
  if (scene.odometry) {
    odometry_ = std::fopen((dir + "/odometry.tum").c_str(), "w");
    if (!odometry_) return fail(dir, "/odometry.tum: cannot create");
    std::fprintf(odometry_, "# utime (s, daemon clock) tx ty tz qx qy qz qw: each ODOMETRY message, base in the '%s' frame (the first pose's base frame)\n",
                 scene.odometry->frame.c_str());
  }
  std::fprintf(poses_, "# sweep start (s, daemon clock) tx ty tz qx qy qz qw: base in the first sweep's base frame\n");
  return ok();
}

void TruthWriter::scan(const ScanTruth& s) {
  if (!scans_) return;
  std::fprintf(scans_, "%lld,%.9f,%d,%.9f\n", static_cast<long long>(utime(s.first_beam_time)),
               s.tilt_mid, s.sweep, s.true_tilt_mid);
}

void TruthWriter::sweeps(const World& world, double t) {
  if (!sweeps_) return;
  const auto& all = world.sweeps();
  while (written_ < all.size() && all[written_].end <= t) {
    const SweepRecord& s = all[written_];
    std::fprintf(sweeps_, "%d,%lld,%lld,%.9f,%.9f,%d\n", s.index,
                 static_cast<long long>(utime(s.start)), static_cast<long long>(utime(s.end)),
                 s.start_tilt, s.end_tilt, s.pose);
    const Isometry T = scene_->pose(0).T_world_base.inverse() * scene_->pose(s.pose).T_world_base;
    const Eigen::Quaterniond q(T.linear());
    const Eigen::Vector3d p = T.translation();
    std::fprintf(poses_, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
                 static_cast<double>(utime(s.start)) * 1e-6, p.x(), p.y(), p.z(), q.x(), q.y(),
                 q.z(), q.w());
    ++written_;
  }
}

void TruthWriter::odometry(double t, const Isometry& T) {
  if (!odometry_) return;
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  std::fprintf(odometry_, "%.6f %.9f %.9f %.9f %.9f %.9f %.9f %.9f\n",
               static_cast<double>(utime(t)) * 1e-6, p.x(), p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
}

void TruthWriter::flush() {
  for (std::FILE* f : {scans_, sweeps_, poses_, odometry_}) {
    if (f) std::fflush(f);
  }
}

}  // namespace lasercam::sim

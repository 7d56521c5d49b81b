// libFuzzer target: ws::read_calibration (OpenCV FileStorage YAML: calib.yaml and the
// simulator's rig.yaml) on arbitrary file bytes, written to a memfd first since the reader
// takes a path. Invariants (calibration.hpp): a calibration read has positive focal lengths,
// a bottom-right 1, positive image size, 4/5/8/12/14 finite distortion coefficients and a
// rigid T_camera_arm; written back and read again it is the same calibration.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "lasercam/ws/calibration.hpp"
#include "memfile.hpp"

namespace ws = lasercam::ws;

namespace {
// A broken invariant: names the line that checks it, then aborts (libFuzzer: a crash).
void check(bool ok, int line = __builtin_LINE()) {
  if (ok) return;
  std::fprintf(stderr, "%s:%d: invariant broken\n", __FILE__, line);
  std::abort();
}

bool rigid(const lasercam::Isometry& T) {
  const Eigen::Matrix3d R = T.linear();
  return T.matrix().allFinite() && (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
         std::abs(R.determinant() - 1.0) < 1e-6;
}

void check_calibration(const ws::Calibration& c) {
  const ws::CameraModel& cam = c.camera;
  check(cam.K.allFinite() && cam.K(0, 0) > 0 && cam.K(1, 1) > 0 && cam.K(2, 2) == 1.0);
  check(cam.width > 0 && cam.height > 0);
  const std::size_t nd = cam.distortion.size();
  check(nd == 4 || nd == 5 || nd == 8 || nd == 12 || nd == 14);
  for (double d : cam.distortion) check(std::isfinite(d));
  check(rigid(c.T_camera_arm));
  if (c.T_arm_laser) check(rigid(*c.T_arm_laser));
  check(ws::parse_calibration_method(ws::calibration_method_name(c.method)) == c.method);
  check(c.homography.has_value() == (c.method == ws::CalibrationMethod::kHomography));
  if (c.homography) check(c.homography->focal_px > 0 && c.homography->H.allFinite());
}

bool close(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  // FileStorage prints doubles with 16 significant digits.
  return ((a - b).array().abs() <= 1e-12 * (1.0 + a.array().abs())).all();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static lasercam::fuzz::MemFile in("fuzz-calib-in");
  static lasercam::fuzz::MemFile out("fuzz-calib-out");
  auto calib = ws::read_calibration(in.write(data, size));
  if (!calib) {
    check(!calib.error().message.empty());
    return 0;
  }
  check_calibration(*calib);
  const std::string& path = out.write(nullptr, 0);
  check(ws::write_calibration(*calib, path).has_value());
  auto back = ws::read_calibration(path);
  check(back.has_value());
  check_calibration(*back);
  check(close(back->camera.K, calib->camera.K));
  check(back->camera.width == calib->camera.width && back->camera.height == calib->camera.height);
  check(back->camera.distortion.size() == calib->camera.distortion.size());
  check(back->method == calib->method && back->n_correspondences == calib->n_correspondences);
  check(back->T_arm_laser.has_value() == calib->T_arm_laser.has_value());
  return 0;
}

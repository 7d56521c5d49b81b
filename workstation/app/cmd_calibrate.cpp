// `lasercam calibrate LOG`: T_camera_arm from the retro-reflective targets seen in the log's
// sweeps and their images (docs/calibration.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/session.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::string log;
  std::string method = "pnp";
  std::string camera;
  std::string out;
  std::string report;
  std::string rig;
  std::vector<std::string> hues;
  int s_min = -1;
  int v_min = -1;
  int laser_threshold = -1;
  double tolerance_px = -1;
} opts;

ws::calib::Options calib_options() {
  ws::calib::Options o;
  if (!opts.hues.empty()) {
    o.hsv.hues.clear();
    for (const std::string& h : opts.hues) {
      int lo = 0, hi = 0;
      if (std::sscanf(h.c_str(), "%d:%d", &lo, &hi) != 2 || lo < 0 || hi > 180 || lo > hi) {
        throw CommandError(exit_code::kUsage, "--hue " + h + ": expected LO:HI with 0 <= LO <= HI <= 180");
      }
      o.hsv.hues.push_back({lo, hi});
    }
  }
  if (opts.s_min >= 0) o.hsv.s_min = opts.s_min;
  if (opts.v_min >= 0) o.hsv.v_min = opts.v_min;
  if (opts.laser_threshold >= 0) o.laser_grey_threshold = opts.laser_threshold;
  if (opts.tolerance_px > 0) o.match_tolerance_px = opts.tolerance_px;
  return o;
}

void print_summary(const ws::calib::Solution& s) {
  const auto& c = s.calibration;
  std::printf("method %s: %d correspondences from %zu capture(s), rms %.3f px, held-out rms %.3f px\n",
              s.method.c_str(), c.n_correspondences, s.captures.size(), c.rms_px, c.heldout_rms_px);
  const Eigen::Matrix4d M = c.T_camera_arm.matrix();
  std::printf("T_camera_arm:\n");
  for (int r = 0; r < 4; ++r) std::printf("  % .6f % .6f % .6f % .6f\n", M(r, 0), M(r, 1), M(r, 2), M(r, 3));
  for (const ws::calib::Residual& r : s.residuals) {
    std::printf("  capture %d reflector %d -> blob %d: %.2f px", r.capture, r.reflector, r.blob, r.error_px());
    if (r.heldout_px >= 0) std::printf(" (held out %.2f px)", r.heldout_px);
    std::printf("\n");
  }
}

// The camera's time offset (its stamps late of the true exposure) matters only as far as the
// arm moved between the true exposure and the stamp. The daemon takes each image while the
// arm rests at a limit, so the offset is seen only as a window of offsets that change no
// capture's tilt by more than kOffsetTolDeg: within it the offset needs no calibration (and
// no image can measure it); beyond it, or with images taken in motion, it would have to be
// estimated, which this command does not do yet (docs/calibration.md, "Camera time offset").
constexpr double kOffsetTolDeg = 0.01;
void print_time_offset(const ws::TiltTrack& tilt, const std::vector<std::int64_t>& utimes) {
  if (tilt.size() < 2 || utimes.empty()) {
    std::printf("camera time offset: unknown (no tilt readings around the images)\n");
    return;
  }
  double before = 1e9, after = 1e9, rate = 0.0;
  for (std::int64_t u : utimes) {
    const auto w = tilt.still_window(static_cast<double>(u), deg_to_rad(kOffsetTolDeg), 1.0);
    before = std::min(before, w.before_s);
    after = std::min(after, w.after_s);
    rate = std::max(rate, w.rate_rad_s);
  }
  std::printf("camera time offset: not observable here, and harmless from %+.0f to %+.0f ms: the arm was still "
              "(within %.2f deg) over that range around every image (largest tilt rate at an image %.2f deg/s)\n",
              -after * 1e3, before * 1e3, kOffsetTolDeg, rad_to_deg(rate));
  if (before < 0.02 || after < 0.02) {
    std::printf("warning: an image was taken with the arm moving: a camera time offset of 20 ms would move that "
                "capture's tilt by more than %.2f deg, and this calibration does not estimate the offset\n",
                kOffsetTolDeg);
  }
}

int run(const GlobalOptions& g) {
  if (opts.method != "pnp" && opts.method != "homography") {
    throw CommandError(exit_code::kUsage, "--method must be pnp or homography");
  }
  // The rig first (lasercam::load_rig, the one rig reader), so that a bad --rig fails before
  // anything else; then the camera intrinsics, which the log does not carry: --camera, else
  // the --rig TOML's [camera] table.
  ws::SessionOptions session_options;
  std::optional<ws::CameraModel> camera;
  if (!opts.rig.empty()) {
    auto rig = ws::load_rig(opts.rig);
    if (!rig) throw CommandError(exit_code::kBadInput, rig.error().message);
    session_options.sweeps.rig = *rig;
    auto rig_camera = ws::read_rig_camera(opts.rig);
    if (!rig_camera) throw CommandError(exit_code::kBadInput, rig_camera.error().message);
    camera = *rig_camera;
  }
  if (!opts.camera.empty()) {
    auto cam = ws::read_camera_model(opts.camera);
    if (!cam) throw CommandError(exit_code::kBadInput, cam.error().message);
    camera = *cam;
  }
  if (!camera && opts.method == "pnp") {
    throw CommandError(exit_code::kUsage,
                       "the pnp method needs the camera intrinsics and the log carries none: pass "
                       "--camera camera.yaml (from `lasercam intrinsics`, or a calib.yaml / the "
                       "simulator's rig.yaml), or a --rig TOML with a [camera] table (fx, fy, cx, cy, "
                       "width, height, distortion)");
  }

  auto session = ws::open_session(opts.log, session_options);
  if (!session) throw CommandError(exit_code::kBadInput, session.error().message);
  const ws::Log& log = session->log;
  const ws::SweepSet& set = session->sweeps;

  std::vector<ws::calib::Capture> captures;
  std::vector<std::string> skipped;
  const ws::TiltTrack tilt(log.tilts);
  std::vector<std::int64_t> capture_utime;
  for (const ws::Sweep& sw : set.sweeps) {
    if (!sw.image || !sw.reference_is_image) continue;
    const std::string label = "sweep " + std::to_string(sw.id);
    if (!sw.image->is_jpeg()) {
      skipped.push_back(label + ": image is not JPEG (pixel format " + std::to_string(sw.image->pixelformat) + ")");
      continue;
    }
    auto img = ws::decode_rgb(sw.image->data);
    if (!img) {
      skipped.push_back(label + ": " + img.error().message);
      continue;
    }
    if (camera && (img->width != camera->width || img->height != camera->height)) {
      throw CommandError(exit_code::kBadInput,
                         label + ": image is " + std::to_string(img->width) + "x" + std::to_string(img->height) +
                             " but the camera model is " + std::to_string(camera->width) + "x" +
                             std::to_string(camera->height));
    }
    captures.push_back({sw.cloud, std::move(*img), label});
    capture_utime.push_back(sw.image->utime);
  }
  if (!g.quiet) {
    std::fprintf(stderr, "%s: %zu sweeps, %zu with an image used\n", opts.log.c_str(), set.sweeps.size(),
                 captures.size());
    for (const auto& s : skipped) std::fprintf(stderr, "skipped %s\n", s.c_str());
    for (const auto& p : set.problems) std::fprintf(stderr, "sweeps: %s\n", p.c_str());
  }
  if (captures.empty()) {
    throw CommandError(exit_code::kCalibration, opts.log + ": no sweep with a camera image; the calibration "
                                                "needs at least one sweep whose image shows the targets");
  }

  // The command line's options, with the virtual image at the laser's angular step, centred
  // on the laser.
  ws::calib::Options options = calib_options();
  options.virtual_image.angular_res_rad = deg_to_rad(set.rig.resolution_cdeg / 100.0);
  options.virtual_image.origin_arm = set.rig.T_arm_laser.translation();
  const ws::calib::Solution s = opts.method == "pnp" ? ws::calib::calibrate_pnp(captures, *camera, options)
                                                     : ws::calib::calibrate_homography(captures, camera, options);
  if (!opts.report.empty()) {
    auto r = ws::write_files(opts.report, ws::calib::report_files(s, captures));
    if (!r) std::fprintf(stderr, "report: %s\n", r.error().message.c_str());
  }
  if (!s.ok()) {
    for (std::size_t i = 0; i < s.captures.size(); ++i) {
      std::fprintf(stderr, "%s: %zu reflector(s), %zu camera blob(s), %zu laser-image blob(s)\n",
                   s.captures[i].label.c_str(), s.captures[i].reflectors.size(), s.captures[i].blobs.size(),
                   s.captures[i].laser_blobs.size());
    }
    throw CommandError(exit_code::kCalibration, s.error + (opts.report.empty() ? "" : " (report in " + opts.report + ")"));
  }
  ws::Calibration cal = s.calibration;
  // The laser mount the camera was calibrated against: the camera's pose relative to the
  // laser (what colouring uses) is T_camera_arm * T_arm_laser.
  cal.T_arm_laser = set.rig.T_arm_laser;
  if (!camera) {
    cal.camera.width = captures.front().image.width;
    cal.camera.height = captures.front().image.height;
  }
  auto w = ws::write_calibration(cal, opts.out);
  if (!w) throw CommandError(exit_code::kFailure, w.error().message);
  if (!g.quiet) {
    print_summary(s);
    for (const auto& warn : s.warnings) std::fprintf(stderr, "warning: %s\n", warn.c_str());
    print_time_offset(tilt, capture_utime);
    std::printf("wrote %s\n", opts.out.c_str());
  }
  return exit_code::kOk;
}

const Registration reg{{
    "calibrate",
    "Calibrate the camera against the laser from retro-reflective targets in a log",
    [](CLI::App& c) {
      c.add_option("LOG", opts.log, "lcm-logger file with sweeps and images of the targets")->required();
      c.add_option("--method", opts.method, "pnp (6-DoF, default) or homography (the paper's)");
      c.add_option("--camera", opts.camera,
                   "camera intrinsics: camera.yaml from `lasercam intrinsics`, a calib.yaml or rig.yaml");
      c.add_option("--out", opts.out, "calibration file to write (OpenCV YAML)")->required();
      c.add_option("--report", opts.report, "directory for the report (PNGs, summary.json)");
      c.add_option("--rig", opts.rig, "rig TOML ([rig], optional [camera]) overriding the log's rig");
      c.add_option("--hue", opts.hues, "target hue range LO:HI (OpenCV 0..180), repeatable; default 0:35 165:180");
      c.add_option("--s-min", opts.s_min, "minimum HSV saturation of a target pixel (default 110)");
      c.add_option("--v-min", opts.v_min, "minimum HSV value of a target pixel (default 90)");
      c.add_option("--laser-threshold", opts.laser_threshold,
                   "grey level (0..255, reflectivity 3 = 255) of a reflector in the laser image (default 60)");
      c.add_option("--tolerance", opts.tolerance_px, "match tolerance in pixels (default 12)");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

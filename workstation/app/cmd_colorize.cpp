// `lasercam colorize`: colour laser points from the camera (docs/colour.md).
//
//   lasercam colorize LOG --calib calib.yaml --out DIR [--rig RIG.toml] [--format pcd|ply|las]
//       every sweep with an image, coloured in the arm frame at the image's tilt:
//       DIR/sweep_NNNN.pcd (or .ply, .las), and DIR/colorize.csv with the counts per sweep
//   lasercam colorize --cloud CLOUD --image IMAGE --calib calib.yaml --out OUT
//       any cloud (PCD, PLY or LAS, in the frame T_camera_arm maps from) with any image;
//       OUT's extension (.pcd, .ply, .las) is its format
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "cloud_option.hpp"
#include "commands.hpp"
#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::string log;
  std::string cloud;
  std::string image;
  std::string calib;
  std::string out;
  std::string rig;
  std::string format;  // LOG: the sweeps' format (default pcd); --cloud: OUT's extension
  bool no_occlusion = false;
  double splat_scale = -1.0;
  double depth_tol = -1.0;
  double depth_tol_per_m = -1.0;
  int capture = 0;
} opts;

ws::RgbImage to_rgb(const ws::calib::Image& img) {
  ws::RgbImage out(img.width, img.height);
  const std::size_t n = static_cast<std::size_t>(img.width) * img.height;
  for (std::size_t i = 0; i < n; ++i) {
    if (img.channels == 3) {  // OpenCV order: B G R
      out.data[3 * i + 0] = img.data[3 * i + 2];
      out.data[3 * i + 1] = img.data[3 * i + 1];
      out.data[3 * i + 2] = img.data[3 * i + 0];
    } else {
      out.data[3 * i + 0] = out.data[3 * i + 1] = out.data[3 * i + 2] = img.data[i];
    }
  }
  return out;
}

ws::ColourOptions colour_options() {
  ws::ColourOptions o;
  o.occlusion = !opts.no_occlusion;
  if (opts.splat_scale > 0) o.splat_scale = opts.splat_scale;
  if (opts.depth_tol >= 0) o.depth_tolerance_m = opts.depth_tol;
  if (opts.depth_tol_per_m >= 0) o.depth_tolerance_per_m = opts.depth_tol_per_m;
  return o;
}

ws::ColourResult colour_one(const ws::Cloud& cloud, const ws::RgbImage& img,
                            const ws::Calibration& cal, const ws::ColourOptions& o,
                            const Eigen::Vector3d& laser_origin_arm, const std::string& what) {
  if (cal.method == "homography") {
    if (!cal.homography) {
      throw CommandError(exit_code::kBadInput, opts.calib + ": method homography without a homography");
    }
    return ws::colorize_homography(cloud, img.view(), *cal.homography, o, laser_origin_arm);
  }
  if (img.width != cal.camera.width || img.height != cal.camera.height) {
    throw CommandError(exit_code::kBadInput,
                       what + ": image is " + std::to_string(img.width) + "x" + std::to_string(img.height) +
                           " but " + opts.calib + " is for " + std::to_string(cal.camera.width) + "x" +
                           std::to_string(cal.camera.height));
  }
  return ws::colorize(cloud, img.view(), cal.camera, cal.T_camera_arm, o);
}

void print_stats(const std::string& what, const ws::ColourStats& s) {
  std::printf("%s: %zu points, %zu coloured, %zu outside the image, %zu hidden (occluded); "
              "angular spacing %.3f deg\n",
              what.c_str(), s.n_points, s.n_coloured, s.n_outside, s.n_occluded,
              rad_to_deg(s.angular_spacing_rad));
}

int run_cloud(const GlobalOptions& g, const ws::Calibration& cal) {
  if (opts.image.empty()) throw CommandError(exit_code::kUsage, "--cloud needs --image");
  check_format_of_out(opts.format, opts.out);
  auto cloud = ws::read_cloud(opts.cloud);
  if (!cloud) throw CommandError(exit_code::kBadInput, cloud.error().message);
  auto img = ws::calib::read_image(opts.image);
  if (!img) throw CommandError(exit_code::kBadInput, img.error().message);
  ws::ColourOptions o = colour_options();
  o.capture = static_cast<std::uint16_t>(opts.capture);
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (cal.T_arm_laser) origin = cal.T_arm_laser->translation();
  const ws::ColourResult r = colour_one(*cloud, to_rgb(*img), cal, o, origin, opts.image);
  auto w = ws::write_cloud(opts.out, r.cloud);
  if (!w) throw CommandError(exit_code::kFailure, w.error().message);
  if (!g.quiet) {
    print_stats(opts.cloud, r.stats);
    std::printf("wrote %s\n", opts.out.c_str());
  }
  return r.stats.n_coloured > 0 ? exit_code::kOk : exit_code::kFailure;
}

int run_log(const GlobalOptions& g, const ws::Calibration& cal) {
  const ws::CloudFormat format = cloud_format_option(opts.format.empty() ? "pcd" : opts.format);
  ws::SweepOptions so;
  if (!opts.rig.empty()) {
    auto rig = load_rig(opts.rig);
    if (!rig) throw CommandError(exit_code::kBadInput, rig.error().message);
    so.rig = *rig;
  }
  auto log = ws::read_log(opts.log);
  if (!log) throw CommandError(exit_code::kBadInput, log.error().message);
  auto set = ws::assemble_sweeps(*log, so);
  if (!set) throw CommandError(exit_code::kBadInput, set.error().message);
  std::error_code ec;
  std::filesystem::create_directories(opts.out, ec);
  if (ec) throw CommandError(exit_code::kFailure, opts.out + ": " + ec.message());
  const std::string csv_path = (std::filesystem::path(opts.out) / "colorize.csv").string();
  std::ofstream csv(csv_path);
  if (!csv) throw CommandError(exit_code::kFailure, csv_path + ": cannot write");
  csv << "sweep,file,points,coloured,outside,occluded,angular_spacing_deg\n";
  const Eigen::Vector3d origin = set->rig.T_arm_laser.translation();
  std::size_t written = 0, skipped = 0;
  for (const ws::Sweep& sw : set->sweeps) {
    const std::string label = "sweep " + std::to_string(sw.id);
    if (!sw.image || !sw.reference_is_image) {
      ++skipped;
      continue;
    }
    auto img = ws::calib::decode_image(sw.image->data);
    if (!img) {
      std::fprintf(stderr, "%s: image: %s (skipped)\n", label.c_str(), img.error().message.c_str());
      ++skipped;
      continue;
    }
    ws::ColourOptions o = colour_options();
    o.capture = static_cast<std::uint16_t>(std::max(0, sw.id));
    const ws::ColourResult r = colour_one(sw.cloud, to_rgb(*img), cal, o, origin, label);
    char name[32];
    std::snprintf(name, sizeof name, "sweep_%04d.%s", sw.id, ws::cloud_extension(format));
    const std::string path = (std::filesystem::path(opts.out) / name).string();
    auto w = ws::write_cloud(path, r.cloud);
    if (!w) throw CommandError(exit_code::kFailure, w.error().message);
    csv << sw.id << ',' << name << ',' << r.stats.n_points << ',' << r.stats.n_coloured << ','
        << r.stats.n_outside << ',' << r.stats.n_occluded << ',' << rad_to_deg(r.stats.angular_spacing_rad)
        << '\n';
    if (!g.quiet) print_stats(label, r.stats);
    ++written;
  }
  if (!g.quiet) {
    for (const auto& p : set->problems) std::fprintf(stderr, "sweeps: %s\n", p.c_str());
    std::printf("%zu sweeps coloured into %s (%zu without an image skipped)\n", written,
                opts.out.c_str(), skipped);
  }
  if (written == 0) {
    throw CommandError(exit_code::kBadInput, opts.log + ": no sweep with a camera image to colour it");
  }
  return log->damaged() || !set->problems.empty() ? exit_code::kPartial : exit_code::kOk;
}

int run(const GlobalOptions& g) {
  if (opts.log.empty() == opts.cloud.empty()) {
    throw CommandError(exit_code::kUsage, "give either a LOG or --cloud CLOUD --image IMAGE");
  }
  auto cal = ws::read_calibration(opts.calib);
  if (!cal) throw CommandError(exit_code::kBadInput, cal.error().message);
  return opts.cloud.empty() ? run_log(g, *cal) : run_cloud(g, *cal);
}

const Registration reg{{
    "colorize",
    "Colour laser points from the camera (occlusion-aware, paper weights)",
    [](CLI::App& c) {
      c.add_option("LOG", opts.log, "lcm-logger file: colour every sweep with its image");
      c.add_option("--cloud", opts.cloud, "a cloud (PCD/PLY/LAS) in the frame T_camera_arm maps from");
      c.add_option("--image", opts.image, "the image for --cloud (JPEG, PNG)");
      c.add_option("--calib", opts.calib, "calibration file (calib.yaml, or the simulator's rig.yaml)")
          ->required();
      c.add_option("--out", opts.out, "LOG: output directory; --cloud: output cloud (.pcd/.ply/.las)")
          ->required();
      c.add_option("--format", opts.format,
                   "LOG: the sweeps' format, pcd (default), ply or las; --cloud: must match OUT's extension");
      c.add_option("--rig", opts.rig, "rig TOML ([rig]) overriding the log's rig");
      c.add_option("--capture", opts.capture, "capture index written with --cloud (default 0)");
      c.add_flag("--no-occlusion", opts.no_occlusion, "plain projection: no depth buffer");
      c.add_option("--splat-scale", opts.splat_scale,
                   "depth-buffer disc radius in angular spacings (default 0.75)");
      c.add_option("--depth-tolerance", opts.depth_tol, "depth tolerance at range 0, m (default 0.03)");
      c.add_option("--depth-tolerance-per-m", opts.depth_tol_per_m,
                   "growth of the depth tolerance per metre of depth (default 0.02)");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

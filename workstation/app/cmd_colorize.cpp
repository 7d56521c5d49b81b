// `lasercam colorize`: colour laser points from the camera (docs/colour.md).
//
//   lasercam colorize LOG --calib calib.yaml --out DIR [--rig RIG.toml] [--format pcd|ply|las]
//       every sweep with an image, coloured in the arm frame at the image's tilt:
//       DIR/sweep_NNNN.pcd (or .ply, .las), and DIR/colorize.csv with the counts per sweep;
//       each sweep's capture is its place among the log's sweeps, as in `map`
//       (ws::colour_sweep), and a calibration for another image size is an error (exit 3)
//   lasercam colorize --cloud CLOUD --image IMAGE --calib calib.yaml --out OUT
//       any cloud (PCD, PLY or LAS, in the frame T_camera_arm maps from) with any image;
//       OUT's extension (.pcd, .ply, .las) is its format
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include "cloud_option.hpp"
#include "commands.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/session.hpp"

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

ws::ColourOptions colour_options() {
  ws::ColourOptions o;
  o.occlusion = !opts.no_occlusion;
  if (opts.splat_scale > 0) o.splat_scale = opts.splat_scale;
  if (opts.depth_tol >= 0) o.depth_tolerance_m = opts.depth_tol;
  if (opts.depth_tol_per_m >= 0) o.depth_tolerance_per_m = opts.depth_tol_per_m;
  return o;
}

// One image and calibration, or a CommandError naming them (ws::colour_cloud).
ws::ColourResult colour_or_throw(Result<ws::ColourResult> r) {
  if (!r) throw CommandError(exit_code::kBadInput, r.error().message);
  return std::move(*r);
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
  auto img = ws::read_rgb(opts.image);
  if (!img) throw CommandError(exit_code::kBadInput, img.error().message);
  ws::ColourOptions o = colour_options();
  o.capture = static_cast<std::uint16_t>(opts.capture);
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  if (cal.T_arm_laser) origin = cal.T_arm_laser->translation();
  const ws::ColourResult r = colour_or_throw(ws::colour_cloud(*cloud, *img, cal, opts.calib, o, origin, opts.image));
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
  ws::SessionOptions so;
  so.rig_path = opts.rig;
  auto session = ws::open_session(opts.log, so);
  if (!session) throw CommandError(exit_code::kBadInput, session.error().message);
  const ws::Log& log = session->log;
  const ws::SweepSet& set = session->sweeps;
  std::error_code ec;
  std::filesystem::create_directories(opts.out, ec);
  if (ec) throw CommandError(exit_code::kFailure, opts.out + ": " + ec.message());
  const std::string csv_path = (std::filesystem::path(opts.out) / "colorize.csv").string();
  std::ofstream csv(csv_path);
  if (!csv) throw CommandError(exit_code::kFailure, csv_path + ": cannot write");
  csv << "sweep,file,points,coloured,outside,occluded,angular_spacing_deg\n";
  std::size_t written = 0, skipped = 0;
  for (std::size_t k = 0; k < set.sweeps.size(); ++k) {
    const ws::Sweep& sw = set.sweeps[k];
    const std::string label = "sweep " + std::to_string(sw.id);
    auto c = ws::colour_sweep(set, k, cal, opts.calib, colour_options());
    if (!c) throw CommandError(exit_code::kBadInput, c.error().message);
    if (!c->coloured) {
      if (c->has_image) std::fprintf(stderr, "%s: image: %s (skipped)\n", label.c_str(), c->skipped.c_str());
      ++skipped;
      continue;
    }
    const ws::ColourResult& r = *c->coloured;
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
    for (const auto& p : set.problems) std::fprintf(stderr, "sweeps: %s\n", p.c_str());
    std::printf("%zu sweeps coloured into %s (%zu without an image skipped)\n", written,
                opts.out.c_str(), skipped);
  }
  if (written == 0) {
    throw CommandError(exit_code::kBadInput, opts.log + ": no sweep with a camera image to colour it");
  }
  return log.damaged() || !set.problems.empty() ? exit_code::kPartial : exit_code::kOk;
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

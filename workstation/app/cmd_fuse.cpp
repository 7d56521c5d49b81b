// `lasercam fuse CLOUD --radius R [--min-neighbors K --max-radius R2] [--voxel V]
//  [--gain-compensation] --out OUT [--format pcd|ply|las]`: the paper's colour fusion
// (docs/colour.md). CLOUD and OUT are PCD, PLY or LAS, by extension.
#include <chrono>
#include <cstdio>

#include "cloud_option.hpp"
#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/fusion.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::string cloud;
  std::string out;
  std::string format;  // must agree with OUT's extension when given
  float radius = 0.0f;
  int min_neighbors = 0;
  float max_radius = 0.0f;
  float voxel = 0.0f;
  bool gain = false;
  bool keep_uncoloured = false;
  int threads = 0;
} opts;

int run(const GlobalOptions& g) {
  if (!(opts.radius > 0.0f) && !(opts.voxel > 0.0f)) {
    throw CommandError(exit_code::kUsage, "give --radius R (and/or --voxel V), in metres, > 0");
  }
  if (opts.min_neighbors > 0 && !(opts.max_radius > opts.radius)) {
    throw CommandError(exit_code::kUsage, "--min-neighbors needs --max-radius larger than --radius");
  }
  if (opts.gain && !(opts.radius > 0.0f)) {
    throw CommandError(exit_code::kUsage, "--gain-compensation needs --radius (its neighbourhood)");
  }
  check_format_of_out(opts.format, opts.out);
  auto in = ws::read_cloud(opts.cloud);
  if (!in) throw CommandError(exit_code::kBadInput, in.error().message);
  if (!in->has_colour()) {
    throw CommandError(exit_code::kBadInput,
                       opts.cloud + ": no colour (rgb and weight fields); colour it with `lasercam colorize`");
  }
  const auto t0 = std::chrono::steady_clock::now();
  ws::Cloud cloud = std::move(*in);
  if (opts.gain) {
    if (!cloud.has_capture()) {
      throw CommandError(exit_code::kBadInput,
                         opts.cloud + ": --gain-compensation needs the capture field (which image coloured each point)");
    }
    ws::GainOptions go;
    go.radius_m = opts.radius;
    go.threads = opts.threads;
    const ws::CaptureGains gains = ws::estimate_gains(cloud, go);
    cloud = ws::apply_gains(cloud, gains);
    if (!g.quiet) {
      std::printf("gain compensation: %zu overlapping capture pairs\n", gains.n_pairs);
      for (std::size_t k = 0; k < gains.gain.size(); ++k) {
        if (gains.n_overlap[k] == 0) continue;
        std::printf("  capture %zu: gain r %.3f g %.3f b %.3f (%zu overlap points)\n", k,
                    gains.gain[k][0], gains.gain[k][1], gains.gain[k][2], gains.n_overlap[k]);
      }
    }
  }
  ws::Cloud out;
  if (opts.voxel > 0.0f) {
    ws::VoxelFusion vf = ws::fuse_voxels(cloud, opts.voxel, opts.threads);
    out = std::move(vf.cloud);
    if (!g.quiet) {
      std::printf("voxel fusion (V = %.3f m): %zu points -> %zu voxels\n", opts.voxel, cloud.size(),
                  out.size());
    }
  } else {
    ws::FusionOptions fo;
    fo.radius_m = opts.radius;
    fo.min_neighbors = opts.min_neighbors;
    fo.max_radius_m = opts.max_radius;
    fo.colour_uncoloured = !opts.keep_uncoloured;
    fo.threads = opts.threads;
    ws::FusionStats st;
    out = ws::fuse(cloud, fo, &st);
    if (!g.quiet) {
      std::printf("fusion (r = %.3f m", opts.radius);
      if (opts.min_neighbors > 0) std::printf(", K = %d up to %.3f m", opts.min_neighbors, opts.max_radius);
      std::printf("): %zu points, %zu coloured in, %zu coloured out, %.1f neighbours on average",
                  st.n_points, st.n_coloured_in, st.n_coloured_out, st.mean_neighbours);
      if (opts.min_neighbors > 0) std::printf(", %zu grew, %zu short of K", st.n_grown, st.n_below_k);
      std::printf("\n");
    }
  }
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto w = ws::write_cloud(opts.out, out);
  if (!w) throw CommandError(exit_code::kFailure, w.error().message);
  if (!g.quiet) std::printf("wrote %s (%.2f s)\n", opts.out.c_str(), secs);
  return exit_code::kOk;
}

const Registration reg{{
    "fuse",
    "Colour fusion: weighted mean colour of each point's neighbours (the paper's)",
    [](CLI::App& c) {
      c.add_option("CLOUD", opts.cloud, "coloured cloud (PCD/PLY/LAS with colour[, weight, capture])")->required();
      c.add_option("--radius", opts.radius, "neighbourhood radius r, metres");
      c.add_option("--min-neighbors", opts.min_neighbors,
                   "dynamic radius: grow r until K coloured neighbours are inside");
      c.add_option("--max-radius", opts.max_radius, "dynamic radius: the largest radius R2, metres");
      c.add_option("--voxel", opts.voxel, "voxel variant: one point per voxel of this size, metres");
      c.add_flag("--gain-compensation", opts.gain,
                 "first estimate and remove a gain per capture from the points several captures see");
      c.add_flag("--keep-uncoloured", opts.keep_uncoloured,
                 "points without colour stay so (default: they take their neighbours' mean)");
      c.add_option("--threads", opts.threads, "threads (default: all cores)");
      c.add_option("--out", opts.out, "output cloud (.pcd, .ply or .las: the extension is the format)")->required();
      c.add_option("--format", opts.format, "pcd, ply or las: a check that OUT has this extension");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

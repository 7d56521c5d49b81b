// `lasercam sweeps LOG --out DIR [--rig RIG.toml] [--format pcd|ply|las]`: every sweep of a log
// as a cloud in the arm frame (docs/sweeps.md), with its image and a JSON summary.
//
// Exit codes: 0 all sweeps written from an intact log; 4 (partial) the log was damaged or a
// sweep could not be assembled, and what was valid was written; 3 (bad input) the log cannot
// be read, or nothing can be assembled (no rig in log or --rig, no LASER_SCAN, no TILT_STATE,
// no sweep); 1 an output could not be written; 2 a bad command line.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cloud_option.hpp"
#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/session.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::app {
namespace {

struct Options {
  std::string log;
  std::string out;
  std::string rig;
  std::string format = "pcd";
  bool no_tilt_interpolation = false;
  bool no_mixed_filter = false;
  double mixed_gap_m = 0.05;
  bool no_images = false;
  std::string frame = "arm";
} opts;

std::string sweep_name(int id) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "sweep_%04d", id);
  return buf;
}

void write_summary(const std::string& path, const ws::SweepSet& set, const ws::Log& log,
                   const std::vector<std::string>& files) {
  std::ofstream out(path);
  ws::JsonWriter j(out);
  j.begin_object();
  j.field("log", log.path);
  j.field("rig_source", set.rig_source);
  j.field("per_beam_tilt", !opts.no_tilt_interpolation);
  j.field("mixed_pixel_filter", !opts.no_mixed_filter);
  j.key("log_problems").begin_array();
  for (const auto& p : log.problems) j.value(ws::describe(p));
  j.end_array();
  j.key("problems").begin_array();
  for (const auto& p : set.problems) j.value(p);
  j.end_array();
  j.key("notes").begin_array();
  for (const auto& n : set.notes) j.value(n);
  j.end_array();
  j.key("sweeps").begin_array();
  for (std::size_t i = 0; i < set.sweeps.size(); ++i) {
    const ws::Sweep& s = set.sweeps[i];
    j.begin_object();
    j.field("id", s.id);
    j.field("file", files[i]);
    j.field("points", s.stats.points);
    j.field("scans", s.stats.scans);
    j.field("missing_scans", s.stats.missing_scans);
    j.field("grid_rows", s.cloud.grid_rows);
    j.field("grid_cols", s.cloud.grid_cols);
    j.field("beams", s.stats.beams);
    j.key("dropped_by_code").begin_array();
    for (auto c : s.stats.dropped_code) j.value(c);
    j.end_array();
    j.field("dropped_no_tilt", s.stats.dropped_no_tilt);
    j.field("mixed_removed", s.stats.mixed_removed);
    j.field("start_utime", s.start_utime);
    j.field("end_utime", s.end_utime);
    j.field("time_origin_utime", s.time_origin_utime);
    j.field("start_tilt_rad", s.start_tilt_rad);
    j.field("end_tilt_rad", s.end_tilt_rad);
    j.field("reference_tilt_rad", s.reference_tilt_rad);
    j.field("reference", s.reference_is_image ? "image" : "start tilt");
    j.field("tilt_min_rad", s.stats.tilt_min_rad);
    j.field("tilt_max_rad", s.stats.tilt_max_rad);
    j.field("max_tilt_gap_s", s.stats.max_tilt_gap_s);
    j.field("closed", s.closed);
    if (s.image) {
      j.key("image").begin_object();
      j.field("file", opts.no_images || !s.image->is_jpeg() ? "" : sweep_name(s.id) + ".jpg");
      j.field("utime", s.image->utime);
      j.field("width", s.image->width);
      j.field("height", s.image->height);
      j.field("tilt_rad", s.image->tilt_rad);
      j.field("bytes", s.image->data.size());
      j.end_object();
    } else {
      j.key("image").null();
    }
    j.end_object();
  }
  j.end_array();
  j.end_object();
}

int run(const GlobalOptions& g) {
  const ws::CloudFormat format = cloud_format_option(opts.format);
  if (opts.frame != "arm" && opts.frame != "base")
    throw CommandError(exit_code::kUsage, "--frame " + opts.frame + ": expected arm or base");

  ws::SessionOptions so;
  so.rig_path = opts.rig;
  so.sweeps.per_beam_tilt = !opts.no_tilt_interpolation;
  so.sweeps.mixed.enabled = !opts.no_mixed_filter;
  so.sweeps.mixed.min_gap_m = opts.mixed_gap_m;
  Progress reading("reading " + opts.log, 100, g);
  so.read.progress = [&](std::uint64_t done, std::uint64_t total) {
    reading.update(total ? static_cast<std::size_t>(100 * done / total) : 100);
  };
  Progress assembling("assembling sweeps", 100, g);
  so.before_assembly = [&](const ws::Log& log) {
    reading.finish();
    for (const auto& p : log.problems)
      std::cerr << "lasercam sweeps: " << opts.log << ": " << ws::describe(p) << "\n";
  };
  so.sweeps.progress = [&](std::size_t done, std::size_t total) {
    assembling.update(total ? 100 * done / total : 100);
  };
  auto session = ws::open_session(opts.log, so);
  reading.finish();
  assembling.finish();
  if (!session) throw CommandError(exit_code::kBadInput, session.error().message);
  const ws::Log& log = session->log;
  const ws::SweepSet& set = session->sweeps;
  for (const auto& p : set.problems) std::cerr << "lasercam sweeps: " << p << "\n";
  if (!g.quiet) {
    for (const auto& n : set.notes) std::cerr << "lasercam sweeps: note: " << n << "\n";
  }

  std::error_code ec;
  std::filesystem::create_directories(opts.out, ec);
  if (ec) throw CommandError(exit_code::kFailure, opts.out + ": cannot create: " + ec.message());

  std::vector<std::string> files;
  Progress writing("writing sweeps", set.sweeps.size(), g);
  for (std::size_t i = 0; i < set.sweeps.size(); ++i) {
    const ws::Sweep& s = set.sweeps[i];
    const std::string file = sweep_name(s.id) + "." + ws::cloud_extension(format);
    const std::string path = (std::filesystem::path(opts.out) / file).string();
    const ws::Cloud base_cloud = opts.frame == "base" ? ws::in_base_frame(s, s.cloud) : ws::Cloud{};
    const ws::Cloud& out = opts.frame == "base" ? base_cloud : s.cloud;
    auto w = ws::write_cloud(path, out);
    if (!w) throw CommandError(exit_code::kFailure, w.error().message);
    if (s.image && s.image->is_jpeg() && !opts.no_images) {
      const std::string jpg = (std::filesystem::path(opts.out) / (sweep_name(s.id) + ".jpg")).string();
      std::ofstream f(jpg, std::ios::binary);
      f.write(reinterpret_cast<const char*>(s.image->data.data()),
              static_cast<std::streamsize>(s.image->data.size()));
      if (!f) throw CommandError(exit_code::kFailure, jpg + ": write failed");
    }
    files.push_back(file);
    writing.update(i + 1);
  }
  writing.finish();
  write_summary((std::filesystem::path(opts.out) / "sweeps.json").string(), set, log, files);

  if (!g.quiet) {
    for (std::size_t i = 0; i < set.sweeps.size(); ++i) {
      const ws::Sweep& s = set.sweeps[i];
      std::uint64_t codes = 0;
      for (auto c : s.stats.dropped_code) codes += c;
      std::printf("sweep %d: %llu scans, %llu points (dropped: %llu range codes, %llu mixed, %llu no tilt), "
                  "tilt %.3f..%.3f rad, %s -> %s\n",
                  s.id, static_cast<unsigned long long>(s.stats.scans),
                  static_cast<unsigned long long>(s.stats.points), static_cast<unsigned long long>(codes),
                  static_cast<unsigned long long>(s.stats.mixed_removed),
                  static_cast<unsigned long long>(s.stats.dropped_no_tilt), s.stats.tilt_min_rad,
                  s.stats.tilt_max_rad, s.image ? "image" : "no image", files[i].c_str());
    }
    std::printf("%zu sweeps written to %s (rig from %s)\n", set.sweeps.size(), opts.out.c_str(),
                set.rig_source.c_str());
  }
  const bool partial = log.damaged() || !set.problems.empty();
  return partial ? exit_code::kPartial : exit_code::kOk;
}

const Registration reg{{
    "sweeps",
    "Rebuild every sweep of a log as a 3D cloud in the arm frame (PCD, PLY or LAS)",
    [](CLI::App& c) {
      c.add_option("LOG", opts.log, "lcm-logger file")->required();
      c.add_option("--out", opts.out, "output directory (sweep_NNNN.pcd|ply|las, .jpg, sweeps.json)")
          ->required();
      c.add_option("--rig", opts.rig, "rig TOML ([rig] table or parse_rig keys) overriding the log's LASERCAM_RIG");
      c.add_option("--format", opts.format, "pcd (binary), ply (binary) or las (1.4, point format 7; `lasercam formats`)")->capture_default_str();
      c.add_option("--frame", opts.frame,
                   "arm (at the reference tilt) or base (the robot's frame, what map registers)")
          ->capture_default_str();
      c.add_flag("--no-tilt-interpolation", opts.no_tilt_interpolation,
                 "every beam of a scan at the tilt of the scan's mid time (for comparison)");
      c.add_flag("--no-mixed-filter", opts.no_mixed_filter, "keep mixed pixels at depth edges");
      c.add_option("--mixed-gap", opts.mixed_gap_m, "mixed-pixel filter: minimum gap to both surfaces, metres")
          ->capture_default_str();
      c.add_flag("--no-images", opts.no_images, "do not write the sweeps' images");
      c.footer(
          "Exit status: 0 ok; 4 damaged log or skipped sweeps (the valid part is written); 3 log "
          "unreadable or nothing to assemble (no rig, LASER_SCAN, TILT_STATE or sweep); 1 write "
          "failed; 2 usage.");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

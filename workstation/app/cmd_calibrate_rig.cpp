// `lasercam calibrate-rig LOG... --out rig.toml [--report DIR] [--rig NOMINAL.toml]
//  [--free-motion]`: the rig's self-calibration from ordinary sweeps of scenes with planes
// (ws/rig_calibration.hpp, docs/rig-calibration.md).
//
// Per log: sweeps with the nominal rig (the log's LASERCAM_RIG or --rig), into the base frame,
// the map graph for the first poses; then one problem over every log's sweeps. Writes the
// calibrated rig as a TOML [rig] table (every --rig option and the daemon's [rig] take it),
// and with --report: DIR/rig_calibration.json and DIR/rig_section.png (a vertical section
// through the map, nominal rig above, calibrated below).
//
// Exit codes: 0 written; 5 the sweeps cannot calibrate the rig (the message says why: too
// few planes, planes in too few directions, no tilt motion); 3 a log or --rig unreadable or
// without sweeps; 1 an output could not be written; 2 a bad command line.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/render.hpp"
#include "lasercam/ws/rig_calibration.hpp"
#include "lasercam/ws/sweeps.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::vector<std::string> logs;
  std::string out;
  std::string report;
  std::string rig;
  bool free_motion = false;
  double max_sigma_mm = 1.0, max_sigma_deg = 0.02;
} opts;

// A vertical section (|y| < half_width in the first sweep's base frame) of every sweep under
// `rig`, drawn x right, z up, 1 px per `px_m`; rows [y0, y0 + h) of `img`.
void draw_section(ws::RgbImage& img, int y0, int h, const std::vector<ws::RigSweepBeams>& beams,
                  const std::vector<Isometry>& poses, const Rig& rig, double x_min, double z_min,
                  double px_m, double half_width) {
  const std::uint8_t palette[6][3] = {{220, 60, 40}, {40, 120, 220}, {30, 160, 70},
                                      {200, 150, 20}, {140, 60, 200}, {20, 170, 170}};
  for (std::size_t k = 0; k < beams.size(); ++k) {
    if (beams[k].group != beams.front().group) continue;
    const ws::Cloud c = ws::rebuild_in_base(beams[k], rig);
    for (const auto& p : c.xyz) {
      const Eigen::Vector3d w = poses[k] * p.cast<double>();
      if (std::abs(w.y()) > half_width) continue;
      const int x = static_cast<int>((w.x() - x_min) / px_m);
      const int y = y0 + h - 1 - static_cast<int>((w.z() - z_min) / px_m);
      if (x < 0 || x >= img.width || y < y0 || y >= y0 + h) continue;
      std::uint8_t* d = img.data.data() + (static_cast<std::size_t>(y) * img.width + x) * 3;
      for (int i = 0; i < 3; ++i) d[i] = palette[k % 6][i];
    }
  }
}

std::string toml_string(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c == '\n' ? ' ' : c;
  }
  return out + "\"";
}

// The [calibrate_rig] table after the [rig] one: what the calibration found and from what,
// and the nominal rig it started from (`lasercam report --rig-calibration` reads it; --rig
// options and the daemon read only [rig]).
std::string figures_table(const ws::RigCalibration& cal, const Rig& nominal) {
  std::ostringstream o;
  o.precision(9);
  o << "# The calibration's figures (lasercam report reads them); only [rig] is the rig.\n";
  o << "[calibrate_rig]\nlogs = [";
  for (std::size_t i = 0; i < opts.logs.size(); ++i) o << (i ? ", " : "") << toml_string(opts.logs[i]);
  o << "]\nplanes = " << cal.planes << "\npoints = " << cal.points << "\nsweeps = " << cal.sweeps
    << "\nup_sweeps = " << cal.up_sweeps << "\ndown_sweeps = " << cal.down_sweeps
    << "\nrms_mm = " << cal.rms_after_m * 1e3 << "\nrms_nominal_mm = " << cal.rms_before_m * 1e3 << "\nheld = [";
  for (std::size_t i = 0; i < cal.held.size(); ++i) o << (i ? ", " : "") << toml_string(cal.held[i]);
  o << "]\nwarnings = [";
  for (std::size_t i = 0; i < cal.warnings.size(); ++i) o << (i ? ", " : "") << toml_string(cal.warnings[i]);
  o << "]\nnominal_T_arm_laser = [";
  for (int i = 0; i < 16; ++i) o << (i ? ", " : "") << nominal.T_arm_laser.matrix()(i / 4, i % 4);
  o << "]\nnominal_encoder_offset_deg = " << rad_to_deg(nominal.encoder_offset_rad)
    << "\nnominal_backlash_deg = " << rad_to_deg(nominal.backlash_rad) << "\n";
  return o.str();
}

int run(const GlobalOptions& g) {
  std::optional<Rig> nominal;
  if (!opts.rig.empty()) {
    auto r = ws::load_rig(opts.rig);
    if (!r) throw CommandError(exit_code::kBadInput, r.error().message);
    nominal = *r;
  }
  std::vector<ws::RigSweepBeams> beams;
  std::vector<Isometry> poses;
  for (std::size_t li = 0; li < opts.logs.size(); ++li) {
    const std::string& path = opts.logs[li];
    auto log = ws::read_log(path);
    if (!log) throw CommandError(exit_code::kBadInput, log.error().message);
    ws::SweepOptions so;
    so.rig = nominal;
    so.keep_image_data = false;
    auto set = ws::assemble_sweeps(*log, so);
    if (!set) throw CommandError(exit_code::kBadInput, set.error().message);
    if (set->sweeps.empty()) throw CommandError(exit_code::kBadInput, path + ": no sweeps");
    if (!nominal) nominal = set->rig;
    for (const auto& p : set->problems) std::cerr << path << ": " << p << "\n";
    const ws::TiltTrack track(log->tilts);
    std::vector<ws::Cloud> base;
    for (const auto& sw : set->sweeps) base.push_back(ws::in_base_frame(sw, sw.cloud));
    ws::MappingOptions mo;
    const auto odometry = ws::odometry_at_sweeps(*log, set->sweeps);
    const ws::MapGraph graph = ws::build_map_graph(base, odometry, mo);
    std::size_t placed = 0;
    for (std::size_t k = 0; k < set->sweeps.size(); ++k) {
      if (!graph.poses[k].placed || graph.poses[k].flagged) {
        std::cerr << path << ": sweep " << set->sweeps[k].id
                  << " left out: the map graph could not place it with confidence\n";
        continue;
      }
      ws::RigSweepBeams b = ws::sweep_beams(set->sweeps[k], track);
      b.group = static_cast<int>(li);
      beams.push_back(std::move(b));
      poses.push_back(graph.T_map_base[k]);
      ++placed;
    }
    if (!g.quiet) std::cerr << path << ": " << placed << " of " << set->sweeps.size() << " sweeps placed\n";
  }
  ws::RigCalibrationOptions ro;
  ro.planar_motion = !opts.free_motion;
  ro.max_sigma_m = opts.max_sigma_mm * 1e-3;
  ro.max_sigma_deg = opts.max_sigma_deg;
  auto cal = ws::calibrate_rig(beams, poses, *nominal, ro);
  if (!cal) throw CommandError(exit_code::kCalibration, "calibrate-rig: " + cal.error().message);

  std::string comment = "Written by lasercam calibrate-rig from";
  for (const auto& l : opts.logs) comment += " " + std::filesystem::path(l).filename().string();
  char buf[256];
  std::snprintf(buf, sizeof buf, "\nplanes %zu, points %zu, sweeps %zu; point-to-plane RMS %.2f mm (nominal rig %.2f mm)",
                cal->planes, cal->points, cal->sweeps, cal->rms_after_m * 1e3, cal->rms_before_m * 1e3);
  comment += buf;
  for (const auto& h : cal->held) comment += "\nheld: " + h;
  {
    std::ofstream f(opts.out);
    f << ws::rig_toml(cal->rig, comment) << "\n" << figures_table(*cal, *nominal);
    if (!f) throw CommandError(exit_code::kFailure, opts.out + ": cannot write");
  }

  if (!g.quiet) {
    std::printf("%-22s %12s %10s  %s\n", "parameter", "value", "sigma", "");
    for (const auto& p : cal->parameters) {
      const double scale = p.unit == "m" ? 1e3 : 1.0;
      const char* unit = p.unit == "m" ? "mm" : "deg";
      std::printf("%-22s %12.4f %10.4f  %s%s\n", p.name.c_str(), p.value * scale, p.sigma * scale, unit,
                  p.estimated ? "" : "  (held)");
    }
    std::printf("u = [%.3f %.3f %.3f], v = [%.3f %.3f %.3f] (arm frame, across the tilt axis)\n", cal->axis_u.x(),
                cal->axis_u.y(), cal->axis_u.z(), cal->axis_v.x(), cal->axis_v.y(), cal->axis_v.z());
    for (const auto& h : cal->held) std::printf("held: %s\n", h.c_str());
    for (const auto& w : cal->warnings) std::printf("warning: %s\n", w.c_str());
    std::printf("planes %zu, points %zu, sweeps %zu (%d up, %d down); RMS %.2f mm, nominal rig %.2f mm\n",
                cal->planes, cal->points, cal->sweeps, cal->up_sweeps, cal->down_sweeps, cal->rms_after_m * 1e3,
                cal->rms_before_m * 1e3);
  }

  if (!opts.report.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(opts.report, ec);
    if (ec) throw CommandError(exit_code::kFailure, opts.report + ": " + ec.message());
    {
      std::ofstream f(opts.report + "/rig_calibration.json");
      ws::JsonWriter j(f);
      j.begin_object();
      j.field("planes", cal->planes).field("points", cal->points).field("sweeps", cal->sweeps);
      j.field("up_sweeps", cal->up_sweeps).field("down_sweeps", cal->down_sweeps);
      j.key("axis_u").begin_array().value(cal->axis_u.x()).value(cal->axis_u.y()).value(cal->axis_u.z()).end_array();
      j.key("axis_v").begin_array().value(cal->axis_v.x()).value(cal->axis_v.y()).value(cal->axis_v.z()).end_array();
      j.field("rms_m", cal->rms_after_m).field("rms_nominal_m", cal->rms_before_m);
      j.key("parameters").begin_array();
      for (const auto& p : cal->parameters) {
        j.begin_object().field("name", p.name).field("value", p.value).field("sigma", p.sigma);
        j.field("unit", p.unit).field("estimated", p.estimated).end_object();
      }
      j.end_array();
      j.key("held").begin_array();
      for (const auto& h : cal->held) j.value(h);
      j.end_array();
      j.key("warnings").begin_array();
      for (const auto& w : cal->warnings) j.value(w);
      j.end_array();
      j.key("T_arm_laser").begin_array();
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 4; ++c) j.value(cal->rig.T_arm_laser.matrix()(r, c));
      }
      j.end_array();
      j.field("encoder_offset_rad", cal->rig.encoder_offset_rad).field("backlash_rad", cal->rig.backlash_rad);
      j.end_object();
      f << "\n";
      if (!f) throw CommandError(exit_code::kFailure, opts.report + "/rig_calibration.json: cannot write");
    }
    // The section: 8 m x 3 m around the first sweep at 5 mm a pixel, nominal above.
    const double px = 0.005, x_min = -1.0, z_min = -1.5;
    const int w = 1800, h = 600;
    ws::RgbImage img(w, 2 * h + 10);
    std::fill(img.data.begin(), img.data.end(), 255);
    draw_section(img, 0, h, beams, poses, *nominal, x_min, z_min, px, 0.03);
    draw_section(img, h + 10, h, beams, cal->T_world_base, cal->rig, x_min, z_min, px, 0.03);
    if (auto r = ws::write_png(img, opts.report + "/rig_section.png"); !r)
      throw CommandError(exit_code::kFailure, r.error().message);
  }
  return exit_code::kOk;
}

const Registration reg{{"calibrate-rig",
                        "Calibrate the rig (laser mount, encoder offset, backlash) from sweeps of planes",
                        [](CLI::App& c) {
                          c.add_option("LOG", opts.logs, "lcm-logger files (sweeps of scenes with planes)")
                              ->required()
                              ->check(CLI::ExistingFile);
                          c.add_option("--out", opts.out, "the calibrated rig, TOML")->required();
                          c.add_option("--report", opts.report, "directory for the JSON and the section image");
                          c.add_option("--rig", opts.rig, "the nominal rig (default: the log's LASERCAM_RIG)")
                              ->check(CLI::ExistingFile);
                          c.add_option("--max-sigma-mm", opts.max_sigma_mm,
                                       "a translation whose standard deviation exceeds this is held at nominal")
                              ->capture_default_str()
                              ->check(CLI::PositiveNumber);
                          c.add_option("--max-sigma-deg", opts.max_sigma_deg,
                                       "a rotation (or encoder offset, backlash) whose standard deviation exceeds this is held")
                              ->capture_default_str()
                              ->check(CLI::PositiveNumber);
                          c.add_flag("--free-motion", opts.free_motion,
                                     "do not assume a level floor (the encoder offset is then held)");
                        },
                        run}};

}  // namespace
}  // namespace lasercam::app

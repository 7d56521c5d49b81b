// `lasercam calibrate-rig LOG... --out rig.toml [--report DIR] [--rig NOMINAL.toml]
//  [--free-motion]`: the rig's self-calibration from ordinary sweeps of scenes with planes
// (ws/rig_calibration.hpp, docs/rig-calibration.md).
//
// Per log: sweeps with the nominal rig (the log's LASERCAM_RIG or --rig), into the base frame,
// the map graph for the first poses; then one problem over every log's sweeps. Writes the
// calibrated rig as a TOML [rig] table (every --rig option and the daemon's [rig] take it),
// and with --report: DIR/rig_calibration.json and DIR/rig_section.png (the floor and a wall
// in a vertical slab through the first log's sweeps at 1 mm a pixel, nominal rig left,
// calibrated right).
//
// Exit codes: 0 written; 5 the sweeps cannot calibrate the rig (the message says why: too
// few planes, planes in too few directions, no tilt motion); 3 a log or --rig unreadable or
// without sweeps; 1 an output could not be written; 2 a bad command line.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>

#include "commands.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/render.hpp"
#include "lasercam/ws/rig_calibration.hpp"
#include "lasercam/ws/session.hpp"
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

// The first log's sweeps in its world frame under `rig`, the points of the vertical slab
// |y| < half_width (x, z) with the sweep each came from.
struct SlabPoint {
  float x, z;
  std::size_t sweep;
};
std::vector<SlabPoint> slab(const std::vector<ws::RigSweepBeams>& beams, const std::vector<Isometry>& poses,
                            const Rig& rig, double half_width) {
  std::vector<SlabPoint> out;
  for (std::size_t k = 0; k < beams.size(); ++k) {
    if (beams[k].group != beams.front().group) continue;
    const ws::Cloud c = ws::rebuild_in_base(beams[k], rig);
    for (const auto& p : c.xyz) {
      const Eigen::Vector3d w = poses[k] * p.cast<double>();
      if (std::abs(w.y()) <= half_width) out.push_back({static_cast<float>(w.x()), static_cast<float>(w.z()), k});
    }
  }
  return out;
}

// The most populated 1 cm bin of `value` over the points that `keep` accepts (NaN if none).
template <typename Value, typename Keep>
double densest(const std::vector<SlabPoint>& pts, Value value, Keep keep) {
  std::map<long, std::size_t> bins;
  for (const auto& p : pts) {
    if (keep(p)) ++bins[std::lround(value(p) * 100.0)];
  }
  long best = 0;
  std::size_t n = 0;
  for (const auto& [b, c] : bins) {
    if (c > n) best = b, n = c;
  }
  return n ? best / 100.0 : std::nan("");
}

// Draws the slab's points inside [x0, x0 + w_m] x [z0, z0 + h_m] into img at (px0, py0), one
// pixel per `m_px` metres, one colour per sweep.
void draw_window(ws::RgbImage& img, int px0, int py0, const std::vector<SlabPoint>& pts, double x0, double z0,
                 double w_m, double h_m, double m_px) {
  const std::uint8_t palette[6][3] = {{220, 60, 40}, {40, 120, 220}, {30, 160, 70},
                                      {200, 150, 20}, {140, 60, 200}, {20, 170, 170}};
  const int w = static_cast<int>(w_m / m_px), h = static_cast<int>(h_m / m_px);
  for (int i = -1; i <= w; ++i) {  // a frame round the window
    for (int y : {py0 - 1, py0 + h}) {
      if (px0 + i >= 0 && px0 + i < img.width && y >= 0 && y < img.height)
        std::fill_n(img.data.data() + (static_cast<std::size_t>(y) * img.width + px0 + i) * 3, 3, 160);
    }
  }
  for (int j = -1; j <= h; ++j) {
    for (int x : {px0 - 1, px0 + w}) {
      if (x >= 0 && x < img.width && py0 + j >= 0 && py0 + j < img.height)
        std::fill_n(img.data.data() + (static_cast<std::size_t>(py0 + j) * img.width + x) * 3, 3, 160);
    }
  }
  for (const auto& p : pts) {
    const int x = static_cast<int>((p.x - x0) / m_px);
    const int y = h - 1 - static_cast<int>((p.z - z0) / m_px);
    if (x < 0 || x >= w || y < 0 || y >= h) continue;
    for (int dy = 0; dy < 2 && y + dy < h; ++dy) {  // 2 x 2 px a point
      for (int dx = 0; dx < 2 && x + dx < w; ++dx) {
        std::uint8_t* d = img.data.data() + (static_cast<std::size_t>(py0 + y + dy) * img.width + px0 + x + dx) * 3;
        for (int i = 0; i < 3; ++i) d[i] = palette[p.sweep % 6][i];
      }
    }
  }
}

// rig_section.png: the floor and a wall in a vertical slab through the first log's sweeps, at
// 1 mm a pixel, the nominal rig on the left and the calibrated one on the right: a rig error
// shows as surfaces doubled or spread between sweeps (one colour per sweep).
ws::RgbImage section_image(const std::vector<ws::RigSweepBeams>& beams, const std::vector<Isometry>& nominal_poses,
                           const Rig& nominal, const std::vector<Isometry>& calibrated_poses, const Rig& calibrated) {
  // A slab 1 m wide: the floor and a wall facing the robot are flat along y, so a wide slab
  // only adds points to the same profile.
  constexpr double kHalfWidth = 0.5, kPx = 0.001;
  const auto a = slab(beams, nominal_poses, nominal, kHalfWidth);
  const auto b = slab(beams, calibrated_poses, calibrated, kHalfWidth);
  // The floor: the densest height below the axis 0.5-4 m ahead; a wall: the densest x beyond
  // 1 m within 1 m of the axis' height (both from the calibrated points).
  const double floor_z = densest(b, [](const SlabPoint& p) { return p.z; },
                                 [](const SlabPoint& p) { return p.z < -0.3f && p.x > 0.5f && p.x < 4.0f; });
  const double wall_x = densest(b, [](const SlabPoint& p) { return p.x; },
                                [](const SlabPoint& p) { return std::abs(p.z) < 1.0f && p.x > 1.0f; });
  // Centre each window on the surface's densest stretch.
  const double floor_x = densest(b, [](const SlabPoint& p) { return p.x; }, [&](const SlabPoint& p) {
    return std::abs(p.z - floor_z) < 0.05 && p.x > 0.5f;
  });
  const double wall_z = densest(b, [](const SlabPoint& p) { return p.z; }, [&](const SlabPoint& p) {
    return std::abs(p.x - wall_x) < 0.05;
  });
  const double fw = 1.2, fh = 0.08;  // floor window: 1.2 m along, 8 cm high
  const double ww = 0.08, wh = 1.2;  // wall window: 8 cm deep, 1.2 m high
  const int gap = 20;
  const int fwp = static_cast<int>(fw / kPx), fhp = static_cast<int>(fh / kPx);
  const int wwp = static_cast<int>(ww / kPx), whp = static_cast<int>(wh / kPx);
  ws::RgbImage img(2 * fwp + 3 * gap, fhp + whp + 3 * gap);
  std::fill(img.data.begin(), img.data.end(), 255);
  if (std::isfinite(floor_z) && std::isfinite(floor_x)) {
    const double fx0 = floor_x - fw / 2;
    draw_window(img, gap, gap, a, fx0, floor_z - fh / 2, fw, fh, kPx);
    draw_window(img, 2 * gap + fwp, gap, b, fx0, floor_z - fh / 2, fw, fh, kPx);
  }
  if (std::isfinite(wall_x) && std::isfinite(wall_z)) {
    const double wz0 = std::max(wall_z - wh / 2, floor_z + 0.1);
    draw_window(img, gap + (fwp - wwp) / 2, 2 * gap + fhp, a, wall_x - ww / 2, wz0, ww, wh, kPx);
    draw_window(img, 2 * gap + fwp + (fwp - wwp) / 2, 2 * gap + fhp, b, wall_x - ww / 2, wz0, ww, wh, kPx);
  }
  return img;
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
    ws::SessionOptions so;
    so.sweeps.rig = nominal;
    so.sweeps.keep_image_data = false;
    auto session = ws::open_session(path, so);
    if (!session) throw CommandError(exit_code::kBadInput, session.error().message);
    const ws::Log& log = session->log;
    const ws::SweepSet& set = session->sweeps;
    if (!nominal) nominal = set.rig;
    for (const auto& p : set.problems) std::cerr << path << ": " << p << "\n";
    const ws::TiltTrack track(log.tilts);
    std::vector<ws::Cloud> base;
    for (const auto& sw : set.sweeps) base.push_back(ws::in_base_frame(sw, sw.cloud));
    ws::MappingOptions mo;
    mo.viewpoint = ws::laser_viewpoint(set.rig);
    const auto odometry = ws::odometry_at_sweeps(log, set.sweeps);
    const ws::MapGraph graph = ws::build_map_graph(base, odometry, mo);
    std::size_t placed = 0;
    for (std::size_t k = 0; k < set.sweeps.size(); ++k) {
      if (!graph.poses[k].placed || graph.poses[k].flagged) {
        std::cerr << path << ": sweep " << set.sweeps[k].id
                  << " left out: the map graph could not place it with confidence\n";
        continue;
      }
      ws::RigSweepBeams b = ws::sweep_beams(set.sweeps[k], track);
      b.group = static_cast<int>(li);
      beams.push_back(std::move(b));
      poses.push_back(graph.T_map_base[k]);
      ++placed;
    }
    if (!g.quiet) std::cerr << path << ": " << placed << " of " << set.sweeps.size() << " sweeps placed\n";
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
    // "with held": the sigma when the held parameters are off by their plausible errors.
    std::printf("%-22s %12s %10s %10s  %s\n", "parameter", "value", "sigma", "with held", "");
    for (const auto& p : cal->parameters) {
      const double scale = p.unit == "m" ? 1e3 : 1.0;
      const char* unit = p.unit == "m" ? "mm" : "deg";
      std::printf("%-22s %12.4f %10.4f %10.4f  %s%s\n", p.name.c_str(), p.value * scale,
                  p.sigma * scale, p.sigma_with_held * scale, unit, p.estimated ? "" : "  (held)");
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
        j.field("sigma_with_held", p.sigma_with_held);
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
    const ws::RgbImage img = section_image(beams, poses, *nominal, cal->T_world_base, cal->rig);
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

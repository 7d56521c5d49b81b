// `lasercam report`: the HTML report of a calibration and a map, with figures against the
// simulator's truth when it is given.
#include <iostream>

#include "commands.hpp"
#include "lasercam/ws/report.hpp"

namespace lasercam::app {
namespace {

struct Options {
  ws::ReportInputs in;
  std::string calib, calib_report, calib_truth, map, poses_truth;
  std::string rig_calibration, rig_report, rig_truth, nominal_rig_calib, nominal_rig_map;
} opts;

int run(const GlobalOptions& g) {
  ws::ReportInputs in = opts.in;
  auto opt = [](const std::string& s) -> std::optional<std::string> {
    if (s.empty()) return std::nullopt;
    return s;
  };
  in.calib = opt(opts.calib);
  in.calib_report_dir = opt(opts.calib_report);
  in.calib_truth = opt(opts.calib_truth);
  in.map_dir = opt(opts.map);
  in.poses_truth = opt(opts.poses_truth);
  in.rig_calibration = opt(opts.rig_calibration);
  in.rig_report_dir = opt(opts.rig_report);
  in.rig_truth = opt(opts.rig_truth);
  in.nominal_rig_calib = opt(opts.nominal_rig_calib);
  in.nominal_rig_map_dir = opt(opts.nominal_rig_map);
  if (!in.calib && !in.map_dir && in.logs.empty()) {
    throw CommandError(exit_code::kUsage, "nothing to report: give --calib, --map or --log");
  }
  auto f = ws::write_report(in);
  if (!f) throw CommandError(exit_code::kFailure, f.error().message);
  if (!g.quiet) std::cout << ws::summary_text(*f, in);
  // Inputs that were asked for but could not be read make the report incomplete.
  return f->notes.empty() ? exit_code::kOk : exit_code::kBadInput;
}

const Registration reg{{
    "report",
    "Write report.html (figures, calibration overlays, map renders, a 3D map viewer, trajectory) into a folder",
    [](CLI::App& c) {
      c.add_option("--out", opts.in.out_dir, "Folder for report.html and img/")->required();
      c.add_option("--title", opts.in.title, "Page title")->capture_default_str();
      c.add_option("--calib", opts.calib, "calib.yaml from `lasercam calibrate`")
          ->check(CLI::ExistingFile);
      c.add_option("--calib-report", opts.calib_report, "The folder of `calibrate --report`")
          ->check(CLI::ExistingDirectory);
      c.add_option("--calib-truth", opts.calib_truth, "Truth rig.yaml (simulator --truth)")
          ->check(CLI::ExistingFile);
      c.add_option("--map", opts.map, "The folder of `lasercam map --out`")
          ->check(CLI::ExistingDirectory);
      c.add_option("--poses-truth", opts.poses_truth, "Truth poses.tum (simulator --truth)")
          ->check(CLI::ExistingFile);
      c.add_option("--rig-calibration", opts.rig_calibration, "rig.toml from `lasercam calibrate-rig`")
          ->check(CLI::ExistingFile);
      c.add_option("--rig-report", opts.rig_report, "The folder of `calibrate-rig --report`")
          ->check(CLI::ExistingDirectory);
      c.add_option("--rig-truth", opts.rig_truth, "Truth rig.toml (simulator --truth): the true rig")
          ->check(CLI::ExistingFile);
      c.add_option("--nominal-rig-calib", opts.nominal_rig_calib,
                   "calib.yaml made with the logs' nominal rig (shown beside --calib)")
          ->check(CLI::ExistingFile);
      c.add_option("--nominal-rig-map", opts.nominal_rig_map,
                   "`lasercam map --out` folder made with the logs' nominal rig (its trajectory beside --map's)")
          ->check(CLI::ExistingDirectory);
      c.add_option("--log", opts.in.logs, "lcm-logger files to count (repeatable)")
          ->check(CLI::ExistingFile);
      c.add_option("--width", opts.in.render_width, "Render width, pixels")->capture_default_str();
      c.add_option("--height", opts.in.render_height, "Render height, pixels")
          ->capture_default_str();
      c.add_flag("!--no-viewer", opts.in.viewer, "Leave out the interactive 3D viewer");
      c.add_option("--viewer-max-points", opts.in.viewer_max_points,
                   "The 3D viewer's most points: a larger map is thinned on a voxel grid")
          ->capture_default_str();
      c.add_option("--three-js", opts.in.three_js_dir, "libjs-three's folder (three.js for the viewer)")
          ->capture_default_str()
          ->check(CLI::ExistingDirectory);
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

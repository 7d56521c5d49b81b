// The HTML report: one page (report.html) with its images beside it in img/, from the
// outputs of `lasercam calibrate` and `lasercam map` and, when given, the simulator's truth.
// Every figure on the page is computed here from the files, never copied from elsewhere.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lasercam/result.hpp"
#include "lasercam/ws/rig_calibration.hpp"

namespace lasercam::ws {

struct ReportInputs {
  std::string out_dir;                          // report.html, report.json, img/
  std::string title = "lasercam report";
  std::optional<std::string> calib;             // calib.yaml
  std::optional<std::string> calib_report_dir;  // `calibrate --report DIR`
  std::optional<std::string> calib_truth;       // simulator truth rig.yaml
  std::optional<std::string> map_dir;           // `map --out DIR`
  std::optional<std::string> poses_truth;       // simulator truth poses.tum
  std::vector<std::string> logs;                // lcm-logger files, for message counts
  int render_width = 1024;
  int render_height = 768;
  // The interactive 3D viewer (lasercam/ws/viewer.hpp) in the map section.
  bool viewer = true;
  std::size_t viewer_max_points = 1'500'000;  // above it, decimated on a voxel grid
  std::string three_js_dir = "/usr/share/javascript/three";  // libjs-three
  // Rig calibration: `calibrate-rig`'s rig.toml and --report folder, the simulator's true rig
  // (truth/rig.toml), and the camera calibration and the map made with the logs' nominal
  // rig, shown beside those made with the calibrated one.
  std::optional<std::string> rig_calibration;
  std::optional<std::string> rig_report_dir;
  std::optional<std::string> rig_truth;
  std::optional<std::string> nominal_rig_calib;
  std::optional<std::string> nominal_rig_map_dir;
};

// A camera calibration against the simulator's truth.
struct CalibErrors {
  double arm_translation_m = 0.0, arm_rotation_deg = 0.0;  // the camera's pose on the arm
  // The camera's pose against the laser, T_camera_arm * T_arm_laser with each side's own
  // laser mount (the calibration's is the rig it was made with): what colouring uses.
  std::optional<double> laser_translation_m, laser_rotation_deg;
};

// What `calibrate-rig` found (its rig.toml's [calibrate_rig]).
struct RigFigures {
  double encoder_offset_deg = 0.0, backlash_deg = 0.0;
  double mount_translation_mm = 0.0, mount_rotation_deg = 0.0;  // calibrated mount vs nominal
  std::optional<double> rms_mm, rms_nominal_mm;  // the planes' point-to-plane RMS
  std::size_t planes = 0, sweeps = 0;
  std::vector<std::string> held, warnings;
  std::optional<RigDifference> nominal_vs_truth, calibrated_vs_truth;
};

struct ReportFigures {
  // Calibration.
  std::optional<std::string> calib_method;
  std::optional<double> rms_px, heldout_rms_px;
  std::optional<int> n_correspondences;
  std::optional<double> calib_translation_error_m;  // camera position in the arm frame
  std::optional<double> calib_rotation_error_deg;
  std::optional<CalibErrors> calib_errors;          // both frames
  // Trajectory against the truth.
  std::optional<int> poses_matched;
  // ATE in the first pose's frame, and after the best rigid alignment: a turn of the laser
  // about the vertical on the robot (not observable from sweeps alone) turns the whole
  // trajectory, which the first holds and the second does not.
  std::optional<double> ate_rmse_m, ate_aligned_rmse_m, rpe_trans_max_m, rpe_rot_max_deg,
      rpe_trans_rmse_m, rpe_rot_rmse_deg;
  // Map.
  std::optional<std::size_t> map_points, map_coloured_points;
  // The 3D viewer: points it shows, and the voxel edge they were thinned on (0: all shown).
  std::optional<std::size_t> viewer_points;
  std::optional<double> viewer_voxel_m;
  // The map's pose graph (graph.tsv): poses, flagged poses, edges by kind, rejected edges.
  std::optional<std::size_t> graph_poses, graph_flagged, graph_loops, graph_rejected;
  std::vector<std::string> flagged_poses;  // "sweep N: reason"
  // Logs: (path, messages).
  std::vector<std::pair<std::string, std::uint64_t>> log_messages;
  // Rig calibration, and the same figures with the logs' nominal rig.
  std::optional<RigFigures> rig;
  std::optional<CalibErrors> nominal_rig_calib_errors;
  std::optional<double> nominal_rig_rms_px, nominal_rig_heldout_rms_px, nominal_rig_ate_rmse_m,
      nominal_rig_ate_aligned_rmse_m, nominal_rig_rpe_trans_max_m, nominal_rig_rpe_rot_max_deg;
  std::vector<std::string> images;  // written, relative to out_dir
  std::vector<std::string> notes;   // inputs missing or unreadable, said on the page
};

Result<ReportFigures> write_report(const ReportInputs& in);

// The figures as a short plain-text summary (the demo prints it).
[[nodiscard]] std::string summary_text(const ReportFigures& f, const ReportInputs& in);

}  // namespace lasercam::ws

// The report's rig section: what `lasercam calibrate-rig` found (its rig.toml and --report
// folder), against the truth when the simulator's true rig is given, and the camera
// calibration and the trajectory made with the logs' nominal rig beside those made with the
// calibrated one, so that a reader sees what rig calibration changes.
#include <cmath>
#include <filesystem>
#include <system_error>

#include "lasercam/config.hpp"
#include "lasercam/rig.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/rig_calibration.hpp"
#include "lasercam/ws/trajectory.hpp"
#include "report/html.hpp"
#include "report/sections.hpp"

namespace lasercam::ws::detail {
namespace fs = std::filesystem;

CalibErrors calib_errors(const Calibration& est, const Calibration& truth) {
  CalibErrors e;
  const Isometry a = est.T_camera_arm.inverse();  // the camera's pose in the arm frame
  const Isometry b = truth.T_camera_arm.inverse();
  e.arm_translation_m = translation_between(a, b);
  e.arm_rotation_deg = rad_to_deg(rotation_angle_between(a, b));
  if (est.T_arm_laser && truth.T_arm_laser) {
    // The camera's pose in the laser frame: T_laser_camera = (T_camera_arm T_arm_laser)^-1.
    const Isometry c = (est.T_camera_arm * *est.T_arm_laser).inverse();
    const Isometry d = (truth.T_camera_arm * *truth.T_arm_laser).inverse();
    e.laser_translation_m = translation_between(c, d);
    e.laser_rotation_deg = rad_to_deg(rotation_angle_between(c, d));
  }
  return e;
}

namespace {

// The [calibrate_rig] table of calibrate-rig's rig.toml.
struct RigFile {
  Rig rig, nominal;
  RigFigures figures;
};

Result<RigFile> read_rig_calibration(const std::string& path) {
  auto rig = load_rig(path);
  if (!rig) return tl::unexpected(rig.error());
  auto doc = config::Document::parse_file(path);
  if (!doc) return fail(doc.error().to_string());
  config::Table root = doc->root();
  auto t = root.optional_table("calibrate_rig");
  if (!t) return fail(path, ": no [calibrate_rig] table (not written by lasercam calibrate-rig)");
  RigFile r;
  r.rig = *rig;
  r.nominal = *rig;
  r.nominal.T_arm_laser = t->transform("nominal_T_arm_laser");
  r.nominal.encoder_offset_rad = deg_to_rad(t->number("nominal_encoder_offset_deg"));
  r.nominal.backlash_rad = deg_to_rad(t->number("nominal_backlash_deg"));
  RigFigures& f = r.figures;
  f.rms_mm = t->number("rms_mm");
  f.rms_nominal_mm = t->number("rms_nominal_mm");
  f.planes = static_cast<std::size_t>(t->integer("planes"));
  f.sweeps = static_cast<std::size_t>(t->integer("sweeps"));
  f.held = t->strings("held");
  f.warnings = t->strings("warnings");
  if (auto err = doc->error()) return fail(err->to_string());
  f.encoder_offset_deg = rad_to_deg(r.rig.encoder_offset_rad);
  f.backlash_deg = rad_to_deg(r.rig.backlash_rad);
  const Isometry change = r.nominal.T_arm_laser.inverse() * r.rig.T_arm_laser;
  f.mount_translation_mm = 1e3 * change.translation().norm();
  f.mount_rotation_deg = rad_to_deg(Eigen::AngleAxisd(change.rotation()).angle());
  return r;
}

std::string diff_rows(const std::optional<RigDifference>& a, const std::optional<RigDifference>& b) {
  std::string h = "<table><tr><th>against the true rig</th><th>nominal rig</th><th>calibrated rig</th></tr>\n";
  auto row = [&](const char* name, double x, double y, const char* unit, int d) {
    h += std::string("<tr><td>") + name + "</td><td class=\"num\">" + fmt(x, d) + " " + unit +
         "</td><td class=\"num\">" + fmt(y, d) + " " + unit + "</td></tr>\n";
  };
  row("rotation about the tilt axis (encoder zero + mount pitch)", a->about_axis_deg, b->about_axis_deg, "deg", 3);
  row("rotation across the tilt axis", a->across_axis_deg, b->across_axis_deg, "deg", 3);
  row("backlash", a->backlash_deg, b->backlash_deg, "deg", 3);
  row("translation across the tilt axis", 1e3 * a->translation_m, 1e3 * b->translation_m, "mm", 2);
  return h + "</table>\n";
}

}  // namespace

std::string rig_section(const ReportInputs& in, ReportFigures& f, OutputFiles& files) {
  std::string html;
  if (in.rig_calibration) {
    auto r = read_rig_calibration(*in.rig_calibration);
    if (!r) {
      f.notes.push_back(r.error().message);
    } else {
      RigFigures& g = r->figures;
      if (in.rig_truth) {
        auto t = load_rig(*in.rig_truth);
        if (!t) {
          f.notes.push_back(t.error().message);
        } else {
          g.nominal_vs_truth = observable_difference(r->nominal, *t);
          g.calibrated_vs_truth = observable_difference(r->rig, *t);
        }
      }
      html += "<p>From " + std::to_string(g.sweeps) + " sweeps and " + std::to_string(g.planes) +
              " planes: encoder offset " + fmt(g.encoder_offset_deg, 3) + " deg, backlash " +
              fmt(g.backlash_deg, 3) + " deg, the laser's mount moved " + fmt(g.mount_translation_mm, 2) +
              " mm and " + fmt(g.mount_rotation_deg, 3) + " deg from the nominal one. Planes' point-to-plane RMS " +
              fmt(*g.rms_nominal_mm, 2) + " mm with the nominal rig, " + fmt(*g.rms_mm, 2) +
              " mm with the calibrated one.</p>\n";
      if (!g.held.empty()) {
        html += "<p class=\"note\">Held at the nominal value (the sweeps cannot tell them):</p><ul>\n";
        for (const auto& h : g.held) html += "<li class=\"note\">" + html_escape(h) + "</li>\n";
        html += "</ul>\n";
      }
      for (const auto& w : g.warnings) html += "<p class=\"note\">warning: " + html_escape(w) + "</p>\n";
      if (g.calibrated_vs_truth) html += diff_rows(g.nominal_vs_truth, g.calibrated_vs_truth);
      f.rig = g;
    }
  }
  if (in.rig_report_dir) {
    const fs::path src = fs::path(*in.rig_report_dir) / "rig_section.png";
    const std::string rel = "img/rig_section.png";
    if (!fs::exists(src)) {
      f.notes.push_back(src.string() + ": no such file (calibrate-rig --report writes it)");
    } else if (auto bytes = read_bytes(src); !bytes) {
      f.notes.push_back("cannot copy " + bytes.error().message);
    } else {
      files.texts.emplace_back(rel, std::move(*bytes));
      f.images.push_back(rel);
      html += figure(rel, "The floor (top: 1.2 m along, 8 cm high) and a wall (below: 8 cm deep, 1.2 m high) in a "
                          "1 m wide vertical slab through the first log's sweeps, 1 mm a pixel, one colour per "
                          "sweep: the nominal rig on the left, the calibrated rig on the right");
    }
  }

  // The same camera calibration and map with the nominal rig.
  std::optional<Calibration> truth;
  if (in.calib_truth) {
    if (auto t = read_calibration(*in.calib_truth); t) truth = *t;
  }
  if (in.nominal_rig_calib) {
    auto c = read_calibration(*in.nominal_rig_calib);
    if (!c) {
      f.notes.push_back(c.error().message);
    } else {
      f.nominal_rig_rms_px = c->rms_px;
      f.nominal_rig_heldout_rms_px = c->heldout_rms_px;
      if (truth && c->method != CalibrationMethod::kHomography) f.nominal_rig_calib_errors = calib_errors(*c, *truth);
    }
  }
  if (in.nominal_rig_map_dir && in.poses_truth) {
    auto est = read_tum((fs::path(*in.nominal_rig_map_dir) / "trajectory.tum").string());
    auto tru = read_tum(*in.poses_truth);
    if (!est || !tru) {
      f.notes.push_back(!est ? est.error().message : tru.error().message);
    } else if (auto e = compare_trajectories(*est, *tru); !e) {
      f.notes.push_back("nominal-rig trajectory vs truth: " + e.error().message);
    } else {
      f.nominal_rig_ate_rmse_m = e->ate_rmse_m;
      f.nominal_rig_ate_aligned_rmse_m = e->ate_aligned_rmse_m;
      f.nominal_rig_rpe_trans_max_m = e->rpe_trans_max_m;
      f.nominal_rig_rpe_rot_max_deg = e->rpe_rot_max_deg;
    }
  }
  if (f.nominal_rig_rms_px || f.nominal_rig_ate_rmse_m) {
    html += "<table><tr><th>what rig calibration changes</th><th>nominal rig</th><th>calibrated rig</th></tr>\n";
    auto row = [&](const std::string& name, const std::optional<double>& a, const std::optional<double>& b,
                   double scale, const char* unit, int d) {
      if (!a && !b) return;
      html += "<tr><td>" + html_escape(name) + "</td><td class=\"num\">" + (a ? fmt(scale * *a, d) + " " + unit : "") +
              "</td><td class=\"num\">" + (b ? fmt(scale * *b, d) + " " + unit : "") + "</td></tr>\n";
    };
    auto pick = [](const std::optional<CalibErrors>& e, auto member) -> std::optional<double> {
      if (!e) return std::nullopt;
      return member(*e);
    };
    const auto& n = f.nominal_rig_calib_errors;
    const auto& c = f.calib_errors;
    row("camera against the laser, translation error", pick(n, [](const CalibErrors& e) { return e.laser_translation_m; }),
        pick(c, [](const CalibErrors& e) { return e.laser_translation_m; }), 100.0, "cm", 2);
    row("camera against the laser, rotation error", pick(n, [](const CalibErrors& e) { return e.laser_rotation_deg; }),
        pick(c, [](const CalibErrors& e) { return e.laser_rotation_deg; }), 1.0, "deg", 3);
    row("camera on the arm, translation error", pick(n, [](const CalibErrors& e) { return std::optional(e.arm_translation_m); }),
        pick(c, [](const CalibErrors& e) { return std::optional(e.arm_translation_m); }), 100.0, "cm", 2);
    row("camera on the arm, rotation error", pick(n, [](const CalibErrors& e) { return std::optional(e.arm_rotation_deg); }),
        pick(c, [](const CalibErrors& e) { return std::optional(e.arm_rotation_deg); }), 1.0, "deg", 3);
    row("reprojection RMS", f.nominal_rig_rms_px, f.rms_px, 1.0, "px", 3);
    row("held-out reprojection RMS", f.nominal_rig_heldout_rms_px, f.heldout_rms_px, 1.0, "px", 3);
    row("trajectory ATE (RMSE)", f.nominal_rig_ate_rmse_m, f.ate_rmse_m, 100.0, "cm", 2);
    row("trajectory ATE after rigid alignment", f.nominal_rig_ate_aligned_rmse_m,
        f.ate_aligned_rmse_m, 100.0, "cm", 2);
    row("relative pose error, worst pair (translation)", f.nominal_rig_rpe_trans_max_m, f.rpe_trans_max_m, 100.0, "cm", 2);
    row("relative pose error, worst pair (rotation)", f.nominal_rig_rpe_rot_max_deg, f.rpe_rot_max_deg, 1.0, "deg", 3);
    html += "</table>\n";
  }
  return html;
}

}  // namespace lasercam::ws::detail

#include "lasercam/rig.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

namespace lasercam {

double ScanGeometry::duration_s() const {
  if (nbeams <= 0) return 0.0;
  // The last beam of each revolution; the latest of them ends the scan.
  double last = 0.0;
  for (int k = 0; k < interlace && k < nbeams; ++k) {
    const int last_j = k + ((nbeams - 1 - k) / interlace) * interlace;
    last = std::max(last, beam_time_s(last_j));
  }
  return last;
}

Result<ScanGeometry> scan_geometry(int fov_deg, int resolution_cdeg) {
  if (fov_deg != 100 && fov_deg != 180) {
    return fail("scan angle ", std::to_string(fov_deg), " deg: must be 100 or 180");
  }
  if (resolution_cdeg != 25 && resolution_cdeg != 50 && resolution_cdeg != 100) {
    return fail("resolution ", std::to_string(resolution_cdeg),
                " (hundredths of a degree): must be 25, 50 or 100");
  }
  if (resolution_cdeg == 25 && fov_deg != 100) {
    return fail("0.25 degree resolution needs the 100 degree field");
  }
  ScanGeometry g;
  g.nbeams = fov_deg * 100 / resolution_cdeg + 1;
  g.step_rad = deg_to_rad(resolution_cdeg / 100.0);
  g.start_angle_rad = -deg_to_rad(fov_deg / 2.0);
  g.interlace = 100 / resolution_cdeg;
  g.revolution_s = kSickRevolutionS;
  // Within one revolution the beams of that revolution are 1 degree apart.
  g.beam_dt_s = kSickRevolutionS / 360.0;
  return g;
}

Rig parse_rig(config::Table& t) {
  Rig r;
  r.T_arm_laser = t.transform("T_arm_laser", r.T_arm_laser);
  const auto axis = t.numbers("tilt_axis", 3, false);
  if (axis.size() == 3) {
    r.tilt_axis = Eigen::Vector3d(axis[0], axis[1], axis[2]);
    // Finite (an infinite entry normalised to NaN; fuzz_rig, docs/fuzzing.md), and divided
    // by its largest entry before normalising, so that a huge axis does not overflow.
    const bool finite = r.tilt_axis.allFinite();
    const double scale = finite ? r.tilt_axis.cwiseAbs().maxCoeff() : 0.0;
    t.check(finite, "tilt_axis", "must be finite");
    t.check(!finite || scale > 1e-9, "tilt_axis", "must not be zero");
    if (scale > 1e-9) r.tilt_axis = (r.tilt_axis / scale).normalized();
  }
  r.fov_deg = static_cast<int>(t.integer("fov_deg", r.fov_deg));
  r.resolution_cdeg = static_cast<int>(t.integer("resolution_cdeg", r.resolution_cdeg));
  if (auto g = scan_geometry(r.fov_deg, r.resolution_cdeg); !g) {
    t.check(false, t.has("resolution_cdeg") ? "resolution_cdeg" : "fov_deg", g.error().message);
  }
  r.measuring_mode = static_cast<int>(t.integer("measuring_mode", r.measuring_mode));
  t.check(r.measuring_mode >= 0 && r.measuring_mode <= 6, "measuring_mode",
          "must be 0..6 (SICK configuration byte 5)");
  const std::string units = t.string("units", r.units_mm ? "mm" : "cm");
  t.check(units == "mm" || units == "cm", "units", "must be \"mm\" or \"cm\"");
  r.units_mm = units == "mm";
  r.tilt_min_rad = deg_to_rad(t.number("tilt_min_deg", rad_to_deg(r.tilt_min_rad)));
  r.tilt_max_rad = deg_to_rad(t.number("tilt_max_deg", rad_to_deg(r.tilt_max_rad)));
  t.check(std::isfinite(r.tilt_min_rad), "tilt_min_deg", "must be finite");
  t.check(std::isfinite(r.tilt_max_rad), "tilt_max_deg", "must be finite");
  t.check(r.tilt_min_rad < r.tilt_max_rad, "tilt_max_deg", "must be greater than tilt_min_deg");
  r.laser_model = t.string("laser_model", r.laser_model);
  r.encoder_offset_rad = deg_to_rad(t.number("encoder_offset_deg", 0.0));
  t.check(std::abs(r.encoder_offset_rad) <= deg_to_rad(10.0), "encoder_offset_deg",
          "must be within +-10 degrees");
  r.backlash_rad = deg_to_rad(t.number("backlash_deg", 0.0));
  t.check(r.backlash_rad >= 0.0 && r.backlash_rad <= deg_to_rad(5.0), "backlash_deg",
          "must be 0 to 5 degrees");
  return r;
}

Result<Rig> load_rig(const std::string& path) {
  auto doc = config::Document::parse_file(path);
  if (!doc) return fail(doc.error().to_string());
  config::Table root = doc->root();
  Rig rig;
  if (root.has("rig")) {
    config::Table t = root.table("rig");
    rig = parse_rig(t);
    t.reject_unknown_keys();
  } else {
    rig = parse_rig(root);
    root.reject_unknown_keys();
  }
  if (auto err = doc->error()) return fail(err->to_string());
  return rig;
}

std::string rig_toml(const Rig& rig, const std::string& comment) {
  std::ostringstream o;
  o.precision(9);
  std::istringstream lines(comment);
  for (std::string line; std::getline(lines, line);) o << "# " << line << "\n";
  o << "[rig]\n";
  const Eigen::Matrix4d M = rig.T_arm_laser.matrix();
  o << "T_arm_laser = [\n";
  for (int r = 0; r < 4; ++r) {
    o << "  [";
    for (int c = 0; c < 4; ++c) o << (c ? ", " : "") << (std::abs(M(r, c)) < 1e-15 ? 0.0 : M(r, c));
    o << "]" << (r < 3 ? "," : "") << "\n";
  }
  o << "]\n";
  o << "tilt_axis = [" << rig.tilt_axis.x() << ", " << rig.tilt_axis.y() << ", " << rig.tilt_axis.z() << "]\n";
  o << "fov_deg = " << rig.fov_deg << "\nresolution_cdeg = " << rig.resolution_cdeg
    << "\nmeasuring_mode = " << rig.measuring_mode << "\nunits = \"" << (rig.units_mm ? "mm" : "cm") << "\"\n";
  o << "tilt_min_deg = " << rad_to_deg(rig.tilt_min_rad) << "\ntilt_max_deg = " << rad_to_deg(rig.tilt_max_rad) << "\n";
  o << "laser_model = \"" << rig.laser_model << "\"\n";
  o << "encoder_offset_deg = " << rad_to_deg(rig.encoder_offset_rad) << "\n";
  o << "backlash_deg = " << rad_to_deg(rig.backlash_rad) << "\n";
  return o.str();
}

}  // namespace lasercam

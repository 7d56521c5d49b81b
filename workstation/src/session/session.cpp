// The session layer (lasercam/ws/session.hpp): a log with its rig and sweeps, decoded images,
// colour with a calibration.
#include "lasercam/ws/session.hpp"

#include <string>
#include <utility>

namespace lasercam::ws {
namespace {

std::string size_text(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

}  // namespace

Result<Session> open_session(const std::string& log_path, const SessionOptions& options) {
  SweepOptions so = options.sweeps;
  if (!options.rig_path.empty()) {
    auto rig = load_rig(options.rig_path);
    if (!rig) return tl::unexpected(rig.error());
    so.rig = *rig;
  }
  Session s;
  auto log = read_log(log_path, options.read);
  if (!log) return tl::unexpected(log.error());
  s.log = std::move(*log);
  if (options.before_assembly) options.before_assembly(s.log);
  auto set = assemble_sweeps(s.log, so);
  if (!set) return tl::unexpected(set.error());
  s.sweeps = std::move(*set);
  return s;
}

Result<ColourResult> colour_cloud(const Cloud& cloud_arm, const RgbImage& image,
                                  const Calibration& calibration, const std::string& calib_name,
                                  const ColourOptions& options,
                                  const Eigen::Vector3d& laser_origin_arm,
                                  const std::string& what) {
  switch (calibration.method) {
    case CalibrationMethod::kHomography:
      if (!calibration.homography)
        return fail(calib_name, ": method homography without a homography");
      return colorize_homography(cloud_arm, image.view(), *calibration.homography, options,
                                 laser_origin_arm);
    case CalibrationMethod::kPnp:
    case CalibrationMethod::kTruth:
      break;
  }
  const CameraModel& cam = calibration.camera;
  if (image.width != cam.width || image.height != cam.height) {
    return fail(what, ": image is ", size_text(image.width, image.height), " but ", calib_name,
                " is for ", size_text(cam.width, cam.height));
  }
  return colorize(cloud_arm, image.view(), cam, calibration.T_camera_arm, options);
}

Result<SweepColour> colour_sweep(const SweepSet& sweeps, std::size_t index,
                                 const Calibration& calibration, const std::string& calib_name,
                                 ColourOptions options) {
  const Sweep& sw = sweeps.sweeps.at(index);
  SweepColour out;
  if (!sw.image || !sw.reference_is_image) {
    out.skipped = "no image";
    return out;
  }
  out.has_image = true;
  auto rgb = decode_rgb(sw.image->data);
  if (!rgb) {
    out.skipped = rgb.error().message;
    return out;
  }
  options.capture = static_cast<std::uint16_t>(index);
  auto r = colour_cloud(sw.cloud, *rgb, calibration, calib_name, options,
                        sw.rig.T_arm_laser.translation(), "sweep " + std::to_string(sw.id));
  if (!r) return tl::unexpected(r.error());
  out.coloured = std::move(*r);
  return out;
}

}  // namespace lasercam::ws

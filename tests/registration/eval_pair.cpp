// One pair of sweeps of a simulated log against the truth, by each registration method:
// for tracing a pair that the map graph or a sequence gets wrong.
//   eval_pair DIR FROM TO [--prior] [--plane-terms] [--cell M] [--target-spacing M] [--source-voxel M]
// DIR holds lasercam.lcmlog and truth/ (poses.tum, and rig.toml when the recording has rig
// errors: the sweeps are then assembled with the true rig). FROM and TO are sweep indices;
// the result is T_FROM_TO. --prior starts each method from the true motion; --plane-terms
// sets RegistrationOptions::plane_terms (the planes' matches in the fine ICP); the ICP options
// are IcpOptions' fields of the same names. Prints, per method, the error against the truth
// (translation, rotation and its axis in FROM's base frame).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"

using namespace lasercam;

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: eval_pair DIR FROM TO [--prior] [--plane-terms] [--cell M] [--target-spacing M] [--source-voxel M]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int from = std::atoi(argv[2]), to = std::atoi(argv[3]);
  bool with_prior = false, plane_terms = false;
  ws::IcpOptions icp;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--prior") with_prior = true;
    else if (a == "--plane-terms") plane_terms = true;
    else if (a == "--cell" && has_value) icp.cell_m = std::atof(argv[++i]);
    else if (a == "--target-spacing" && has_value) icp.target_spacing_m = std::atof(argv[++i]);
    else if (a == "--source-voxel" && has_value) icp.source_voxel_m = std::atof(argv[++i]);
    else {
      std::fprintf(stderr, "eval_pair: unknown or incomplete option %s\n", a.c_str());
      return 2;
    }
  }
  auto log = ws::read_log(dir + "/lasercam.lcmlog");
  if (!log) {
    std::fprintf(stderr, "eval_pair: %s\n", log.error().message.c_str());
    return 1;
  }
  ws::SweepOptions so;
  if (std::filesystem::exists(dir + "/truth/rig.toml")) {
    auto rig = load_rig(dir + "/truth/rig.toml");
    if (!rig) {
      std::fprintf(stderr, "eval_pair: %s\n", rig.error().message.c_str());
      return 1;
    }
    so.rig = *rig;
  }
  auto set = ws::assemble_sweeps(*log, so);
  auto truth = ws::read_tum(dir + "/truth/poses.tum");
  if (!set || !truth) {
    std::fprintf(stderr, "eval_pair: %s\n", (!set ? set.error() : truth.error()).message.c_str());
    return 1;
  }
  const auto n = static_cast<int>(set->sweeps.size());
  if (from < 0 || to < 0 || from >= n || to >= n || from == to) {
    std::fprintf(stderr, "eval_pair: sweeps %d and %d: the log has %d sweeps (0..%d)\n", from, to, n, n - 1);
    return 2;
  }
  const auto pose_at = [&](const ws::Sweep& sw) {
    const ws::StampedPose* best = &truth->front();
    for (const auto& p : *truth)
      if (std::abs(p.t_s - sw.start_utime * 1e-6) < std::abs(best->t_s - sw.start_utime * 1e-6)) best = &p;
    return best->T;
  };
  const ws::Sweep& a = set->sweeps[static_cast<std::size_t>(from)];
  const ws::Sweep& b = set->sweeps[static_cast<std::size_t>(to)];
  const ws::Cloud target = ws::in_base_frame(a, a.cloud), source = ws::in_base_frame(b, b.cloud);
  const Eigen::Isometry3d T_true = pose_at(a).inverse() * pose_at(b);
  std::printf("pair %d->%d: true motion %.3f %.3f %.3f m, %.2f deg\n", from, to, T_true.translation().x(),
              T_true.translation().y(), T_true.translation().z(),
              Eigen::AngleAxisd(T_true.linear()).angle() * 180.0 / std::numbers::pi);
  for (const auto method : {ws::RegistrationMethod::kPlanes, ws::RegistrationMethod::kPlanesIcp, ws::RegistrationMethod::kIcp}) {
    ws::RegistrationOptions opt;
    opt.method = method;
    opt.icp = icp;
    opt.plane_terms = plane_terms;
    const auto r = ws::register_pair(source, target, with_prior ? std::optional(T_true) : std::nullopt, opt);
    const Eigen::Isometry3d E = T_true.inverse() * r.T_target_source;
    const Eigen::AngleAxisd aa(E.linear());
    const Eigen::Vector3d axis = T_true.linear() * aa.axis();
    std::printf("  %-10s %s: off %.4f m (%.4f %.4f %.4f), %.3f deg about %.2f %.2f %.2f; planes matched %zu, "
                "ICP inliers %zu of %zu, overlap %.3f\n",
                ws::method_name(method), r.converged ? "converged" : "NOT converged", E.translation().norm(),
                E.translation().x(), E.translation().y(), E.translation().z(),
                aa.angle() * 180.0 / std::numbers::pi, axis.x(), axis.y(), axis.z(), r.planes_matched,
                r.icp_inliers, r.icp_source_points, r.overlap);
  }
  return 0;
}

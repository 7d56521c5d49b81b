// One pair of sweeps of a simulated log against the truth, by each registration method:
// for tracing a pair that the map graph or a sequence gets wrong.
//   eval_pair DIR FROM TO [--prior] [--plane-terms] [--cell M] [--target-spacing M] [--source-voxel M]
//            [--decompose [--gate M]] [--graph]
// DIR holds lasercam.lcmlog and truth/ (poses.tum, and rig.toml when the recording has rig
// errors: the sweeps are then assembled with the true rig). FROM and TO are sweep indices;
// the result is T_FROM_TO. --prior starts each method from the true motion; --plane-terms
// sets RegistrationOptions::plane_terms (the planes' matches in the fine ICP); the ICP options
// are IcpOptions' fields of the same names. Prints, per method, the error against the truth
// (translation, rotation and its axis in FROM's base frame). --decompose: where the fine
// ICP converges from the truth, and its first step there at a fixed gate split by the kind of
// correspondence (which points pull it off the truth; EVAL_PAIR_TRACE=1 prints every
// iteration). --graph (TO = FROM + 1): the map graph on FROM-1, FROM, TO, so that FROM->TO is
// registered as the map does, with the previous step as its prior. EVAL_PAIR_PLANES=1 lists
// both sweeps' plane patches.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>

#include "lasercam/ws/log.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/planes.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"

using namespace lasercam;

namespace {

// --decompose: why the fine ICP leaves the truth. From the true motion, the one-step update of
// the point-to-plane normal equations at a fixed gate (H^-1 g, as refine_icp's first step
// at that gate), split by the kind of correspondence, and where the ICP converges from the
// truth; each split's share of the update says which points pull it away.
void decompose(const ws::Cloud& source, const ws::Cloud& target, const Eigen::Isometry3d& T_true,
               const ws::RegistrationOptions& opt, double gate) {
  ws::PreparedCloud src(source, opt), tgt(target, opt);
  const auto& pts = src.icp_points();
  const ws::IcpTarget& fine = tgt.fine();
  const auto from_truth = ws::refine_icp(pts, fine, T_true, opt.icp);
  const auto report = [&](const char* what, const Eigen::Isometry3d& T) {
    const Eigen::Isometry3d E = T_true.inverse() * T;
    const Eigen::AngleAxisd aa(E.linear());
    const Eigen::Vector3d axis = T_true.linear() * aa.axis();
    std::printf("  %s: off %.4f m (%.4f %.4f %.4f), %.3f deg about %.2f %.2f %.2f\n", what,
                E.translation().norm(), E.translation().x(), E.translation().y(), E.translation().z(),
                aa.angle() * 180.0 / std::numbers::pi, axis.x(), axis.y(), axis.z());
  };
  report("fine ICP from the truth", from_truth.T_target_source);
  if (std::getenv("EVAL_PAIR_TRACE") != nullptr) {
    for (int it = 1; it <= opt.icp.max_iterations; ++it) {
      ws::IcpOptions o = opt.icp;
      o.max_iterations = it;
      const auto r = ws::refine_icp(pts, fine, T_true, o);
      char what[64];
      std::snprintf(what, sizeof what, "iteration %2d (%zu inliers, rmse %.4f)", it, r.icp_inliers, r.icp_rmse_m);
      report(what, r.T_target_source);
      if (r.iterations < it) break;
    }
  }
  {
    // Where the horizontal surfaces went: the sweeps' points well below and above the base,
    // with normals, in the fine target and in the ICP's source sample.
    const auto& nt = tgt.normals();
    std::size_t low = 0, low_n = 0, high = 0, high_n = 0;
    for (std::size_t i = 0; i < target.size(); ++i) {
      const float z = target.xyz[i].z();
      if (z < -0.5f) ++low, low_n += nt[i].squaredNorm() > 0.5f && std::abs(nt[i].z()) > 0.95f;
      if (z > 1.2f) ++high, high_n += nt[i].squaredNorm() > 0.5f && std::abs(nt[i].z()) > 0.95f;
    }
    std::size_t fl = 0, fh = 0, sl = 0, sh = 0, sl_hit = 0;
    for (std::size_t j = 0; j < fine.size(); ++j) fl += fine.point(static_cast<int>(j)).z() < -0.5f, fh += fine.point(static_cast<int>(j)).z() > 1.2f;
    for (const auto& q : pts) {
      const Eigen::Vector3f p = T_true.cast<float>() * q;
      if (p.z() < -0.5f) {
        ++sl;
        sl_hit += fine.nearest(p, static_cast<float>(gate)) >= 0;
      }
      sh += p.z() > 1.2f;
    }
    std::printf("  target: %zu points, %zu below -0.5 m (%zu with a horizontal normal), %zu above 1.2 m (%zu); "
                "fine target %zu points, %zu below, %zu above; source sample %zu, %zu below (%zu within the gate), %zu above\n",
                target.size(), low, low_n, high, high_n, fine.size(), fl, fh, pts.size(), sl, sl_hit, sh);
  }
  // Categories: the target normal's kind, the source point's range, the residual's size.
  constexpr int kKinds = 10;
  const char* names[kKinds] = {"normal: floor (n_z>0.95, below base)", "normal: ceiling (n_z>0.95, above)",
                               "normal: wall (|n_z|<0.3)", "normal: slanted",
                               "range < 3 m", "range 3-6 m", "range > 6 m",
                               "|r| < 1 cm", "|r| 1-3 cm", "|r| > 3 cm"};
  using V6 = Eigen::Matrix<double, 6, 1>;
  V6 g[kKinds];
  double wsum[kKinds] = {};
  int count[kKinds] = {};
  for (auto& v : g) v.setZero();
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  V6 gall = V6::Zero();
  const double kappa = (gate / 3.0) * (gate / 3.0);
  const Eigen::Matrix3f R = T_true.linear().cast<float>();
  const Eigen::Vector3f t = T_true.translation().cast<float>();
  for (const auto& s : pts) {
    const Eigen::Vector3f p = R * s + t;
    float d2 = 0.0f;
    const int j = fine.nearest(p, static_cast<float>(gate), &d2);
    if (j < 0) continue;
    const Eigen::Vector3d n = fine.normal(j).cast<double>();
    const Eigen::Vector3d pd = p.cast<double>();
    const double r = n.dot(pd - fine.point(j).cast<double>());
    V6 J;
    J.head<3>() = pd.cross(n);
    J.tail<3>() = n;
    const double w = (kappa / (kappa + r * r)) * (kappa / (kappa + r * r));
    H += w * J * J.transpose();
    gall += w * r * J;
    int k[3];
    const double nz = std::abs(n.z());
    k[0] = nz > 0.95 ? (pd.z() < 0.0 ? 0 : 1) : nz < 0.3 ? 2 : 3;
    const double range = s.norm();
    k[1] = range < 3.0 ? 4 : range < 6.0 ? 5 : 6;
    k[2] = std::abs(r) < 0.01 ? 7 : std::abs(r) < 0.03 ? 8 : 9;
    for (int c : k) {
      g[c] += w * r * J;
      wsum[c] += w;
      ++count[c];
    }
  }
  const auto ldlt = H.ldlt();
  const auto show = [&](const char* what, const V6& gc, int cnt, double w) {
    const V6 dx = -ldlt.solve(gc);
    std::printf("    %-40s %6d pts, weight %8.1f: rot %+.3f %+.3f %+.3f deg, trans %+.2f %+.2f %+.2f cm\n", what,
                cnt, w, dx(0) * 180.0 / std::numbers::pi, dx(1) * 180.0 / std::numbers::pi,
                dx(2) * 180.0 / std::numbers::pi, dx(3) * 100.0, dx(4) * 100.0, dx(5) * 100.0);
  };
  std::printf("  one step from the truth at gate %.3f m (rotation in the target's base frame):\n", gate);
  int total = 0;
  double wt = 0.0;
  for (int c = 0; c < 4; ++c) total += count[c], wt += wsum[c];
  show("all", gall, total, wt);
  for (int c = 0; c < kKinds; ++c) show(names[c], g[c], count[c], wsum[c]);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: eval_pair DIR FROM TO [--prior] [--plane-terms] [--cell M] [--target-spacing M] [--source-voxel M] [--decompose [--gate M]] [--graph]\n");
    return 2;
  }
  const std::string dir = argv[1];
  const int from = std::atoi(argv[2]), to = std::atoi(argv[3]);
  bool with_prior = false, plane_terms = false, decomposition = false, graph = false;
  double gate = 0.05;
  ws::IcpOptions icp;
  for (int i = 4; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--prior") with_prior = true;
    else if (a == "--plane-terms") plane_terms = true;
    else if (a == "--decompose") decomposition = true;
    else if (a == "--graph") graph = true;
    else if (a == "--gate" && has_value) gate = std::atof(argv[++i]);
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
  if (std::getenv("EVAL_PAIR_PLANES") != nullptr) {
    // Every patch of both sweeps, each in its own base frame.
    const ws::RegistrationOptions ro;
    const Eigen::Vector3d viewpoint = ws::laser_viewpoint(set->rig);
    std::printf("  laser at mid-nod (base frame): %.3f %.3f %.3f\n", viewpoint.x(), viewpoint.y(), viewpoint.z());
    for (const auto* c : {&target, &source}) {
      const auto ex = ws::extract_planes(*c, ro.planes);
      std::printf("  %s patches:\n", c == &target ? "target" : "source");
      for (std::size_t i = 0; i < ex.patches.size(); ++i) {
        const auto& p = ex.patches[i];
        std::printf("    %2zu n %+.3f %+.3f %+.3f c %+.2f %+.2f %+.2f points %5zu rms %.4f half %.2f x %.2f m, "
                    "laser (mid-nod) %.3f m from it\n", i,
                    p.normal.x(), p.normal.y(), p.normal.z(), p.centroid.x(), p.centroid.y(), p.centroid.z(),
                    p.point_count, p.rms_m, p.half_major, p.half_minor, std::abs(p.signed_distance(viewpoint)));
      }
    }
  }
  if (graph && from > 0 && to == from + 1) {
    // The map graph on FROM-1, FROM, TO: the sequential pair FROM->TO with the previous
    // step as its prior, as the map registers it.
    ws::MappingOptions mo;
    mo.registration.icp = icp;
    mo.registration.plane_terms = plane_terms;
    mo.viewpoint = ws::laser_viewpoint(set->rig);
    mo.loop_closure = false;
    const ws::Sweep& z = set->sweeps[static_cast<std::size_t>(from - 1)];
    const std::vector<ws::Cloud> clouds{ws::in_base_frame(z, z.cloud), target, source};
    const ws::MapGraph g = ws::build_map_graph(clouds, {}, mo);
    for (const auto& e : g.edges) {
      const ws::Sweep* s3[3] = {&z, &a, &b};
      const Eigen::Isometry3d t = pose_at(*s3[e.from]).inverse() * pose_at(*s3[e.to]);
      const Eigen::Isometry3d E = t.inverse() * e.T_from_to;
      std::printf("  graph edge %d->%d %s: off %.4f m, %.3f deg; %s\n", from - 1 + e.from, from - 1 + e.to,
                  ws::verdict_name(e.verdict), E.translation().norm(),
                  Eigen::AngleAxisd(E.linear()).angle() * 180.0 / std::numbers::pi, e.registration.message.c_str());
    }
  }
  if (decomposition) {
    ws::RegistrationOptions opt;
    opt.icp = icp;
    decompose(source, target, T_true, opt, gate);
  }
  return 0;
}

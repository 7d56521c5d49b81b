// Planar patches and plane-based egomotion on synthetic scenes with known motion (no prior),
// a corridor (degeneracy), and the real pairs in ../shared/data.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <numbers>
#include <string>

#include "lasercam/transform.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/planes.hpp"
#include "lasercam/ws/registration.hpp"
#include "synthetic_scene.hpp"

namespace lasercam {
namespace {

using test::pose;
using test::rot_err_deg;
using test::trans_err_m;

// The patch whose normal is closest to n (world normal expressed in the sweep frame).
const ws::PlanePatch* find_patch(const std::vector<ws::PlanePatch>& ps, const Eigen::Vector3d& n,
                                 double offset) {
  const ws::PlanePatch* best = nullptr;
  double bc = 1e9;
  for (const auto& p : ps) {
    const double c = (1.0 - p.normal.dot(n)) * 100.0 + std::abs(p.offset - offset);
    if (c < bc) {
      bc = c;
      best = &p;
    }
  }
  return best;
}

void expect_room_planes(const ws::PlaneExtraction& ex, double normal_deg, double offset_m) {
  ASSERT_GE(ex.patches.size(), 6u);
  // Sensor at (0,0,1), identity orientation: floor z=0 seen as n=(0,0,1), d = -1
  // (n . x = d with n towards the sensor); ceiling n=(0,0,-1), d = -2; front wall x=8: n=(-1,0,0), d=-8.
  struct Truth {
    Eigen::Vector3d n;
    double d;
  };
  const Truth truth[] = {{{0, 0, 1}, -1.0}, {{0, 0, -1}, -2.0}, {{-1, 0, 0}, -8.0},
                         {{0, 1, 0}, -4.5}, {{0, -1, 0}, -4.5}};
  for (const auto& t : truth) {
    const ws::PlanePatch* p = find_patch(ex.patches, t.n, t.d);
    ASSERT_NE(p, nullptr);
    EXPECT_LT(std::acos(std::min(1.0, p->normal.dot(t.n))) * 180.0 / std::numbers::pi, normal_deg)
        << t.n.transpose();
    EXPECT_NEAR(p->offset, t.d, offset_m) << t.n.transpose();
    EXPECT_GT(p->point_count, 500u);
    EXPECT_LT(p->rms_m, 0.02);
  }
}

TEST(Planes, OrganisedRoomGivesTheWallsFloorAndCeiling) {
  const auto scene = test::room();
  const ws::Cloud c = test::sweep(scene, pose(0, 0, 1, 0, 0, 0), {});
  const ws::PlaneExtraction ex = ws::extract_planes(c);
  EXPECT_TRUE(ex.organised);
  expect_room_planes(ex, 0.5, 0.02);
  // Covariance and extent are the patch's own: the floor's spread is metres, its thickness not.
  const ws::PlanePatch* floor = find_patch(ex.patches, {0, 0, 1}, -1.0);
  EXPECT_GT(floor->half_major, 2.0);
  EXPECT_LT(floor->normal.transpose() * floor->covariance * floor->normal, 4e-4);
}

TEST(Planes, UnorganisedRoomGivesTheSamePlanes) {
  const auto scene = test::room();
  const ws::Cloud c = test::unorganised(test::sweep(scene, pose(0, 0, 1, 0, 0, 0), {}));
  const ws::PlaneExtraction ex = ws::extract_planes(c);
  EXPECT_FALSE(ex.organised);
  expect_room_planes(ex, 1.0, 0.03);
}

// A "plane" through the sensor is the laser's own scan plane (scans repeated at one tilt where
// the arm turns at the end of a nod), not a surface: it is dropped with its normals, and the
// room's planes stay.
TEST(Planes, APlaneThroughTheSensorIsDroppedAsAScanPlane) {
  const auto scene = test::room();
  ws::Cloud c = test::unorganised(test::sweep(scene, pose(0, 0, 1, 0, 0, 0), {}));
  // The fan: points of the plane z = 0.27 x through the sensor (the origin), 1-4 m ahead,
  // across 2 m, 2 cm apart, as a wall-to-floor scan repeated at a 15-degree tilt lies.
  const std::size_t fan_first = c.size();
  for (double x = 1.0; x <= 4.0; x += 0.02)
    for (double y = -1.0; y <= 1.0; y += 0.02) c.xyz.emplace_back(x, y, 0.27 * x);
  const auto through_sensor = [](const ws::PlaneExtraction& ex) {
    std::size_t n = 0;
    for (const auto& p : ex.patches) n += std::abs(p.offset) < 0.15;
    return n;
  };
  // Without a viewpoint (the default: the caller does not know where the sensor is) the fan
  // is a patch.
  ASSERT_GE(through_sensor(ws::extract_planes(c)), 1u);
  ws::PlaneOptions at_origin;
  at_origin.viewpoint = Eigen::Vector3d::Zero();
  const ws::PlaneExtraction ex = ws::extract_planes(c, at_origin);
  EXPECT_EQ(through_sensor(ex), 0u);
  expect_room_planes(ex, 1.0, 0.03);
  std::size_t fan_normals = 0;
  for (std::size_t i = fan_first; i < c.size(); ++i)
    fan_normals += ex.normals[i].squaredNorm() > 0.5f;
  EXPECT_LT(fan_normals, (c.size() - fan_first) / 10);  // the fan's points keep no normal
}

TEST(PlaneMotion, ClosedFormRecoversAnExactMotion) {
  // Three orthogonal planes and a fourth oblique one, moved by a known T.
  std::vector<ws::PlanePatch> src;
  const Eigen::Vector3d ns[] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, Eigen::Vector3d(1, 1, 1).normalized()};
  const double ds[] = {-3.0, -2.0, -1.0, -4.0};
  for (int i = 0; i < 4; ++i) {
    ws::PlanePatch p;
    p.normal = ns[i];
    p.offset = ds[i];
    p.centroid = ns[i] * ds[i];
    p.point_count = 100;
    src.push_back(p);
  }
  const Eigen::Isometry3d T = pose(1.2, -0.7, 0.3, 3, -4, 14);
  std::vector<ws::PlanePatch> tgt;
  std::vector<ws::PlaneMatch> m;
  for (int i = 0; i < 4; ++i) {
    tgt.push_back(ws::transform_patch(src[i], T.linear(), T.translation()));
    m.push_back({i, i, 1.0});
  }
  const ws::PlaneMotion pm = ws::solve_plane_motion(src, tgt, m, Eigen::Vector3d::Zero());
  EXPECT_LT(rot_err_deg(pm.T_target_source, T), 1e-6);
  EXPECT_LT(trans_err_m(pm.T_target_source, T), 1e-9);
  EXPECT_TRUE(pm.unconstrained_translation.empty());
}

struct MotionCase {
  double x, y, z, roll, pitch, yaw;
};

class RoomMotion : public ::testing::TestWithParam<MotionCase> {};

// Source = the sweep after the motion, target = before; no prior.
TEST_P(RoomMotion, PlanesAndIcpConvergeWithoutPrior) {
  const MotionCase m = GetParam();
  const auto scene = test::room();
  const Eigen::Isometry3d T_w_a = pose(0, 0, 1, 0, 0, 0);
  const Eigen::Isometry3d T_w_b = T_w_a * pose(m.x, m.y, m.z, m.roll, m.pitch, m.yaw);
  test::Scanner sa, sb;
  sb.seed = 2;
  const ws::Cloud a = test::sweep(scene, T_w_a, sa);
  const ws::Cloud b = test::sweep(scene, T_w_b, sb);
  const Eigen::Isometry3d truth = T_w_a.inverse() * T_w_b;

  ws::RegistrationOptions opt;
  opt.method = ws::RegistrationMethod::kPlanes;
  const ws::RegistrationResult rp = ws::register_pair(b, a, std::nullopt, opt);
  EXPECT_TRUE(rp.converged) << rp.message;
  EXPECT_GE(rp.planes_matched, 5u);
  EXPECT_FALSE(rp.degenerate);
  // docs/registration.md ("Synthetic") claims planes within 6 mm and 0.08 degree and
  // planes+icp within 1.4 mm and 0.010 degree on these five motions (the worst measured;
  // 1.2 mm and 0.017 degree before the ICP thinned to centroids). The planes' bounds are
  // their claim with a margin of 50 %, planes+icp's its claim with 30 %.
  EXPECT_LT(trans_err_m(rp.T_target_source, truth), 1.5 * 0.006);
  EXPECT_LT(rot_err_deg(rp.T_target_source, truth), 1.5 * 0.08);

  opt.method = ws::RegistrationMethod::kPlanesIcp;
  const ws::RegistrationResult ri = ws::register_pair(b, a, std::nullopt, opt);
  EXPECT_TRUE(ri.converged) << ri.message;
  EXPECT_LT(trans_err_m(ri.T_target_source, truth), 1.3 * 0.0014);
  EXPECT_LT(rot_err_deg(ri.T_target_source, truth), 1.3 * 0.010);
  EXPECT_GT(ri.overlap, 0.5);
  EXPECT_LT(ri.inlier_rmse_m, 0.05);  // includes the target's point spacing at range
  std::printf("motion (%.1f %.1f %.1f m, %.0f %.0f %.0f deg): planes %.3f m %.3f deg (%zu/%zu, %zu hyp), "
              "planes+icp %.4f m %.4f deg, %d it; %.1f ms planes, %.1f ms icp\n",
              m.x, m.y, m.z, m.roll, m.pitch, m.yaw, trans_err_m(rp.T_target_source, truth),
              rot_err_deg(rp.T_target_source, truth), rp.planes_matched, rp.planes_source,
              rp.hypotheses, trans_err_m(ri.T_target_source, truth),
              rot_err_deg(ri.T_target_source, truth), ri.iterations, 1e3 * ri.seconds_planes, 1e3 * ri.seconds_icp);
}

INSTANTIATE_TEST_SUITE_P(UpTo2m15deg, RoomMotion,
                         ::testing::Values(MotionCase{0.3, 0.1, 0, 0, 0, 3},
                                           MotionCase{1.5, -0.8, 0, 0, 0, 15},
                                           MotionCase{2.0, 0.0, 0, 0, 0, -15},
                                           MotionCase{-1.2, 1.4, 0.1, 2, -3, 12},
                                           MotionCase{1.0, 1.0, 0, 0, 0, -10}),
                         [](const auto& info) { return "motion" + std::to_string(info.index); });

// Sweeps of the scene from two poses, their range noise drawn with seeds seed and seed + 1.
std::pair<ws::Cloud, ws::Cloud> sweep_pair(const test::Scene& scene, const Eigen::Isometry3d& T_w_a,
                                           const Eigen::Isometry3d& T_w_b, test::Scanner sc,
                                           unsigned seed) {
  sc.seed = seed;
  ws::Cloud a = test::sweep(scene, T_w_a, sc);
  sc.seed = seed + 1;
  return {std::move(a), test::sweep(scene, T_w_b, sc)};
}

// Range noise must not bias the fine ICP. Thinning a sweep to the first point of each voxel
// did: along a ray at grazing incidence, the first scan line to reach a floor voxel gets
// there with a long range (below the floor), so source and target were each biased, by
// different amounts; the ICP came out 1.2-1.6 mm low and pitched by 0.018-0.020 degree on
// every noise draw of this pair. Over four draws the mean error's z and pitch are held to a
// third of that or less (docs/registration.md, "Thinning to centroids", has the figures).
TEST(FineIcp, RangeNoiseDoesNotBiasIt) {
  const auto scene = test::room();
  test::Scanner sc;
  sc.el_step_deg = 0.4;
  const Eigen::Isometry3d T_w_a = pose(0, 0, 1, 0, 0, 0);
  const Eigen::Isometry3d truth = pose(0.3, 0.1, 0, 0, 0, 3);
  Eigen::Vector3d t_sum = Eigen::Vector3d::Zero(), r_sum = Eigen::Vector3d::Zero();
  const int draws = 4;
  for (int k = 0; k < draws; ++k) {
    const auto [a, b] =
        sweep_pair(scene, T_w_a, T_w_a * truth, sc, static_cast<unsigned>(11 + 100 * k));
    const ws::RegistrationResult r =
        ws::register_pair(b, a, std::nullopt, ws::RegistrationOptions{});
    ASSERT_TRUE(r.converged) << r.message;
    const Eigen::Isometry3d E = truth.inverse() * r.T_target_source;
    const Eigen::AngleAxisd aa(E.linear());
    const Eigen::Vector3d w = aa.axis() * aa.angle() * 180.0 / std::numbers::pi;
    std::printf("draw %d: error %.2f %.2f %.2f mm, %.1f %.1f %.1f mdeg\n", k,
                1e3 * E.translation().x(), 1e3 * E.translation().y(), 1e3 * E.translation().z(),
                1e3 * w.x(), 1e3 * w.y(), 1e3 * w.z());
    t_sum += E.translation();
    r_sum += w;
  }
  const Eigen::Vector3d t_mean = t_sum / draws, r_mean = r_sum / draws;
  EXPECT_LT(std::abs(t_mean.z()), 0.0004) << "mean z error, m";
  EXPECT_LT(std::abs(r_mean.y()), 0.005) << "mean pitch error, deg";
  EXPECT_LT(t_mean.norm(), 0.0012) << "mean translation error, m";
}

TEST(Corridor, PlanesFlagTheFreeDirection) {
  const auto scene = test::corridor();
  test::Scanner sc;
  sc.max_range_m = 8.0;
  const Eigen::Isometry3d T_w_a = pose(0, 0, 1.2, 0, 0, 0);
  const Eigen::Isometry3d T_w_b = pose(0.8, 0.1, 1.2, 0, 0, 4);
  const auto [a, b] = sweep_pair(scene, T_w_a, T_w_b, sc, 3);
  const Eigen::Isometry3d truth = T_w_a.inverse() * T_w_b;
  ws::RegistrationOptions opt;
  opt.method = ws::RegistrationMethod::kPlanes;
  const ws::RegistrationResult r = ws::register_pair(b, a, std::nullopt, opt);
  EXPECT_TRUE(r.degenerate);
  ASSERT_EQ(r.unconstrained_translation.size(), 1u);
  // The free direction is the corridor's axis (x in the target frame).
  EXPECT_GT(std::abs(r.unconstrained_translation[0].x()), 0.99);
  EXPECT_TRUE(r.unconstrained_rotation.empty());
  // The constrained part is right: rotation, and translation across the corridor.
  EXPECT_LT(rot_err_deg(r.T_target_source, truth), 0.5);
  const Eigen::Vector3d e = r.T_target_source.translation() - truth.translation();
  EXPECT_LT(std::hypot(e.y(), e.z()), 0.05);
  const std::string json = ws::to_json(r);
  EXPECT_NE(json.find("\"degenerate\":true"), std::string::npos);
}

// The diagnostics are JSON: a number that is not finite is null (never 0, never "nan"), the
// free directions arrays of three numbers.
TEST(RegistrationJson, NonFiniteNumbersAreNullAndDirectionsAreArrays) {
  ws::RegistrationResult r;
  r.method = "planes";
  r.message = "a \"quoted\" note";
  r.plane_rms_angle_deg = std::numeric_limits<double>::quiet_NaN();
  r.translation_eigenvalues = Eigen::Vector3d(std::numeric_limits<double>::infinity(), 0.5, 1.0);
  r.unconstrained_translation.push_back(Eigen::Vector3d::UnitX());
  const std::string json = ws::to_json(r);
  EXPECT_NE(json.find("\"plane_rms_angle_deg\":null"), std::string::npos) << json;
  EXPECT_NE(json.find("\"translation_eigenvalues\":[null,0.5,1]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"unconstrained_translation\":[[1,0,0]]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"message\":\"a \\\"quoted\\\" note\""), std::string::npos) << json;
  EXPECT_EQ(json.find("nan"), std::string::npos) << json;
  EXPECT_EQ(json.find('\n'), std::string::npos) << json;
}

// --- Real pairs ---------------------------------------------------------------------------

std::string shared(const std::string& rel) { return std::string(LASERCAM_SHARED_DATA_DIR) + "/" + rel; }

TEST(RealPairs, SmallGicpPairWithin5cmAnd1deg) {
  const std::string dir = shared("small-gicp-pair");
  if (!std::filesystem::exists(dir + "/source.ply")) GTEST_SKIP() << "no " << dir;
  auto src = ws::read_cloud(dir + "/source.ply");
  auto tgt = ws::read_cloud(dir + "/target.ply");
  ASSERT_TRUE(src) << src.error().message;
  ASSERT_TRUE(tgt) << tgt.error().message;
  std::ifstream f(dir + "/T_target_source.txt");
  double m[16];
  for (double& v : m) ASSERT_TRUE(f >> v);
  const Eigen::Isometry3d truth = transform_from_row_major(m);
  for (auto method : {ws::RegistrationMethod::kPlanesIcp, ws::RegistrationMethod::kIcp}) {
    ws::RegistrationOptions opt;
    opt.method = method;
    const ws::RegistrationResult r = ws::register_pair(*src, *tgt, std::nullopt, opt);
    std::printf("small_gicp %s: %.4f m %.4f deg, planes %zu/%zu matched %zu, rmse %.4f overlap %.3f\n",
                ws::method_name(method), trans_err_m(r.T_target_source, truth),
                rot_err_deg(r.T_target_source, truth), r.planes_source, r.planes_target,
                r.planes_matched, r.inlier_rmse_m, r.overlap);
    EXPECT_TRUE(r.converged) << r.message;
    EXPECT_LT(trans_err_m(r.T_target_source, truth), 0.05) << ws::method_name(method);
    EXPECT_LT(rot_err_deg(r.T_target_source, truth), 1.0) << ws::method_name(method);
  }
}

TEST(RealPairs, PclRoomScansRegisterWithRmseAndOverlap) {
  const std::string dir = shared("pcl-room-scans");
  if (!std::filesystem::exists(dir + "/room_scan1.pcd")) GTEST_SKIP() << "no " << dir;
  auto tgt = ws::read_cloud(dir + "/room_scan1.pcd");
  auto src = ws::read_cloud(dir + "/room_scan2.pcd");
  ASSERT_TRUE(src) << src.error().message;
  ASSERT_TRUE(tgt) << tgt.error().message;
  ws::RegistrationOptions opt;
  opt.method = ws::RegistrationMethod::kPlanesIcp;
  const ws::RegistrationResult r = ws::register_pair(*src, *tgt, std::nullopt, opt);
  const Eigen::Vector3d t = r.T_target_source.translation();
  std::printf("pcl room: t = %.3f %.3f %.3f, yaw %.2f deg, planes %zu/%zu matched %zu, "
              "inlier rmse %.4f m (within %.2f m), overlap %.3f\n",
              t.x(), t.y(), t.z(), rot_err_deg(r.T_target_source, Eigen::Isometry3d::Identity()),
              r.planes_source, r.planes_target, r.planes_matched, r.inlier_rmse_m,
              r.inlier_distance_m, r.overlap);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.overlap, 0.5);
  EXPECT_LT(r.inlier_rmse_m, 0.05);
}

}  // namespace
}  // namespace lasercam

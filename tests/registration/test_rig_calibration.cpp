// Rig self-calibration (ws/rig_calibration.hpp) on synthetic sweeps of a room of planes, cast
// here with a rig that differs from the nominal one, against that truth. The aims are
// issue 16's, as docs/rig-calibration.md states them: the mount within 2 mm and 0.05 degree
// in the observable degrees of freedom, the encoder offset and the backlash within 0.03
// degree.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lasercam/ws/rig_calibration.hpp"

#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {

struct Plane {
  Eigen::Vector3d n;  // unit, pointing into the room
  double d;           // n . x = d on the plane
};

// An 11 x 7 m room 2.6 m high with a 1.2 x 0.8 m pillar box near one wall (its faces as
// infinite planes would hide the room, so the box is cast as a box).
struct Room {
  std::vector<Plane> walls;
  Eigen::Vector3d box_lo{6.0, 1.8, -0.9}, box_hi{7.2, 2.6, 1.7};
  Room() {
    // World: z up, floor at z = -0.9 (the tilt axis 0.9 m above the floor).
    walls.push_back({Eigen::Vector3d::UnitZ(), -0.9});
    walls.push_back({-Eigen::Vector3d::UnitZ(), -1.7});
    walls.push_back({Eigen::Vector3d::UnitX(), -2.0});
    walls.push_back({-Eigen::Vector3d::UnitX(), -9.0});
    walls.push_back({Eigen::Vector3d::UnitY(), -3.5});
    walls.push_back({-Eigen::Vector3d::UnitY(), -3.5});
  }
  // Range along the ray from o in direction u (unit), or -1.
  [[nodiscard]] double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& u) const {
    double best = 1e9;
    for (const auto& p : walls) {
      const double den = p.n.dot(u);
      if (den >= -1e-9) continue;  // leaving through the wall's back
      const double t = (p.d - p.n.dot(o)) / den;
      if (t > 0) best = std::min(best, t);
    }
    // The box (slab test).
    double t0 = 0, t1 = 1e9;
    bool hit = true;
    for (int i = 0; i < 3 && hit; ++i) {
      if (std::abs(u[i]) < 1e-12) {
        hit = o[i] >= box_lo[i] && o[i] <= box_hi[i];
        continue;
      }
      double a = (box_lo[i] - o[i]) / u[i], b = (box_hi[i] - o[i]) / u[i];
      if (a > b) std::swap(a, b);
      t0 = std::max(t0, a);
      t1 = std::min(t1, b);
      hit = t0 <= t1;
    }
    if (hit && t0 > 0) best = std::min(best, t0);
    return best < 1e8 ? best : -1.0;
  }
};

Rig nominal_rig() {
  Rig r;
  r.T_arm_laser = make_transform_rpy(0, 0, 0, Eigen::Vector3d(0, 0, 0.10));
  r.tilt_axis = Eigen::Vector3d::UnitY();
  r.tilt_min_rad = deg_to_rad(-15);
  r.tilt_max_rad = deg_to_rad(15);
  return r;
}

// The shipped robot's errors (issue 16): 4 mm / 0.4 degree mount, 0.25 degree encoder zero,
// 0.1 degree backlash.
Rig true_rig() {
  Rig r = nominal_rig();
  r.T_arm_laser = r.T_arm_laser * make_transform_rpy(deg_to_rad(0.25), deg_to_rad(-0.2), deg_to_rad(0.3),
                                                     Eigen::Vector3d(0.003, -0.002, 0.0025));
  r.encoder_offset_rad = deg_to_rad(0.25);
  r.backlash_rad = deg_to_rad(0.1);
  return r;
}

// Sweep k from the planar pose (x, y, yaw): 140 scans from one limit to the other (up on even
// k, down on odd), 361 beams of 0.5 degree; ranges with 1 cm noise.
RigSweepBeams cast_sweep(const Room& room, const Rig& truth, const Isometry& T_world_base, int k,
                         double noise_m, std::mt19937& rng) {
  RigSweepBeams b;
  b.id = k;
  const int rows = 140, cols = 361;
  b.grid_rows = rows;
  b.grid_cols = cols;
  std::normal_distribution<double> noise(0.0, noise_m);
  const int dir = k % 2 == 0 ? 1 : -1;
  for (int row = 0; row < rows; ++row) {
    const double f = static_cast<double>(row) / (rows - 1);
    const double lo = truth.tilt_min_rad + 0.02, hi = truth.tilt_max_rad - 0.02;
    const double reported = dir > 0 ? lo + f * (hi - lo) : hi - f * (hi - lo);
    const double phi = truth.arm_angle(reported, dir);
    const Isometry T_wl = T_world_base * truth.T_base_arm(phi) * truth.T_arm_laser;
    for (int col = 0; col < cols; ++col) {
      const double a = deg_to_rad(-90.0 + 0.5 * col);
      const Eigen::Vector3d u = T_wl.linear() * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
      const double r = room.cast(T_wl.translation(), u);
      if (r <= 0.1 || r > 16.0) continue;
      b.range_m.push_back(static_cast<float>(r + noise(rng)));
      b.angle_rad.push_back(static_cast<float>(a));
      b.reported_rad.push_back(static_cast<float>(reported));
      b.direction.push_back(static_cast<std::int8_t>(dir));
      b.row.push_back(static_cast<std::uint16_t>(row));
      b.col.push_back(static_cast<std::uint16_t>(col));
    }
  }
  return b;
}

Isometry planar(double x, double y, double yaw_deg) {
  return make_transform_rpy(0, 0, deg_to_rad(yaw_deg), Eigen::Vector3d(x, y, 0));
}

struct Data {
  std::vector<RigSweepBeams> beams;
  std::vector<Isometry> truth_poses, guess_poses;
};

Data make_data(const Rig& truth, int n, double noise_m = 0.01) {
  const Room room;
  std::mt19937 rng(7);
  Data d;
  const double xs[] = {0.0, 0.8, 1.6, 2.4, 3.2, 4.0, 1.0, 2.0};
  const double ys[] = {0.0, 0.3, -0.4, 0.5, 0.0, -0.6, 1.2, -1.0};
  const double yaws[] = {0, 8, -12, 20, -25, 5, 40, -35};
  for (int k = 0; k < n; ++k) {
    const Isometry T = planar(xs[k % 8], ys[k % 8], yaws[k % 8]);
    d.truth_poses.push_back(T);
    d.beams.push_back(cast_sweep(room, truth, T, k, noise_m, rng));
    // The first estimate (a map graph with the nominal rig) is off by centimetres and tenths
    // of a degree.
    d.guess_poses.push_back(k == 0 ? T : T * make_transform_rpy(0.002, -0.003, 0.004, Eigen::Vector3d(0.02, -0.015, 0.01)));
  }
  return d;
}

TEST(RigCalibration, FindsTheMountOffsetAndBacklashWithinTheAims) {
  const Rig truth = true_rig();
  const Data d = make_data(truth, 8);
  auto cal = calibrate_rig(d.beams, d.guess_poses, nominal_rig());
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  const RigDifference before = observable_difference(nominal_rig(), truth);
  const RigDifference after = observable_difference(cal->rig, truth);
  std::printf("before: across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n",
              before.across_axis_deg, before.about_axis_deg, before.translation_m * 1e3, before.backlash_deg);
  std::printf("after:  across %.3f deg, about %.3f deg, translation %.2f mm, backlash %.3f deg\n",
              after.across_axis_deg, after.about_axis_deg, after.translation_m * 1e3, after.backlash_deg);
  std::printf("rms %.2f mm (nominal %.2f mm), planes %zu, points %zu\n", cal->rms_after_m * 1e3,
              cal->rms_before_m * 1e3, cal->planes, cal->points);
  for (const auto& h : cal->held) std::printf("held: %s\n", h.c_str());
  EXPECT_LT(after.across_axis_deg, 0.05);
  EXPECT_LT(std::abs(after.about_axis_deg), 0.03);
  EXPECT_LT(std::abs(after.backlash_deg), 0.03);
  // The translation across the axis, component by component: within 2 mm where estimated;
  // where the sweeps leave it weak (a +-15 degree nod barely moves the laser's origin), held
  // and said so.
  for (const auto& p : cal->parameters) {
    if (p.name.rfind("mount_translation_", 0) != 0) continue;
    const Eigen::Vector3d dir = p.name == "mount_translation_u" ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    const double err = std::abs(after.translation.dot(dir));
    std::printf("%s: %s, error %.2f mm\n", p.name.c_str(), p.estimated ? "estimated" : "held", err * 1e3);
    if (p.estimated) {
      EXPECT_LT(err, 0.002) << p.name;
    } else {
      bool said = false;
      for (const auto& h : cal->held) said = said || h.find("mount translation") != std::string::npos;
      EXPECT_TRUE(said);
    }
  }
  // Sweeps as flat with the estimate as with the truth (within 10 %).
  const double flat_truth = planarity_rms(d.beams, d.truth_poses, truth);
  const double flat_est = planarity_rms(d.beams, cal->T_world_base, cal->rig);
  const double flat_nominal = planarity_rms(d.beams, d.guess_poses, nominal_rig());
  std::printf("planarity: truth %.2f mm, estimate %.2f mm, nominal %.2f mm\n", flat_truth * 1e3,
              flat_est * 1e3, flat_nominal * 1e3);
  EXPECT_LT(flat_est, 1.1 * flat_truth);
  EXPECT_GT(flat_nominal, 1.1 * flat_truth);
}

TEST(RigCalibration, NominalRigStaysNominal) {
  const Data d = make_data(nominal_rig(), 6);
  RigCalibrationOptions o;
  o.points_per_patch = 1000;  // fewer than the default: this test needs no fine figures
  auto cal = calibrate_rig(d.beams, d.guess_poses, nominal_rig(), o);
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  const RigDifference diff = observable_difference(cal->rig, nominal_rig());
  EXPECT_LT(diff.across_axis_deg, 0.05);
  EXPECT_LT(std::abs(diff.about_axis_deg), 0.03);
  EXPECT_LT(diff.translation_m, 0.002);
  EXPECT_LT(std::abs(diff.backlash_deg), 0.03);
}

TEST(RigCalibration, OneDirectionHoldsTheBacklash) {
  const Rig truth = true_rig();
  Data d = make_data(truth, 8);
  // Keep the up sweeps only.
  Data up;
  for (std::size_t k = 0; k < d.beams.size(); k += 2) {
    up.beams.push_back(d.beams[k]);
    up.guess_poses.push_back(d.guess_poses[k]);
  }
  RigCalibrationOptions o;
  o.points_per_patch = 1000;
  auto cal = calibrate_rig(up.beams, up.guess_poses, nominal_rig(), o);
  ASSERT_TRUE(cal.has_value()) << cal.error().message;
  bool said = false;
  for (const auto& h : cal->held) said = said || h.rfind("backlash", 0) == 0;
  EXPECT_TRUE(said);
  EXPECT_EQ(cal->rig.backlash_rad, 0.0);
}

TEST(RigCalibration, RefusesWithoutTiltMotion) {
  Data d = make_data(true_rig(), 4);
  for (auto& b : d.beams) std::fill(b.reported_rad.begin(), b.reported_rad.end(), 0.1f);
  auto cal = calibrate_rig(d.beams, d.guess_poses, nominal_rig());
  ASSERT_FALSE(cal.has_value());
  EXPECT_NE(cal.error().message.find("no motion of the tilt"), std::string::npos) << cal.error().message;
}

TEST(RigCalibration, RefusesPlanesInTooFewDirections) {
  // A floor and a ceiling, nothing else: every normal is vertical.
  Room room;
  room.walls.resize(2);
  room.box_lo = room.box_hi = Eigen::Vector3d(100, 100, 100);
  std::mt19937 rng(3);
  std::vector<RigSweepBeams> beams;
  std::vector<Isometry> poses;
  for (int k = 0; k < 4; ++k) {
    poses.push_back(planar(0.5 * k, 0.2 * k, 10.0 * k));
    beams.push_back(cast_sweep(room, true_rig(), poses.back(), k, 0.01, rng));
  }
  auto cal = calibrate_rig(beams, poses, nominal_rig());
  ASSERT_FALSE(cal.has_value());
  const std::string& m = cal.error().message;
  EXPECT_TRUE(m.find("too few directions") != std::string::npos || m.find("too few planes") != std::string::npos) << m;
}

TEST(RigCalibration, RigTomlRoundTrips) {
  const Rig truth = true_rig();
  const std::string text = rig_toml(truth, "test");
  EXPECT_NE(text.find("[rig]"), std::string::npos);
  EXPECT_NE(text.find("encoder_offset_deg = 0.25"), std::string::npos) << text;
  EXPECT_NE(text.find("backlash_deg = 0.1"), std::string::npos) << text;
  // What every --rig option reads back.
  const std::string path = (::lasercam::test::scratch_dir("rig-roundtrip") / "rig.toml").string();
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
  auto back = load_rig(path);
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_TRUE(back->T_arm_laser.isApprox(truth.T_arm_laser, 1e-8));
  EXPECT_NEAR(back->encoder_offset_rad, truth.encoder_offset_rad, 1e-9);
  EXPECT_NEAR(back->backlash_rad, truth.backlash_rad, 1e-9);
}

TEST(RigCalibration, ObservableDifferenceSeesTheOffsetAsPitch) {
  // A mount pitched by 0.3 degree about the tilt axis and an encoder offset of 0.3 degree the
  // other way cancel: the data cannot tell them from the nominal rig.
  Rig a = nominal_rig();
  a.T_arm_laser = make_transform_rpy(0, 0, 0, Eigen::Vector3d::Zero()) *
                  a.T_base_arm(deg_to_rad(0.3)) * a.T_arm_laser;
  a.encoder_offset_rad = deg_to_rad(0.3);
  const RigDifference d = observable_difference(a, nominal_rig());
  EXPECT_NEAR(d.about_axis_deg, 0.0, 1e-9);
  EXPECT_NEAR(d.across_axis_deg, 0.0, 1e-9);
  EXPECT_NEAR(d.translation_m, 0.0, 1e-12);
}

}  // namespace
}  // namespace lasercam::ws

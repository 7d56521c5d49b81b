#include "lasercam/transform.hpp"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

namespace lasercam {
namespace {

TEST(Transform, ComposesByFrameNames) {
  const Isometry T_arm_laser = make_transform_rpy(0, 0, 0, Eigen::Vector3d(0, 0, 0.1));
  const Isometry T_base_arm = tilt_transform(Eigen::Vector3d::UnitY(), deg_to_rad(90));
  const Eigen::Vector3d p_laser(1, 0, 0);
  const Eigen::Vector3d p_base = T_base_arm * T_arm_laser * p_laser;
  // Rotating (1, 0, 0.1) by +90 degrees about y gives (0.1, 0, -1).
  EXPECT_NEAR(p_base.x(), 0.1, 1e-12);
  EXPECT_NEAR(p_base.y(), 0.0, 1e-12);
  EXPECT_NEAR(p_base.z(), -1.0, 1e-12);
}

TEST(Transform, RowMajorRoundTripAndRigidity) {
  const Isometry T = make_transform_rpy(0.1, -0.2, 0.3, Eigen::Vector3d(1, 2, 3));
  const auto m = transform_to_row_major(T);
  EXPECT_EQ(m[3], 1.0);
  EXPECT_EQ(m[7], 2.0);
  const Isometry back = transform_from_row_major(m.data());
  EXPECT_TRUE(back.isApprox(T));
  EXPECT_TRUE(is_rigid(back.matrix()));
  Eigen::Matrix4d scaled = T.matrix();
  scaled.topLeftCorner<3, 3>() *= 1.1;
  EXPECT_FALSE(is_rigid(scaled));
}

TEST(Transform, ErrorsBetweenTransforms) {
  const Isometry A = Isometry::Identity();
  const Isometry B = make_transform_rpy(0, 0, deg_to_rad(2), Eigen::Vector3d(0.03, 0.04, 0));
  EXPECT_NEAR(rad_to_deg(rotation_angle_between(A, B)), 2.0, 1e-9);
  EXPECT_NEAR(translation_between(A, B), 0.05, 1e-12);
}

}  // namespace
}  // namespace lasercam

#include "lasercam/rig.hpp"

namespace lasercam {
namespace {

TEST(ScanGeometry, VariantsAndInterlacedTiming) {
  auto g = scan_geometry(180, 50);
  ASSERT_TRUE(g);
  EXPECT_EQ(g->nbeams, 361);
  EXPECT_EQ(g->interlace, 2);
  EXPECT_NEAR(rad_to_deg(g->angle_rad(0)), -90.0, 1e-12);
  EXPECT_NEAR(rad_to_deg(g->angle_rad(360)), 90.0, 1e-9);
  // Beam 1 is swept one revolution after beam 0, beam 2 one degree of mirror later.
  EXPECT_NEAR(g->beam_time_s(1), kSickRevolutionS, 1e-12);
  EXPECT_NEAR(g->beam_time_s(2), kSickRevolutionS / 360.0, 1e-12);
  EXPECT_NEAR(g->duration_s(), kSickRevolutionS + 179 * kSickRevolutionS / 360.0, 1e-12);
  EXPECT_NEAR(g->scan_period_s(), 2.0 / 75.0, 1e-12);

  auto fine = scan_geometry(100, 25);
  ASSERT_TRUE(fine);
  EXPECT_EQ(fine->nbeams, 401);
  EXPECT_EQ(fine->interlace, 4);
  auto coarse = scan_geometry(180, 100);
  ASSERT_TRUE(coarse);
  EXPECT_EQ(coarse->nbeams, 181);
  EXPECT_NEAR(coarse->duration_s(), 180 * kSickRevolutionS / 360.0, 1e-12);

  EXPECT_FALSE(scan_geometry(180, 25));
  EXPECT_FALSE(scan_geometry(90, 50));
}

TEST(Rig, ParsesAndChecks) {
  auto rig = config::load_string<Rig>(
      "[rig]\nT_arm_laser = { translation = [0, 0, 0.12] }\ntilt_axis = [0, 2, 0]\n"
      "tilt_min_deg = -30\ntilt_max_deg = 20\n",
      "rig.toml", [](config::Table& root) {
        auto t = root.table("rig");
        return parse_rig(t);
      });
  ASSERT_TRUE(rig) << rig.error().to_string();
  EXPECT_NEAR(rig->tilt_axis.y(), 1.0, 1e-12);
  EXPECT_NEAR(rad_to_deg(rig->tilt_min_rad), -30.0, 1e-9);
  auto g = scan_geometry(rig->fov_deg, rig->resolution_cdeg).value();
  const Eigen::Vector3d p = rig->arm_point(g, 180, 2.0);  // centre beam: straight ahead
  EXPECT_NEAR(p.x(), 2.0, 1e-9);
  EXPECT_NEAR(p.z(), 0.12, 1e-12);

  auto bad = config::load_string<Rig>("[rig]\nfov_deg = 180\nresolution_cdeg = 25\n", "rig.toml",
                                       [](config::Table& root) {
                                         auto t = root.table("rig");
                                         return parse_rig(t);
                                       });
  ASSERT_FALSE(bad);
  EXPECT_EQ(bad.error().key, "rig.resolution_cdeg");
  EXPECT_EQ(bad.error().line, 3);
}

// Fuzzer reproducer (tests/fuzz_config/corpus/rig/regress-tilt-axis-inf.toml, docs/fuzzing.md):
// an infinite tilt_axis entry was accepted and normalised to NaN.
TEST(Rig, NonFiniteOrHugeValuesAreCheckedBeforeNormalising) {
  auto parse = [](const std::string& text) {
    return config::load_string<Rig>(text, "rig.toml", [](config::Table& root) {
      auto t = root.table("rig");
      return parse_rig(t);
    });
  };
  auto inf = parse("[rig]\ntilt_axis = [0.0, 1.0, -inf]\n");
  ASSERT_FALSE(inf);
  EXPECT_EQ(inf.error().key, "rig.tilt_axis");
  EXPECT_EQ(inf.error().line, 2);
  EXPECT_NE(inf.error().message.find("must be finite"), std::string::npos) << inf.error().to_string();
  auto limit = parse("[rig]\ntilt_max_deg = inf\n");
  ASSERT_FALSE(limit);
  EXPECT_EQ(limit.error().key, "rig.tilt_max_deg");
  auto huge = parse("[rig]\ntilt_axis = [0, 1e300, 1e300]\n");
  ASSERT_TRUE(huge) << huge.error().to_string();
  EXPECT_NEAR(huge->tilt_axis.norm(), 1.0, 1e-12);
  EXPECT_NEAR(huge->tilt_axis.y(), std::sqrt(0.5), 1e-12);
  auto zero = parse("[rig]\ntilt_axis = [0, 0, 0]\n");
  ASSERT_FALSE(zero);
  EXPECT_NE(zero.error().message.find("must not be zero"), std::string::npos) << zero.error().to_string();
}

}  // namespace
}  // namespace lasercam

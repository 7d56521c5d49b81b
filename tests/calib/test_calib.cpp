// The calibration methods on synthetic scenes with known T_camera_arm (synthetic.hpp).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/image_io.hpp"
#include "doc_row.hpp"
#include "synthetic.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws::calib {
namespace {

using synth::default_rig;

double rot_err_deg(const Isometry& a, const Isometry& b) { return rad_to_deg(rotation_angle_between(a, b)); }

std::vector<Capture> captures(const synth::Rig& rig, int n_captures, int n_discs, double zmin, double zmax,
                              std::uint32_t seed) {
  std::vector<Capture> out;
  for (int c = 0; c < n_captures; ++c) {
    const auto discs = synth::random_discs(rig, n_discs, zmin, zmax, seed + 17 * c);
    out.push_back(synth::make_capture(rig, discs, seed + 1000 + c));
  }
  return out;
}

// Distance from p to the nearest blob centroid.
double nearest(const std::vector<Blob>& blobs, const Eigen::Vector2d& p) {
  double best = 1e9;
  for (const Blob& b : blobs) best = std::min(best, (b.centroid - p).norm());
  return best;
}

TEST(Segmentation, CameraBlobsAtTheDiscs) {
  const auto rig = default_rig();
  const auto discs = synth::random_discs(rig, 8, 2.0, 6.0, 11);
  ASSERT_EQ(discs.size(), 8u);
  const RgbImage img = synth::render_image(rig, discs, {}, 3);
  const auto blobs = segment_colour(img, {}, {});
  ASSERT_EQ(blobs.size(), 8u);  // the brown box and the white patch are not targets
  for (const synth::Disc& d : discs) {
    const auto p = project(rig.camera, rig.T_camera_arm, d.centre);
    ASSERT_TRUE(p);
    EXPECT_LT(nearest(blobs, *p), 1.0);
  }
}

TEST(Segmentation, ReflectorsAtTheDiscs) {
  const auto rig = default_rig();
  const auto discs = synth::random_discs(rig, 8, 2.0, 6.0, 12);
  const Cloud c = synth::render_sweep(discs, {}, 5);
  const auto refl = find_reflectors(c, {});
  ASSERT_EQ(refl.size(), 8u);
  for (const auto& d : discs) {
    double best = 1e9;
    for (const Reflector& r : refl) best = std::min(best, (r.centroid - d.centre).norm());
    EXPECT_LT(best, 0.015);
  }
}

TEST(Segmentation, VirtualImageShowsTheReflectors) {
  const auto rig = default_rig();
  const auto discs = synth::random_discs(rig, 6, 2.0, 5.0, 13);
  const Cloud c = synth::render_sweep(discs, {}, 6);
  const VirtualImage vi = render_virtual_image(c, {});
  EXPECT_NEAR(vi.model.focal_px, 114.6, 0.1);  // 0.5 deg per pixel
  const auto blobs = segment_grey(vi.grey, 60, {1, 2, 3.0, 0.05});
  ASSERT_EQ(blobs.size(), 6u);
  for (const auto& d : discs) {
    const auto uv = vi.project(d.centre);
    ASSERT_TRUE(uv);
    EXPECT_LT(nearest(blobs, *uv), 1.5);  // pixels of 0.5 deg
  }
}

TEST(Homography, RecoversAKnownMap) {
  Eigen::Matrix3d H;
  H << 4.2, 0.1, 30, -0.05, 4.5, -12, 1e-4, -2e-4, 1;
  std::vector<Eigen::Vector2d> s{{10, 10}, {200, 15}, {190, 140}, {20, 150}, {100, 80}, {60, 30}};
  std::vector<Eigen::Vector2d> d;
  for (const auto& p : s) d.push_back(apply_homography(H, p));
  auto r = fit_homography(s, d);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->isApprox(H, 1e-8)) << *r;
}

TEST(Homography, RefusesDegenerateLayouts) {
  const std::vector<Eigen::Vector2d> line{{0, 0}, {10, 1}, {20, 2}, {30, 3}, {40, 4}};
  auto r = fit_homography(line, line);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("on one line"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("no three on one line"), std::string::npos);
  const std::vector<Eigen::Vector2d> three{{0, 0}, {50, 0}, {100, 0.5}, {40, 80}};
  r = fit_homography(three, three);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("three of the four"), std::string::npos) << r.error().message;
  const std::vector<Eigen::Vector2d> few{{0, 0}, {50, 0}, {40, 80}};
  r = fit_homography(few, few);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("at least 4"), std::string::npos) << r.error().message;
}

// The figures of docs/calibration.md (synthetic rows).
test::DocRow print_row(const char* name, const Solution& s, const synth::Rig& rig) {
  return test::print_row(name, s.calibration, rig.T_camera_arm);
}

TEST(Pnp, ThreeCapturesMeetTheTargets) {
  const auto rig = default_rig();
  const auto caps = captures(rig, 3, 8, 2.0, 6.0, 100);
  const Solution s = calibrate_pnp(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  const char* row = "synthetic, 3 captures x 8 targets, 2-6 m";
  test::expect_published(print_row(row, s, rig), {24, 0.23, 0.007, 0.47, 0.55}, row);
  EXPECT_EQ(s.calibration.n_correspondences, 24);
  EXPECT_LT(translation_between(s.calibration.T_camera_arm, rig.T_camera_arm), 0.01);
  EXPECT_LT(rot_err_deg(s.calibration.T_camera_arm, rig.T_camera_arm), 0.2);
  EXPECT_LE(s.calibration.heldout_rms_px, 1.0);
  EXPECT_GT(s.calibration.heldout_rms_px, 0.0);
  for (const Residual& r : s.residuals) EXPECT_GE(r.heldout_px, 0.0);
  EXPECT_EQ(s.heldout.n, 24);  // every target found again by its fold
  EXPECT_EQ(s.heldout.outliers, 0);
}

// ThreeCapturesMeetTheTargets' captures with capture 1's disc 0 seen 7 px off by the laser
// (its reflective points shifted sideways at its depth, f = 520 px), as a target partly
// hidden from the laser would be.
std::vector<Capture> captures_with_one_target_off(const synth::Rig& rig) {
  auto caps = captures(rig, 3, 8, 2.0, 6.0, 100);
  const auto discs = synth::random_discs(rig, 8, 2.0, 6.0, 100 + 17 * 1);  // capture 1's
  const Eigen::Vector3d c = discs[0].centre;
  const float shift = static_cast<float>(7.0 * c.x() / 520.0);
  Cloud& cloud = caps[1].cloud_arm;
  int moved = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.intensity[i] < 1.0f || (cloud.xyz[i].cast<double>() - c).norm() > 0.3) continue;
    cloud.xyz[i].y() += shift;
    ++moved;
  }
  EXPECT_GT(moved, 4);
  return caps;
}

// A target whose laser centroid is off (partly hidden from the laser) in one capture: the
// full fit rejects it as an outlier. The fold that holds that capture out is fitted on the
// other captures alone and never sees the full fit's decision: it must predict the target,
// find it about 7 px off, and reject it by its own rule. Before, the folds reused the
// all-data rejection and pose, and the target was never held out at all (23 held out, none
// rejected).
TEST(Pnp, HeldOutFoldsDoTheirOwnRejection) {
  const auto rig = default_rig();
  const auto caps = captures_with_one_target_off(rig);
  const Solution s = calibrate_pnp(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  print_row("synthetic, 3 captures x 8 targets, one laser centroid 7 px off", s, rig);
  std::printf("held out %d, %d beyond their fold's rule, %.3f px over all\n", s.heldout.n,
              s.heldout.outliers, s.heldout.all_rms_px);
  bool rejected = false;
  for (const auto& w : s.warnings) {
    rejected |= w.find("rejected as an outlier") != std::string::npos && w.find(caps[1].label) == 0;
  }
  EXPECT_TRUE(rejected) << "the full fit kept the shifted target";
  EXPECT_EQ(s.calibration.n_correspondences, 23);
  EXPECT_LT(translation_between(s.calibration.T_camera_arm, rig.T_camera_arm), 0.01);
  // All 24 targets held out; the shifted one, more than 6 px off, beyond its fold's rule:
  // the RMS over all is above 6 / sqrt(24) = 1.22 px, and the held-out error without it
  // lower (1.02 px here: the shifted target still weighs on the two folds that keep its
  // capture, 0.55 px without it in ThreeCapturesMeetTheTargets).
  EXPECT_EQ(s.heldout.n, 24);
  EXPECT_EQ(s.heldout.outliers, 1);
  EXPECT_GT(s.heldout.all_rms_px, 1.22);
  EXPECT_LT(s.calibration.heldout_rms_px, s.heldout.all_rms_px);
}

TEST(Pnp, OneCaptureWarns) {
  const auto rig = default_rig();
  const auto caps = captures(rig, 1, 8, 2.0, 6.0, 200);
  const Solution s = calibrate_pnp(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  bool warned = false;
  for (const auto& w : s.warnings) warned |= w.find("one capture only") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_GT(s.calibration.heldout_rms_px, 0.0);  // leave-one-target-out
}

TEST(HomographyMethod, ParallaxOnDepthVariation) {
  const auto rig = default_rig();
  const auto caps = captures(rig, 3, 8, 2.0, 6.0, 100);
  const Solution s = calibrate_homography(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  const char* row = "synthetic, 3 captures x 8 targets, 2-6 m";
  test::expect_published(print_row(row, s, rig), {24, 10.63, 1.735, 4.03, 4.69}, row);
  EXPECT_EQ(s.calibration.n_correspondences, 24);
  // Held out by capture, each fold's pairs picked by the full method's fit on the two
  // captures it keeps: all 24 targets found again.
  EXPECT_EQ(s.heldout.n, 24);
  for (const Residual& r : s.residuals) EXPECT_GE(r.heldout_px, 0.0);
  // The map is fitted; its error is the parallax of a 10 cm baseline over 2-6 m, well above
  // the full method's.
  EXPECT_GT(s.calibration.heldout_rms_px, 2.0);
  EXPECT_LT(s.calibration.heldout_rms_px, 40.0);
  EXPECT_LT(rot_err_deg(s.calibration.T_camera_arm, rig.T_camera_arm), 3.0);
  ASSERT_TRUE(s.calibration.homography);
  EXPECT_NEAR(s.calibration.homography->focal_px, 114.6, 0.1);
}

// The homography takes its pairs from the full method's fit, whose outlier rejection drops
// the shifted target. Each held-out fold picks its pairs again with the full method's fit on
// the captures it keeps, and the held-out capture's by that fit's pose: the shifted target is
// held out too (24, not the 23 pairs), and nothing the all-data fit decided enters a fold.
// Before, the held-out targets were the all-data pairs, each left out of the DLT alone.
TEST(HomographyMethod, HeldOutFoldsPickTheirOwnPairs) {
  const auto rig = default_rig();
  const auto caps = captures_with_one_target_off(rig);
  const Solution s = calibrate_homography(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  print_row("synthetic, 3 captures x 8 targets, one laser centroid 7 px off", s, rig);
  std::printf("held out %d, %.3f px\n", s.heldout.n, s.heldout.all_rms_px);
  EXPECT_EQ(s.calibration.n_correspondences, 23);
  EXPECT_EQ(s.heldout.n, 24);
  EXPECT_EQ(s.heldout.outliers, 0);  // no outlier rule: every held-out target counts
  EXPECT_DOUBLE_EQ(s.heldout.all_rms_px, s.calibration.heldout_rms_px);
  for (const Residual& r : s.residuals) EXPECT_GE(r.heldout_px, 0.0);
}

// One capture: each target is held out, its fold's pairs picked by the full method's fit
// without that target.
TEST(HomographyMethod, OneCaptureHoldsOutEachTarget) {
  const auto rig = default_rig();
  const auto caps = captures(rig, 1, 8, 2.0, 6.0, 200);
  const Solution s = calibrate_homography(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  print_row("synthetic, 1 capture x 8 targets, 2-6 m", s, rig);
  EXPECT_EQ(s.heldout.n, s.calibration.n_correspondences);
  EXPECT_GE(s.heldout.n, 7);
  EXPECT_GT(s.calibration.heldout_rms_px, s.calibration.rms_px);
  for (const Residual& r : s.residuals) EXPECT_GE(r.heldout_px, 0.0);
}

TEST(HomographyMethod, ExactOnOnePlaneFarAway) {
  const auto rig = default_rig();
  std::vector<Capture> caps;
  for (int c = 0; c < 3; ++c) {
    // All targets at 7 m on (nearly) one plane: parallax differences are small.
    auto discs = synth::random_discs(rig, 8, 7.0, 7.0, 300 + c, 0.15);
    synth::SweepParams sp;
    sp.wall_x_m = 9.0;
    caps.push_back(synth::make_capture(rig, discs, 400 + c, sp));
  }
  const Solution s = calibrate_homography(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  const char* row = "synthetic, 3 captures x 8 targets, all at 7 m";
  test::expect_published(print_row(row, s, rig), {24, 10.63, 0.229, 1.77, 2.97}, row);
  // No parallax left: what remains is the laser's sampling (0.5 deg beams, 6 cm apart at 7 m;
  // one virtual pixel is 4.5 camera pixels).
  EXPECT_LT(s.calibration.heldout_rms_px, 3.0);
  EXPECT_LT(rot_err_deg(s.calibration.T_camera_arm, rig.T_camera_arm), 0.5);
}

// Failure cases: the kind, the message, and what was found still reported.
TEST(Failures, NoTargets) {
  const auto rig = default_rig();
  std::vector<Capture> caps{synth::make_capture(rig, {}, 1)};
  for (const Solution& s : {calibrate_pnp(caps, rig.camera), calibrate_homography(caps, rig.camera)}) {
    EXPECT_EQ(s.failure, Failure::kNoTargets) << s.method;
    EXPECT_NE(s.error.find("no targets found"), std::string::npos) << s.error;
    EXPECT_EQ(s.captures.size(), 1u);
  }
}

TEST(Failures, FewerThanFourMatched) {
  const auto rig = default_rig();
  std::vector<Capture> caps{synth::make_capture(rig, synth::random_discs(rig, 3, 2.0, 5.0, 9), 2)};
  for (const Solution& s : {calibrate_pnp(caps, rig.camera), calibrate_homography(caps, rig.camera)}) {
    EXPECT_EQ(s.failure, Failure::kTooFewMatched) << s.method << ": " << s.error;
    EXPECT_NE(s.error.find("at least 4"), std::string::npos) << s.error;
    EXPECT_EQ(s.captures[0].blobs.size(), 3u);
    EXPECT_EQ(s.captures[0].reflectors.size(), 3u);
  }
}

TEST(Failures, Collinear) {
  const auto rig = default_rig();
  std::vector<Eigen::Vector2d> px;
  std::vector<double> z;
  for (int i = 0; i < 6; ++i) {
    px.emplace_back(80 + 95 * i, 240);
    z.push_back(4.0);
  }
  // On one line in 3D (same depth, one image row up to the small misalignment).
  std::vector<Capture> caps{synth::make_capture(rig, synth::discs_at_pixels(rig, px, z), 3)};
  for (const Solution& s : {calibrate_pnp(caps, rig.camera), calibrate_homography(caps, rig.camera)}) {
    EXPECT_EQ(s.failure, Failure::kDegenerate) << s.method << ": " << s.error;
    EXPECT_NE(s.error.find("one line"), std::string::npos) << s.error;
  }
}

TEST(Failures, ThreeOfFourCollinearHomography) {
  const auto rig = default_rig();
  const std::vector<Eigen::Vector2d> px{{100, 150}, {320, 152}, {540, 154}, {300, 380}};
  const std::vector<double> z{4, 4, 4, 4};
  std::vector<Capture> caps{synth::make_capture(rig, synth::discs_at_pixels(rig, px, z), 4)};
  const Solution s = calibrate_homography(caps, rig.camera);
  EXPECT_EQ(s.failure, Failure::kDegenerate) << s.error;
  EXPECT_NE(s.error.find("three of the four"), std::string::npos) << s.error;
}

TEST(Report, WritesImagesAndSummary) {
  const auto rig = default_rig();
  const auto caps = captures(rig, 2, 6, 2.0, 5.0, 500);
  const Solution s = calibrate_pnp(caps, rig.camera);
  ASSERT_TRUE(s.ok()) << s.error;
  const auto dir = ::lasercam::test::scratch_dir("calib-report");
  ASSERT_TRUE(write_files(dir.string(), report_files(s, caps)));
  for (const char* f : {"laser_0.png", "laser_1.png", "camera_0.png", "camera_1.png", "summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  std::ifstream in(dir / "summary.json");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("\"ok\": true"), std::string::npos);
  EXPECT_NE(ss.str().find("\"heldout_rms_px\""), std::string::npos);
  auto img = read_rgb((dir / "camera_0.png").string());
  ASSERT_TRUE(img);
  EXPECT_EQ(img->width, 640);
}

}  // namespace
}  // namespace lasercam::ws::calib

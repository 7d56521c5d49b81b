#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/report.hpp"
#include "lasercam/ws/trajectory.hpp"

#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {
namespace fs = std::filesystem;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

class ReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::lasercam::test::scratch_dir("report");  // each test its own: ctest runs them at once
    fs::create_directories(dir_ / "map");
    Cloud c;
    for (float x = 0; x < 4; x += 0.05f) {
      for (float y = 0; y < 3; y += 0.05f) {
        c.xyz.emplace_back(x, y, 0.0f);
        c.rgb.push_back({static_cast<std::uint8_t>(60 * x), 120, 200});
        c.weight.push_back(x < 3.5f ? 1.0f : Cloud::kNoColour);
      }
    }
    map_points_ = c.size();
    ASSERT_TRUE(write_cloud((dir_ / "map" / "map.pcd").string(), c));
    Trajectory est, truth;
    for (int i = 0; i < 4; ++i) {
      StampedPose p;
      p.t_s = 10.0 + i;
      p.T = make_transform_rpy(0, 0, deg_to_rad(5.0 * i), Eigen::Vector3d(i, 0.5 * i, 0));
      truth.push_back(p);
      if (i == 3) p.T.translation().x() += 0.04;  // the last pose 4 cm off
      est.push_back(p);
    }
    ASSERT_TRUE(write_tum((dir_ / "map" / "trajectory.tum").string(), est));
    ASSERT_TRUE(write_tum((dir_ / "poses.tum").string(), truth));

    Calibration truth_cal;
    truth_cal.camera.K << 500, 0, 320, 0, 500, 240, 0, 0, 1;
    truth_cal.camera.distortion = {0, 0, 0, 0, 0};
    truth_cal.camera.width = 640;
    truth_cal.camera.height = 480;
    truth_cal.T_camera_arm = make_transform_rpy(0.01, 0.02, 0.03, Eigen::Vector3d(0.1, 0, 0.05));
    truth_cal.method = CalibrationMethod::kTruth;
    Calibration est_cal = truth_cal;
    est_cal.method = CalibrationMethod::kPnp;
    est_cal.rms_px = 0.4;
    est_cal.heldout_rms_px = 0.6;
    est_cal.n_correspondences = 18;
    // Move the camera 5 mm along the arm's x axis.
    est_cal.T_camera_arm = est_cal.T_camera_arm * make_transform_rpy(0, 0, 0, {-0.005, 0, 0});
    ASSERT_TRUE(write_calibration(truth_cal, (dir_ / "rig.yaml").string()));
    ASSERT_TRUE(write_calibration(est_cal, (dir_ / "calib.yaml").string()));
    // A stand-in for libjs-three (the viewer's page is run in a browser by
    // test_viewer_browser.py; here only its files and its place on the page are checked).
    fs::create_directories(dir_ / "three" / "build");
    fs::create_directories(dir_ / "three" / "examples" / "js" / "controls");
    std::ofstream(dir_ / "three" / "build" / "three.min.js") << "var THREE = {};\n";
    std::ofstream(dir_ / "three" / "examples" / "js" / "controls" / "OrbitControls.js") << "//\n";
  }

  fs::path dir_;
  std::size_t map_points_ = 0;
};

TEST_F(ReportTest, ComputesFiguresAndWritesPageWithImages) {
  ReportInputs in;
  in.out_dir = (dir_ / "out").string();
  in.calib = (dir_ / "calib.yaml").string();
  in.calib_truth = (dir_ / "rig.yaml").string();
  in.map_dir = (dir_ / "map").string();
  in.poses_truth = (dir_ / "poses.tum").string();
  in.render_width = 320;
  in.render_height = 240;
  in.three_js_dir = (dir_ / "three").string();
  auto f = write_report(in);
  ASSERT_TRUE(f) << f.error().message;
  EXPECT_TRUE(f->notes.empty()) << f->notes.front();
  ASSERT_TRUE(f->calib_translation_error_m);
  EXPECT_NEAR(*f->calib_translation_error_m, 0.005, 1e-6);
  EXPECT_NEAR(*f->calib_rotation_error_deg, 0.0, 1e-6);
  ASSERT_TRUE(f->rpe_trans_max_m);
  EXPECT_NEAR(*f->rpe_trans_max_m, 0.04, 1e-4);
  EXPECT_EQ(*f->poses_matched, 4);
  EXPECT_EQ(*f->map_points, map_points_);
  EXPECT_LT(*f->map_coloured_points, *f->map_points);
  // Three map views and the trajectory plot, each on the page and on disk.
  ASSERT_EQ(f->images.size(), 4u);
  const std::string html = slurp(fs::path(in.out_dir) / "report.html");
  for (const auto& img : f->images) {
    EXPECT_TRUE(fs::exists(fs::path(in.out_dir) / img)) << img;
    EXPECT_NE(html.find("src=\"" + img + "\""), std::string::npos) << img;
  }
  EXPECT_NE(html.find("calibration translation error"), std::string::npos);
  EXPECT_NE(html.find("0.50 cm"), std::string::npos);
  EXPECT_NE(html.find("trajectory ATE"), std::string::npos);
  // The 3D viewer heads the map section, every point of this small map in it, with the
  // perspective render as its fallback.
  ASSERT_TRUE(f->viewer_points);
  EXPECT_EQ(*f->viewer_points, map_points_);
  EXPECT_EQ(*f->viewer_voxel_m, 0.0);
  EXPECT_NE(html.find("<script src=\"viewer/viewer.js\"></script>"), std::string::npos);
  EXPECT_TRUE(fs::exists(fs::path(in.out_dir) / "viewer" / "viewer_data.js"));
  EXPECT_LT(html.find("id=\"viewer\""), html.find("src=\"img/map_fused_0.png\""));
  EXPECT_NE(html.find("<img src=\"img/map_fused_1.png\" alt=\"the map, static render\">"),
            std::string::npos);
  EXPECT_NE(html.find("points in the 3D viewer"), std::string::npos);
  const std::string summary = summary_text(*f, in);
  EXPECT_NE(summary.find("0.50 cm"), std::string::npos) << summary;
}

TEST_F(ReportTest, MissingInputsAreNotedNotHidden) {
  ReportInputs in;
  in.out_dir = (dir_ / "out2").string();
  in.map_dir = (dir_ / "nothing-here").string();
  auto f = write_report(in);
  ASSERT_TRUE(f);
  ASSERT_FALSE(f->notes.empty());
  EXPECT_NE(f->notes.front().find("map.pcd"), std::string::npos) << f->notes.front();
  const std::string html = slurp(fs::path(in.out_dir) / "report.html");
  EXPECT_NE(html.find("class=\"note\""), std::string::npos);
}

}  // namespace
}  // namespace lasercam::ws

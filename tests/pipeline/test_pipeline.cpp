// What the demo must show, on this test run's own logs (scripts/process on the fixtures):
// the calibration and the trajectory against the simulator's truth, and a report whose every
// image loads in a real browser and whose screenshot shows the map.
//
// The issues' figures, asserted: calibration within 1 cm / 0.2 deg with held-out
// reprojection <= 1 px, registration within 2 cm / 0.3 deg for every pair (RMS and worst).
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>

#include <unistd.h>
#include <sstream>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::ws {
namespace {
namespace fs = std::filesystem;

// The issues' figures.
constexpr double kAimCalibCm = 1.0, kAimCalibDeg = 0.2, kAimHeldoutPx = 1.0;
constexpr double kAimPairCm = 2.0, kAimPairDeg = 0.3;

const fs::path kDir = PIPELINE_DIR;
const fs::path kE2e = E2E_DIR;

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// pipeline_outputs (tests/pipeline/run_process.sh) empties kDir first; when it skipped, kDir
// holds only SKIPPED with its reason, and these tests skip with it.
#define REQUIRE_OUTPUTS()                                                                   \
  do {                                                                                      \
    if (fs::exists(kDir / "SKIPPED")) {                                                     \
      GTEST_SKIP() << "pipeline_outputs skipped: " << slurp(kDir / "SKIPPED");              \
    }                                                                                       \
    if (!fs::exists(kDir / "report.html")) {                                                \
      GTEST_SKIP() << "no " << (kDir / "report.html") << ": pipeline_outputs did not run";  \
    }                                                                                       \
  } while (0)

// The camera's pose against the laser, (T_camera_arm T_arm_laser)^-1, each side with its own
// laser mount (calib.yaml records the rig it was made with): what colouring uses, and what
// the shipped robot's errors leave well defined. The camera's pose on the arm alone is also
// printed: it moves with the laser's mount error about the laser's z, which rig calibration
// holds (docs/rig-calibration.md).
struct CameraErrors {
  double laser_cm, laser_deg, arm_cm, arm_deg;
};
CameraErrors camera_errors(const Calibration& est, const Calibration& truth) {
  EXPECT_TRUE(est.T_arm_laser.has_value()) << "calib.yaml records no T_arm_laser";
  EXPECT_TRUE(truth.T_arm_laser.has_value()) << "the truth rig.yaml has no T_arm_laser";
  const Isometry La = est.T_arm_laser.value_or(Isometry::Identity());
  const Isometry Lb = truth.T_arm_laser.value_or(Isometry::Identity());
  const Isometry a = (est.T_camera_arm * La).inverse(), b = (truth.T_camera_arm * Lb).inverse();
  const Isometry c = est.T_camera_arm.inverse(), d = truth.T_camera_arm.inverse();
  return {100.0 * translation_between(a, b), rad_to_deg(rotation_angle_between(a, b)),
          100.0 * translation_between(c, d), rad_to_deg(rotation_angle_between(c, d))};
}

TEST(Pipeline, CalibrationMeetsTheFiguresAgainstTruth) {
  REQUIRE_OUTPUTS();
  auto est = read_calibration((kDir / "calib.yaml").string());
  ASSERT_TRUE(est) << est.error().message;
  auto truth = read_calibration((kE2e / "calibration-room" / "truth" / "rig.yaml").string());
  ASSERT_TRUE(truth) << truth.error().message;
  const CameraErrors e = camera_errors(*est, *truth);
  const double t_cm = e.laser_cm, r_deg = e.laser_deg;
  RecordProperty("calib_translation_cm", std::to_string(t_cm));
  RecordProperty("calib_rotation_deg", std::to_string(r_deg));
  RecordProperty("calib_arm_translation_cm", std::to_string(e.arm_cm));
  RecordProperty("calib_arm_rotation_deg", std::to_string(e.arm_deg));
  std::cout << "pipeline calibration (camera against the laser): " << t_cm << " cm (aim " << kAimCalibCm << "), "
            << r_deg << " deg (aim " << kAimCalibDeg << "), held-out " << est->heldout_rms_px << " px (aim "
            << kAimHeldoutPx << "); on the arm " << e.arm_cm << " cm, " << e.arm_deg << " deg\n";
  EXPECT_LE(t_cm, kAimCalibCm);
  EXPECT_LE(r_deg, kAimCalibDeg);
  EXPECT_LE(est->heldout_rms_px, kAimHeldoutPx);
  EXPECT_GE(est->n_correspondences, 4);
}

TEST(Pipeline, TrajectoryMeetsTheFiguresAgainstTruth) {
  REQUIRE_OUTPUTS();
  auto est = read_tum((kDir / "trajectory.tum").string());
  ASSERT_TRUE(est) << est.error().message;
  auto truth = read_tum((kE2e / "corridor-loop" / "truth" / "poses.tum").string());
  ASSERT_TRUE(truth) << truth.error().message;
  auto e = compare_trajectories(*est, *truth);
  ASSERT_TRUE(e) << e.error().message;
  EXPECT_GE(e->matched, 10);
  std::cout << "pipeline trajectory: " << e->matched << " poses, ATE " << 100 * e->ate_rmse_m
            << " cm, pairs RMS " << 100 * e->rpe_trans_rmse_m << " cm / " << e->rpe_rot_rmse_deg
            << " deg, worst " << 100 * e->rpe_trans_max_m << " cm / " << e->rpe_rot_max_deg
            << " deg (aim per pair " << kAimPairCm << " cm / " << kAimPairDeg << " deg)\n";
  EXPECT_LE(100 * e->rpe_trans_rmse_m, kAimPairCm);
  EXPECT_LE(e->rpe_rot_rmse_deg, kAimPairDeg);
  EXPECT_LE(100 * e->rpe_trans_max_m, kAimPairCm);
  EXPECT_LE(e->rpe_rot_max_deg, kAimPairDeg);
}

std::string chromium() {
  for (const char* p : {"/usr/bin/chromium", "/usr/bin/chromium-browser"}) {
    if (fs::exists(p)) return p;
  }
  return {};
}

TEST(Pipeline, ReportOpensInChromiumWithEveryImageAndTheMap) {
  REQUIRE_OUTPUTS();
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "chromium is not installed (scripts/setup installs it)";
  const fs::path tmp = fs::temp_directory_path() / ("lasercam-chromium-" + std::to_string(getpid()));
  fs::create_directories(tmp);
  const std::string flags =
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --virtual-time-budget=10000 --user-data-dir=" + (tmp / "profile").string();
  const std::string url = "file://" + (kDir / "report.html").string();
  const fs::path dom = tmp / "dom.html";
  const fs::path shot = kDir / "report-screenshot.png";
  ASSERT_EQ(std::system((browser + flags + " --dump-dom " + url + " > " + dom.string() +
                         " 2>/dev/null").c_str()),
            0);
  // 2400 px: the 3D viewer (a canvas of mostly background, about 600 px) sits above the
  // static renders, which a 1800 px window then no longer reaches.
  ASSERT_EQ(std::system((browser + flags + " --window-size=1200,2400 --screenshot=" +
                         shot.string() + " " + url + " >/dev/null 2>&1").c_str()),
            0);
  const std::string html = slurp(dom);
  // The load marker, data-images="LOADED/ON_PAGE".
  const std::size_t marker = html.find("data-images=\"");
  int loaded = -1, on_page = -1;
  ASSERT_TRUE(marker != std::string::npos &&
              std::sscanf(html.c_str() + marker, "data-images=\"%d/%d\"", &loaded, &on_page) == 2)
      << "the page's load marker is missing: the page did not finish loading";
  EXPECT_EQ(loaded, on_page) << "images loaded / on the page";
  EXPECT_GE(on_page, 8) << "calibration overlays, 6 map renders, trajectory";
  for (const char* figure : {"calibration translation error", "trajectory ATE",
                             "points in the map", "messages recorded"}) {
    EXPECT_NE(html.find(figure), std::string::npos) << figure;
  }

  // The screenshot shows the page with pictures: many non-white pixels, many colours.
  const cv::Mat img = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << shot;
  std::size_t ink = 0;
  std::set<int> colours;
  for (int y = 0; y < img.rows; y += 2) {
    for (int x = 0; x < img.cols; x += 2) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      if (p[0] < 235 || p[1] < 235 || p[2] < 235) ++ink;
      colours.insert((p[0] >> 4) << 8 | (p[1] >> 4) << 4 | (p[2] >> 4));
    }
  }
  const double ink_fraction = static_cast<double>(ink) / (img.rows * img.cols / 4.0);
  EXPECT_GT(ink_fraction, 0.10) << "the screenshot is mostly blank";
  // Text and tables alone give a few dozen quantised colours; the map renders give far more.
  EXPECT_GT(colours.size(), 100u) << "the screenshot has no picture in it";
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace lasercam::ws

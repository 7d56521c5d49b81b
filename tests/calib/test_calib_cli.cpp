// `lasercam calibrate` and `lasercam intrinsics` end to end: logs written with lcm::LogFile
// (the ws_core synthetic room, with retro-reflective stickers on its walls and camera images
// of them rendered at a known T_camera_arm), and chessboard frames rendered by lasercam-sim.
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/config.hpp"
#include "lasercam/ws/calib.hpp"
#include "doc_row.hpp"
#include "synthetic.hpp"
#include "synthetic_log.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws::calib {
namespace {

namespace fs = std::filesystem;

const std::string kLasercam = std::string(LASERCAM_BINARY_DIR) + "/workstation/lasercam";
const std::string kSim = std::string(LASERCAM_BINARY_DIR) + "/sim/lasercam-sim";

fs::path work_dir(const std::string& name) {
  static const fs::path root = ::lasercam::test::scratch_dir("calib-cli");
  const fs::path d = root / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Ran {
  int code = -1;
  std::string output;  // stdout and stderr
};

Ran run(const std::string& cmd) {
  Ran r;
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), static_cast<int>(buf.size()), p)) r.output += buf.data();
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// Stickers on the synthetic room's surfaces (base frame): the panel at x = 2.5 and the front
// wall at x = 5, where the panel does not hide them.
struct Sticker {
  Eigen::Vector3d centre;
  Eigen::Vector3d normal;  // towards the robot
  double radius;
};

std::vector<Sticker> spread_stickers() {
  const Eigen::Vector3d nx(-1, 0, 0);
  return {{{2.5, -0.45, 0.35}, nx, 0.08}, {{2.5, 0.25, -0.05}, nx, 0.08}, {{2.5, -0.15, 0.15}, nx, 0.08},
          {{5.0, 1.6, 0.7}, nx, 0.14},    {{5.0, -1.9, 0.5}, nx, 0.14},   {{5.0, 1.3, -0.35}, nx, 0.14},
          {{5.0, -1.5, -0.3}, nx, 0.14},  {{5.0, 1.05, 0.25}, nx, 0.14}};
}

synth::Rig log_rig() {
  synth::Rig r = synth::default_rig();
  // About 10 cm from the laser (make_rig: laser at (0.05, 0, 0.1) in the arm frame).
  const Eigen::Matrix3d R = r.T_camera_arm.linear();
  r.T_camera_arm = make_transform(R, -R * Eigen::Vector3d(0.07, -0.03, 0.19));
  return r;
}

// The ws_core synthetic log, its beams on the stickers made reflective, its images replaced by
// renders of the stickers.
std::string write_sticker_log(const fs::path& dir, const std::vector<Sticker>& stickers, const synth::Rig& cam,
                              int sweeps) {
  testing::SynthConfig cfg;
  cfg.rig = testing::make_rig();
  cfg.tilt_lo_rad = -0.3;
  cfg.tilt_hi_rad = 0.3;
  cfg.tilt_speed_rad_s = 0.1;
  cfg.sweeps = sweeps;
  cfg.range_noise_m = 0.01;
  cfg.seed = 5;
  testing::SynthLog L = testing::make_synthetic(cfg);
  const Rig& rig = cfg.rig;
  for (auto& s : L.scans) {
    for (int j = 0; j < s.nbeams; ++j) {
      const double bt = static_cast<double>(s.utime) +
                        1e6 * ((j % s.interlace) * static_cast<double>(s.revolution_s) +
                               (j / s.interlace) * static_cast<double>(s.beam_dt_s));
      const Isometry T = rig.T_base_arm(L.tilt_at(bt)) * rig.T_arm_laser;
      const double a = static_cast<double>(s.start_angle_rad) + j * static_cast<double>(s.angle_step_rad);
      const auto uj = static_cast<std::size_t>(j);
      const Eigen::Vector3d p = T * Eigen::Vector3d(s.range_m[uj] * std::cos(a), s.range_m[uj] * std::sin(a), 0.0);
      s.reflectivity[uj] = 0;
      for (const Sticker& st : stickers) {
        const Eigen::Vector3d d = p - st.centre;
        if (std::abs(d.dot(st.normal)) < 0.05 && (d - d.dot(st.normal) * st.normal).norm() <= st.radius) {
          s.reflectivity[uj] = 3;
        }
      }
    }
  }
  for (auto& im : L.images) {
    const Isometry T_arm_base = rig.T_base_arm(static_cast<double>(im.tilt_rad)).inverse();
    std::vector<synth::Disc> discs;
    for (const Sticker& st : stickers) {
      discs.push_back({T_arm_base * st.centre, T_arm_base.linear() * st.normal, st.radius});
    }
    synth::ImageParams ip;
    const RgbImage img = synth::render_image(cam, discs, ip, static_cast<std::uint32_t>(im.seq + 3));
    std::vector<std::uint8_t> jpeg;
    const cv::Mat rgb(img.height, img.width, CV_8UC3, const_cast<std::uint8_t*>(img.data.data()));
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    EXPECT_TRUE(cv::imencode(".jpg", bgr, jpeg, {cv::IMWRITE_JPEG_QUALITY, 92}));
    im.data = jpeg;
    im.pixelformat = 0x47504A4D;
    im.size = static_cast<std::int32_t>(im.data.size());
  }
  const std::string path = (dir / "calib.lcmlog").string();
  testing::write_log(L, path);
  return path;
}

std::string write_camera(const fs::path& dir, const synth::Rig& r) {
  const std::string p = (dir / "camera.yaml").string();
  EXPECT_TRUE(write_camera_model(r.camera, 0.1, p));
  return p;
}

bool have_binary(const std::string& p) { return fs::exists(p); }

TEST(CalibrateCli, PnpFromALog) {
  if (!have_binary(kLasercam)) GTEST_SKIP() << "lasercam not built: " << kLasercam;
  const auto dir = work_dir("pnp");
  const auto cam = log_rig();
  const std::string log = write_sticker_log(dir, spread_stickers(), cam, 3);
  const std::string camera = write_camera(dir, cam);
  const Ran r = run(kLasercam + " calibrate " + log + " --camera " + camera + " --out " + (dir / "calib.yaml").string() +
                    " --report " + (dir / "report").string());
  ASSERT_EQ(r.code, 0) << r.output;
  auto cal = read_calibration((dir / "calib.yaml").string());
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->method, ws::CalibrationMethod::kPnp);
  const double t_err = translation_between(cal->T_camera_arm, cam.T_camera_arm);
  const double r_err = rad_to_deg(rotation_angle_between(cal->T_camera_arm, cam.T_camera_arm));
  const char* row = "synthetic log (ws_core room + 8 stickers, 2.5 and 5 m), 3 captures";
  test::expect_published(test::print_row(row, *cal, cam.T_camera_arm), {23, 0.20, 0.022, 0.41, 0.46}, row);
  EXPECT_GE(cal->n_correspondences, 3 * 7);
  EXPECT_LT(t_err, 0.01);
  EXPECT_LT(r_err, 0.2);
  EXPECT_LE(cal->heldout_rms_px, 1.0);
  EXPECT_TRUE(fs::exists(dir / "report" / "summary.json"));
  EXPECT_TRUE(fs::exists(dir / "report" / "camera_0.png"));
  EXPECT_TRUE(fs::exists(dir / "report" / "laser_0.png"));

  const Ran h = run(kLasercam + " calibrate " + log + " --method homography --camera " + camera + " --out " +
                    (dir / "calib_h.yaml").string());
  ASSERT_EQ(h.code, 0) << h.output;
  auto ch = read_calibration((dir / "calib_h.yaml").string());
  ASSERT_TRUE(ch) << ch.error().message;
  ASSERT_TRUE(ch->homography);
  test::expect_published(test::print_row(row, *ch, cam.T_camera_arm), {23, 9.74, 0.989, 5.17, 5.88}, row);
  EXPECT_GT(ch->heldout_rms_px, cal->heldout_rms_px);
}

TEST(CalibrateCli, NeedsTheCameraForPnp) {
  if (!have_binary(kLasercam)) GTEST_SKIP() << "lasercam not built";
  const auto dir = work_dir("nocam");
  const std::string log = write_sticker_log(dir, spread_stickers(), log_rig(), 1);
  const Ran r = run(kLasercam + " calibrate " + log + " --out " + (dir / "c.yaml").string());
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("--camera camera.yaml"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("the log carries none"), std::string::npos) << r.output;
}

struct FailureCase {
  const char* name;
  std::vector<Sticker> stickers;
  const char* method;
  const char* message;
  const char* failure;
};

TEST(CalibrateCli, FailuresExitFiveAndStillReport) {
  if (!have_binary(kLasercam)) GTEST_SKIP() << "lasercam not built";
  const Eigen::Vector3d nx(-1, 0, 0);
  const std::vector<Sticker> three{{{2.5, -0.45, 0.35}, nx, 0.08}, {{5.0, 1.6, 0.7}, nx, 0.14}, {{5.0, -1.5, -0.3}, nx, 0.14}};
  std::vector<Sticker> row;
  for (int i = 0; i < 6; ++i) row.push_back({{5.0, -2.0 + 0.8 * i, 0.3}, nx, 0.14});
  const std::vector<FailureCase> cases{
      {"none", {}, "pnp", "no targets found", "no_targets"},
      {"three", three, "pnp", "at least 4 are needed", "too_few_matched"},
      {"three_h", three, "homography", "at least 4 are needed", "too_few_matched"},
      {"row", row, "pnp", "one line", "degenerate"},
      {"row_h", row, "homography", "one line", "degenerate"},
  };
  const auto cam = log_rig();
  for (const FailureCase& c : cases) {
    const auto dir = work_dir(c.name);
    const std::string log = write_sticker_log(dir, c.stickers, cam, 1);
    const Ran r = run(kLasercam + " calibrate " + log + " --method " + c.method + " --camera " + write_camera(dir, cam) +
                      " --out " + (dir / "c.yaml").string() + " --report " + (dir / "report").string());
    EXPECT_EQ(r.code, 5) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.message), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(dir / "c.yaml")) << c.name;
    std::ifstream in(dir / "report" / "summary.json");
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_NE(ss.str().find(std::string("\"failure\": \"") + c.failure + "\""), std::string::npos) << c.name << ss.str();
    EXPECT_TRUE(fs::exists(dir / "report" / "camera_0.png")) << c.name;
  }
}

// Intrinsics from the chessboard frames the simulator renders, against its rig.yaml.
TEST(IntrinsicsCli, RecoversTheSimulatorsCamera) {
  if (!have_binary(kLasercam) || !have_binary(kSim)) GTEST_SKIP() << "lasercam or lasercam-sim not built";
  const std::string scene = std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/chessboard.toml";
  if (!fs::exists(scene)) GTEST_SKIP() << "no " << scene;
  // The board's inner corners and square from the scene itself.
  auto doc = config::Document::parse_file(scene);
  ASSERT_TRUE(doc) << doc.error().to_string();
  auto boards = doc->root().tables("chessboard");
  ASSERT_FALSE(boards.empty());
  const auto cols = boards[0].integer("cols");
  const auto rows = boards[0].integer("rows");
  const double square = boards[0].number("square");
  const auto dir = work_dir("intrinsics");
  const Ran rr = run(kSim + " render --scene " + scene + " --out " + dir.string() + " --tilt -10 --tilt 0 --tilt 10");
  ASSERT_EQ(rr.code, 0) << rr.output;
  const Ran r = run(kLasercam + " intrinsics " + dir.string() + "/*.png --board " + std::to_string(cols) + "x" +
                    std::to_string(rows) + " --square " + std::to_string(square) + " --out " +
                    (dir / "camera.yaml").string());
  ASSERT_EQ(r.code, 0) << r.output;
  auto est = read_camera_model((dir / "camera.yaml").string());
  auto truth = read_camera_model((dir / "rig.yaml").string());
  ASSERT_TRUE(est) << est.error().message;
  ASSERT_TRUE(truth) << truth.error().message;
  const double efx = std::abs(est->K(0, 0) / truth->K(0, 0) - 1), efy = std::abs(est->K(1, 1) / truth->K(1, 1) - 1);
  const double ecx = std::abs(est->K(0, 2) / truth->K(0, 2) - 1), ecy = std::abs(est->K(1, 2) / truth->K(1, 2) - 1);
  std::printf("| intrinsics, lasercam-sim chessboard.toml | fx %.3f%% | fy %.3f%% | cx %.3f%% | cy %.3f%% |\n",
              100 * efx, 100 * efy, 100 * ecx, 100 * ecy);
  EXPECT_LT(efx, 0.005);
  EXPECT_LT(efy, 0.005);
  EXPECT_LT(ecx, 0.005);
  EXPECT_LT(ecy, 0.005);
  EXPECT_NE(r.output.find("images used"), std::string::npos);
}

TEST(IntrinsicsCli, BadBoardIsUsage) {
  if (!have_binary(kLasercam)) GTEST_SKIP() << "lasercam not built";
  const Ran r = run(kLasercam + " intrinsics x.png --board nine --square 0.05 --out /tmp/x.yaml");
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("COLSxROWS"), std::string::npos);
}

}  // namespace
}  // namespace lasercam::ws::calib

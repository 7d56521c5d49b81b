// `lasercam colorize LOG` and `lasercam map` colour a log's sweeps alike (ws::colour_sweep):
// the capture of a sweep is its place in the log, and a calibration for another image size
// is exit 3 naming the sweep and the calibration, in both commands.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "synthetic_log.hpp"

namespace lasercam::ws {
namespace {

struct Ran {
  int code = -1;
  std::string out;
};

Ran run(const std::string& dir, const std::string& args) {
  const std::string out = dir + "/output.txt";
  const int status =
      std::system((std::string(LASERCAM_TOOL) + " " + args + " > " + out + " 2>&1").c_str());
  Ran r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::stringstream ss;
  ss << std::ifstream(out).rdbuf();
  r.out = ss.str();
  return r;
}

// A pinhole camera along the arm's x axis for images of width x height.
std::string write_calibration_for(const std::string& path, int width, int height) {
  Calibration c;
  c.method = CalibrationMethod::kPnp;
  c.camera.width = width;
  c.camera.height = height;
  c.camera.K << 0.6 * width, 0, width / 2.0, 0, 0.6 * width, height / 2.0, 0, 0, 1;
  c.T_camera_arm.linear() = calib::R_virtual_arm();
  EXPECT_TRUE(write_calibration(c, path));
  return path;
}

struct Fixture {
  std::string dir, log, calib, small_calib;
};

// The synthetic room's two sweeps with real 640x480 JPEGs, their ids 40 and 41.
const Fixture& fixture() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = testing::scratch_dir(LASERCAM_BINARY_DIR, "session_cli");
    testing::SynthConfig cfg;
    cfg.rig = testing::make_rig();
    cfg.sweeps = 2;
    testing::SynthLog s = testing::make_synthetic(cfg);
    std::vector<std::uint8_t> jpeg;
    EXPECT_TRUE(cv::imencode(".jpg", cv::Mat(480, 640, CV_8UC3, cv::Scalar(40, 90, 200)), jpeg));
    for (auto& im : s.images) {
      im.data = jpeg;
      im.size = static_cast<std::int32_t>(jpeg.size());
      im.sweep_id += 40;
    }
    for (auto& m : s.scans)
      if (m.sweep_id >= 0) m.sweep_id += 40;
    for (auto& m : s.tilts)
      if (m.sweep_id >= 0) m.sweep_id += 40;
    for (auto& m : s.sweeps) m.sweep_id += 40;
    x.log = x.dir + "/room.lcmlog";
    testing::write_log(s, x.log);
    x.calib = write_calibration_for(x.dir + "/calib.yaml", 640, 480);
    x.small_calib = write_calibration_for(x.dir + "/calib-320.yaml", 320, 240);
    return x;
  }();
  return f;
}

std::set<int> captures_of_coloured(const std::string& cloud_path) {
  auto c = read_cloud(cloud_path);
  EXPECT_TRUE(c) << (c ? "" : c.error().message);
  std::set<int> out;
  if (!c) return out;
  EXPECT_TRUE(c->has_capture());
  for (std::size_t i = 0; i < c->size(); ++i)
    if (c->coloured(i)) out.insert(c->capture[i]);
  return out;
}

TEST(SessionCli, ColorizeAndMapNumberCapturesByTheSweepsPlace) {
  const Fixture& f = fixture();
  const Ran c =
      run(f.dir, "colorize " + f.log + " --calib " + f.calib + " --out " + f.dir + "/colorize");
  ASSERT_EQ(c.code, 0) << c.out;
  EXPECT_EQ(captures_of_coloured(f.dir + "/colorize/sweep_0040.pcd"), std::set<int>{0});
  EXPECT_EQ(captures_of_coloured(f.dir + "/colorize/sweep_0041.pcd"), std::set<int>{1});

  const Ran m = run(f.dir, "map -q " + f.log + " --calib " + f.calib + " --out " + f.dir + "/map");
  ASSERT_TRUE(m.code == 0 || m.code == 6) << m.out;  // 6: written, some poses flagged
  EXPECT_EQ(captures_of_coloured(f.dir + "/map/map_unfused.pcd"), (std::set<int>{0, 1}));
}

TEST(SessionCli, ACalibrationForAnotherImageSizeIsExit3InColorizeAndInMap) {
  const Fixture& f = fixture();
  const std::string why = "sweep 40: image is 640x480 but " + f.small_calib + " is for 320x240";
  const Ran c = run(f.dir, "colorize " + f.log + " --calib " + f.small_calib + " --out " + f.dir +
                               "/colorize-320");
  EXPECT_EQ(c.code, 3) << c.out;
  EXPECT_NE(c.out.find(why), std::string::npos) << c.out;
  const Ran m =
      run(f.dir, "map " + f.log + " --calib " + f.small_calib + " --out " + f.dir + "/map-320");
  EXPECT_EQ(m.code, 3) << m.out;
  EXPECT_NE(m.out.find(why), std::string::npos) << m.out;
}

}  // namespace
}  // namespace lasercam::ws

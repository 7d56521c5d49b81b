// The simulator renders chessboard frames from which OpenCV recovers its camera matrix
// (issue 6 asks `lasercam intrinsics` for 0.5%; this checks the frames allow it).
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "lasercam/sim/camera_render.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"

using namespace lasercam::sim;

TEST(Chessboard, RenderedFramesGiveTheCameraMatrix) {
  auto scene = load_scene(std::string(LASERCAM_SOURCE_DIR) + "/sim/scenes/chessboard.toml");
  ASSERT_TRUE(scene) << scene.error().message;
  const RayCaster rc(*scene);
  const CameraRenderer renderer(*scene, rc, 2);
  const cv::Size pattern(11, 8);
  std::vector<cv::Point3f> board;
  for (int r = 0; r < pattern.height; ++r) {
    for (int c = 0; c < pattern.width; ++c) board.emplace_back(c * 0.05f, r * 0.05f, 0.0f);
  }
  std::vector<std::vector<cv::Point3f>> obj;
  std::vector<std::vector<cv::Point2f>> img;
  int n = 0;
  for (std::size_t k = 0; k < scene->poses.size(); ++k) {
    for (double tilt : {-10.0, 0.0, 10.0}) {
      const auto& pose = scene->poses[k];
      const auto T = pose.T_world_base * scene->rig.T_base_arm(lasercam::deg_to_rad(tilt)) *
                     scene->camera.T_camera_arm.inverse();
      const RgbImage frame = renderer.render(T, pose.light, 100 + static_cast<std::uint64_t>(n++));
      cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
      cv::Mat grey;
      cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
      std::vector<cv::Point2f> corners;
      if (!cv::findChessboardCorners(grey, pattern, corners,
                                     cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
        continue;
      }
      cv::cornerSubPix(grey, corners, cv::Size(5, 5), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
      img.push_back(corners);
      obj.push_back(board);
    }
  }
  ASSERT_GE(img.size(), 10u) << "views with the whole board";
  cv::Mat K, D;
  std::vector<cv::Mat> rv, tv;
  const double rms = cv::calibrateCamera(obj, img, cv::Size(640, 480), K, D, rv, tv);
  const auto& c = scene->camera;
  EXPECT_LT(rms, 0.5);
  EXPECT_NEAR(K.at<double>(0, 0), c.fx, 0.005 * c.fx);
  EXPECT_NEAR(K.at<double>(1, 1), c.fy, 0.005 * c.fy);
  EXPECT_NEAR(K.at<double>(0, 2), c.cx, 0.01 * c.cx);
  EXPECT_NEAR(K.at<double>(1, 2), c.cy, 0.01 * c.cy);
  EXPECT_NEAR(D.at<double>(0, 0), c.distortion[0], 0.03);
  std::printf("views %zu rms %.3f px fx %.2f (%.2f) fy %.2f (%.2f) cx %.2f (%.2f) cy %.2f (%.2f) k1 %.4f (%.4f)\n",
              img.size(), rms, K.at<double>(0, 0), c.fx, K.at<double>(1, 1), c.fy, K.at<double>(0, 2), c.cx,
              K.at<double>(1, 2), c.cy, D.at<double>(0, 0), c.distortion[0]);
}

// The commands end to end on files: colorize a cloud with an image and a calibration file,
// then fuse it; PCL's readers get the colours back.
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "scene.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {

int run(const std::string& args) {
  const std::string cmd = std::string(LASERCAM_TOOL) + " " + args + " > /dev/null";
  return WEXITSTATUS(std::system(cmd.c_str()));
}

TEST(ColourCli, ColorizeThenFuse) {
  const auto dir = ::lasercam::test::scratch_dir("colour-cli");
  const test::WallBoxScene scene;
  const test::ScannedCloud sc = test::scan(scene, 25, 18, 0.5);
  const CameraModel cam = test::simple_camera(320, 240, 260.0);
  const Isometry T = test::camera_looking_forward({0.0, -0.3, 0.1});
  const RgbImage img = test::render(scene, cam, T);
  cv::Mat bgr(img.height, img.width, CV_8UC3);
  for (int y = 0; y < img.height; ++y) {
    for (int x = 0; x < img.width; ++x) {
      const std::uint8_t* p = img.data.data() + (static_cast<std::size_t>(y) * img.width + x) * 3;
      bgr.at<cv::Vec3b>(y, x) = cv::Vec3b(p[2], p[1], p[0]);
    }
  }
  const std::string image = (dir / "image.png").string();
  ASSERT_TRUE(cv::imwrite(image, bgr));
  Calibration cal;
  cal.camera = cam;
  cal.T_camera_arm = T;
  const std::string calib = (dir / "calib.yaml").string();
  ASSERT_TRUE(write_calibration(cal, calib).has_value());
  const std::string cloud = (dir / "sweep.pcd").string();
  ASSERT_TRUE(write_cloud(cloud, sc.cloud).has_value());

  const std::string coloured = (dir / "coloured.pcd").string();
  ASSERT_EQ(run("colorize --cloud " + cloud + " --image " + image + " --calib " + calib +
                " --capture 2 --out " + coloured), 0);
  pcl::PointCloud<pcl::PointXYZRGB> pc;
  ASSERT_EQ(pcl::io::loadPCDFile(coloured, pc), 0);
  ASSERT_EQ(pc.size(), sc.cloud.size());
  auto back = read_cloud(coloured);
  ASSERT_TRUE(back.has_value());
  std::size_t box_ok = 0, wall_ok = 0, uncoloured = 0;
  for (std::size_t i = 0; i < pc.size(); ++i) {
    if (!back->coloured(i)) {
      ++uncoloured;
      continue;
    }
    EXPECT_EQ(back->capture[i], 2);
    const Rgb want = scene.colour(sc.surface[i]);
    if (std::abs(pc[i].r - want.r) <= 2 && std::abs(pc[i].g - want.g) <= 2 && std::abs(pc[i].b - want.b) <= 2) {
      (sc.surface[i] == test::Surface::kBox ? box_ok : wall_ok) += 1;
    }
  }
  EXPECT_GT(box_ok, 300u);
  EXPECT_GT(wall_ok, 1000u);
  EXPECT_GT(uncoloured, 100u);  // the box's shadow and what the camera does not see

  const std::string fused = (dir / "fused.ply").string();
  ASSERT_EQ(run("fuse " + coloured + " --radius 0.1 --out " + fused), 0);
  pcl::PointCloud<pcl::PointXYZRGB> pf;
  ASSERT_EQ(pcl::io::loadPLYFile(fused, pf), 0);
  EXPECT_EQ(pf.size(), sc.cloud.size());
  const std::string voxels = (dir / "voxels.pcd").string();
  ASSERT_EQ(run("fuse " + coloured + " --radius 0.1 --voxel 0.2 --gain-compensation --out " + voxels), 0);
  pcl::PointCloud<pcl::PointXYZRGB> pv;
  ASSERT_EQ(pcl::io::loadPCDFile(voxels, pv), 0);
  EXPECT_GT(pv.size(), 10u);
  EXPECT_LT(pv.size(), sc.cloud.size() / 4);
  // Usage and input errors have their exit codes.
  EXPECT_EQ(run("fuse " + coloured + " --out " + fused + " 2>/dev/null"), 2);
  EXPECT_EQ(run("fuse " + cloud + " --radius 0.1 --out " + fused + " 2>/dev/null"), 3);
  EXPECT_EQ(run("colorize --calib " + calib + " --out x 2>/dev/null"), 2);
}

}  // namespace
}  // namespace lasercam::ws

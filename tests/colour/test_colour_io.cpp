// Coloured clouds written by lasercam come back with their colours through PCL's own readers.
#include <filesystem>

#include <gtest/gtest.h>

#include <pcl/io/pcd_io.h>
#include <pcl/io/ply_io.h>
#include <pcl/point_types.h>

#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/colour.hpp"
#include "scene.hpp"
#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {

Cloud coloured_scene() {
  const test::WallBoxScene scene;
  const test::ScannedCloud sc = test::scan(scene, 20, 15, 1.0);
  const CameraModel cam = test::simple_camera(320, 240, 250.0);
  const Isometry T = test::camera_looking_forward({0.0, -0.2, 0.1});
  const RgbImage img = test::render(scene, cam, T);
  Cloud c = colorize(sc.cloud, img.view(), cam, T).cloud;
  c.intensity.assign(c.size(), 1.0f);
  return c;
}

std::string temp_path(const std::string& name) {
  static const auto dir = ::lasercam::test::scratch_dir("colour-io");
  return (dir / name).string();
}

TEST(ColourIo, PclReadsBackTheColoursOfPcdAndPly) {
  const Cloud c = coloured_scene();
  std::size_t n_col = 0;
  for (std::size_t i = 0; i < c.size(); ++i) n_col += c.coloured(i) ? 1 : 0;
  ASSERT_GT(n_col, 100u);
  ASSERT_LT(n_col, c.size());  // some points are uncoloured: they must stay recognisable
  for (const std::string ext : {".pcd", ".ply"}) {
    const std::string path = temp_path("coloured" + ext);
    ASSERT_TRUE(write_cloud(path, c).has_value()) << path;
    pcl::PointCloud<pcl::PointXYZRGB> pc;
    const int rc = ext == ".pcd" ? pcl::io::loadPCDFile(path, pc) : pcl::io::loadPLYFile(path, pc);
    ASSERT_EQ(rc, 0) << path;
    ASSERT_EQ(pc.size(), c.size()) << path;
    for (std::size_t i = 0; i < c.size(); ++i) {
      ASSERT_NEAR(pc[i].x, c.xyz[i].x(), 1e-5) << path;
      if (!c.coloured(i)) continue;
      ASSERT_EQ(pc[i].r, c.rgb[i].r) << path << " point " << i;
      ASSERT_EQ(pc[i].g, c.rgb[i].g) << path;
      ASSERT_EQ(pc[i].b, c.rgb[i].b) << path;
    }
    // And lasercam's own reader keeps which points have no colour.
    const auto back = read_cloud(path);
    ASSERT_TRUE(back.has_value()) << back.error().message;
    ASSERT_EQ(back->size(), c.size());
    ASSERT_TRUE(back->has_colour());
    for (std::size_t i = 0; i < c.size(); ++i) ASSERT_EQ(back->coloured(i), c.coloured(i)) << i;
  }
}

}  // namespace
}  // namespace lasercam::ws

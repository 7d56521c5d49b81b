// The 3D viewer's C++ half: the voxel thinning against a brute-force oracle (std::set of
// cells), and the scene file decoded back to the cloud it came from.
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <cstdio>
#include <set>
#include <sstream>
#include <tuple>

#include <gtest/gtest.h>

#include "lasercam/ws/viewer.hpp"

#include "../scratch_dir.hpp"

namespace lasercam::ws {
namespace {
namespace fs = std::filesystem;

using Cell = std::tuple<long, long, long>;
Cell cell_of(const Eigen::Vector3f& p, double v) {
  return {std::lround(std::floor(p.x() / v)), std::lround(std::floor(p.y() / v)),
          std::lround(std::floor(p.z() / v))};
}
std::size_t cells(const Cloud& c, double v) {
  std::set<Cell> s;
  for (const auto& p : c.xyz) {
    if (p.allFinite()) s.insert(cell_of(p, v));
  }
  return s.size();
}

// A floor and two walls, 4 x 3 x 2 m, points scattered uniformly on them.
Cloud room(std::size_t n) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  Cloud c;
  for (std::size_t i = 0; i < n; ++i) {
    const float a = u(rng), b = u(rng);
    switch (i % 3) {
      case 0: c.xyz.emplace_back(4 * a, 3 * b, 0.0f); break;
      case 1: c.xyz.emplace_back(4 * a, 0.0f, 2 * b); break;
      default: c.xyz.emplace_back(0.0f, 3 * a, 2 * b); break;
    }
    c.rgb.push_back({static_cast<std::uint8_t>(i % 251), 7, static_cast<std::uint8_t>(i % 13)});
    c.weight.push_back(i % 5 == 0 ? Cloud::kNoColour : 1.0f);
    c.intensity.push_back(static_cast<float>(i % 4));
  }
  return c;
}

TEST(ViewerDecimation, SmallMapIsShownWholeLessNonFinitePoints) {
  Cloud c = room(1000);
  c.xyz[10] = Eigen::Vector3f(NAN, 0, 0);
  const auto d = decimate_for_viewer(c, 5000);
  EXPECT_EQ(d.voxel_m, 0.0);
  ASSERT_EQ(d.kept.size(), 999u);
  EXPECT_EQ(d.kept[9], 9u);
  EXPECT_EQ(d.kept[10], 11u);
}

TEST(ViewerDecimation, LargeMapOnePointPerVoxelEveryVoxelKeptUnderTheCap) {
  const Cloud c = room(300000);
  const std::size_t cap = 20000;
  const auto d = decimate_for_viewer(c, cap);
  ASSERT_GT(d.voxel_m, 0.0);
  EXPECT_LE(d.kept.size(), cap);
  std::set<Cell> kept;
  for (const std::uint32_t i : d.kept) {
    EXPECT_TRUE(kept.insert(cell_of(c.xyz[i], d.voxel_m)).second) << "two points in one voxel";
  }
  // Every occupied voxel keeps a point: the kept set is exactly the occupied cells.
  EXPECT_EQ(kept.size(), cells(c, d.voxel_m));
  // The voxel is near the smallest that meets the cap: 10 % finer leaves too many.
  EXPECT_GT(cells(c, 0.9 * d.voxel_m), cap);
  std::cout << "room of 300000 points, cap " << cap << ": " << d.kept.size() << " shown, voxel "
            << 100 * d.voxel_m << " cm\n";
}

TEST(ViewerDecimation, ATinyCapEndsWithAtMostEightVoxels) {
  // Points on both sides of 0 never share a voxel, however large: the cap is raised to 8.
  Cloud c;
  for (float x : {-1.0f, 1.0f}) {
    for (float y : {-1.0f, 1.0f}) {
      for (float z : {-1.0f, 1.0f}) c.xyz.emplace_back(x, y, z);
    }
  }
  c.xyz.emplace_back(0.5f, 0.5f, 0.5f);
  const auto d = decimate_for_viewer(c, 1);
  EXPECT_EQ(d.kept.size(), 8u);
  EXPECT_GT(d.voxel_m, 1.0);
}

std::vector<std::uint8_t> unbase64(const std::string& s) {
  const std::string a = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char ch : s) {
    if (ch == '=') break;
    acc = acc << 6 | static_cast<std::uint32_t>(a.find(ch));
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out.push_back(static_cast<std::uint8_t>(acc >> bits & 0xFF));
    }
  }
  return out;
}

// The string after `key: "` (std::regex would recurse through megabytes of base64).
std::string field(const std::string& js, const std::string& key) {
  const auto b = js.find(key + ": \"");
  EXPECT_NE(b, std::string::npos) << key;
  if (b == std::string::npos) return "";
  const auto from = b + key.size() + 3;
  return js.substr(from, js.find('"', from) - from);
}

TEST(Viewer, SceneFileDecodesToTheKeptPointsTheirColoursAndTheGraph) {
  const fs::path out = ::lasercam::test::scratch_dir("viewer");
  // A stand-in for libjs-three: write_viewer only copies its two files.
  const fs::path three = out / "three";
  fs::create_directories(three / "build");
  fs::create_directories(three / "examples" / "js" / "controls");
  std::ofstream(three / "build" / "three.min.js") << "var THREE = {};\n";
  std::ofstream(three / "examples" / "js" / "controls" / "OrbitControls.js") << "//\n";

  const Cloud c = room(30000);
  ViewerScene s;
  s.map = &c;
  s.trajectory = {{0.5, 0.5, 1.0}, {3.5, 0.5, 1.0}};
  s.poses = {{{0.5, 0.5, 1.0}, true, false}, {{3.5, 0.5, 1.0}, true, true}, {{2, 2, 1}, false, false}};
  s.edges = {{"sequential", true, false, 0, 1}, {"loop", true, false, 1, 0},
             {"loop", false, true, 0, 1}, {"window", true, false, 0, 2}};
  ViewerOptions o;
  o.max_points = 10000;
  o.three_dir = three.string();
  ViewerFigures f;
  auto html = write_viewer(s, out.string(), o, &f);
  ASSERT_TRUE(html) << html.error().message;
  EXPECT_EQ(f.total_points, c.size());
  EXPECT_LE(f.shown_points, 10000u);
  EXPECT_GT(f.voxel_m, 0.0);
  for (const char* file : {"three.min.js", "OrbitControls.js", "viewer.js", "viewer_data.js"}) {
    EXPECT_TRUE(fs::exists(out / "viewer" / file)) << file;
  }
  EXPECT_NE(html->find("viewer/viewer_data.js"), std::string::npos);
  EXPECT_NE(html->find(std::to_string(f.shown_points) + " of " + std::to_string(c.size()) +
                       " points shown, voxel"),
            std::string::npos)
      << *html;

  std::ostringstream ss;
  ss << std::ifstream(out / "viewer" / "viewer_data.js").rdbuf();
  const std::string js = ss.str();
  const auto at = js.find("origin: [");
  ASSERT_NE(at, std::string::npos);
  Eigen::Vector3f origin;
  ASSERT_EQ(std::sscanf(js.c_str() + at, "origin: [%f,%f,%f]", &origin.x(), &origin.y(), &origin.z()), 3);
  const auto xyz = unbase64(field(js, "xyz"));
  const auto rgb = unbase64(field(js, "rgb"));
  ASSERT_EQ(xyz.size(), 12 * f.shown_points);
  ASSERT_EQ(rgb.size(), 3 * f.shown_points);
  EXPECT_EQ(unbase64(field(js, "height")).size(), 3 * f.shown_points);
  EXPECT_EQ(unbase64(field(js, "intensity")).size(), 3 * f.shown_points);
  const auto kept = decimate_for_viewer(c, o.max_points).kept;
  ASSERT_EQ(kept.size(), f.shown_points);
  for (std::size_t k = 0; k < kept.size(); k += 97) {
    float p[3];
    std::memcpy(p, &xyz[12 * k], 12);
    const Eigen::Vector3f q = c.xyz[kept[k]] - origin;
    EXPECT_NEAR(p[0], q.x(), 1e-4f);
    EXPECT_NEAR(p[1], q.y(), 1e-4f);
    EXPECT_NEAR(p[2], q.z(), 1e-4f);
    const Rgb want = c.coloured(kept[k]) ? c.rgb[kept[k]] : Rgb{150, 150, 150};  // grey: uncoloured
    EXPECT_EQ(rgb[3 * k], want.r);
    EXPECT_EQ(rgb[3 * k + 2], want.b);
  }
  // The graph: the unplaced pose's edge is left out; the edges' classes.
  EXPECT_NE(js.find("edges: [[0,1,\"odometry\"],[1,0,\"loop\"],[0,1,\"rejected\"]]"), std::string::npos)
      << js.substr(js.find("edges:"));
  EXPECT_NE(js.find(",1,1]"), std::string::npos) << "the flagged pose";
}

TEST(Viewer, MissingThreeJsIsNamed) {
  const Cloud c = room(100);
  ViewerScene s;
  s.map = &c;
  ViewerOptions o;
  o.three_dir = "/nonexistent/three";
  auto r = write_viewer(s, (::lasercam::test::scratch_dir("viewer-nothree") / "out").string(), o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("libjs-three"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace lasercam::ws

#include "lasercam/ws/render.hpp"

#include <gtest/gtest.h>

namespace lasercam::ws {
namespace {

// A 4 m x 4 m red floor with a 1 m blue cube standing in its middle.
Cloud floor_and_cube() {
  Cloud c;
  for (float x = -2.0f; x <= 2.0f; x += 0.02f) {
    for (float y = -2.0f; y <= 2.0f; y += 0.02f) {
      c.xyz.emplace_back(x, y, 0.0f);
      c.rgb.push_back({200, 30, 30});
      c.weight.push_back(1.0f);
    }
  }
  for (float x = -0.5f; x <= 0.5f; x += 0.02f) {
    for (float y = -0.5f; y <= 0.5f; y += 0.02f) {
      c.xyz.emplace_back(x, y, 1.0f);
      c.rgb.push_back({30, 30, 200});
      c.weight.push_back(1.0f);
    }
  }
  return c;
}

TEST(Render, TopViewShowsWhatIsHighest) {
  RenderOptions o;
  o.width = 200;
  o.height = 200;
  o.shade = false;
  RenderStats stats;
  const RgbImage img = render_cloud(floor_and_cube(), o, &stats);
  const std::uint8_t* centre = img.at(100, 100);
  EXPECT_GT(centre[2], 150);  // the cube's blue top, not the floor under it
  EXPECT_LT(centre[0], 60);
  const std::uint8_t* corner = img.at(15, 15);
  EXPECT_GT(corner[0], 150);  // floor
  EXPECT_LT(corner[2], 60);
  EXPECT_GT(stats.points_drawn, 40000u);
  EXPECT_GT(stats.pixels_covered, 150u * 150u);  // splats close the gaps
}

TEST(Render, UncolouredPointsAreShadedByHeightAndPerspectiveDraws) {
  Cloud c = floor_and_cube();
  std::fill(c.weight.begin(), c.weight.end(), Cloud::kNoColour);
  RenderOptions o;
  o.width = 160;
  o.height = 120;
  o.shade = false;
  const RgbImage top = render_cloud(c, o);
  // The height ramp: the cube top (high) is bright yellow-green, the floor (low) dark violet.
  EXPECT_GT(top.at(80, 60)[1], top.at(35, 15)[1]);
  EXPECT_LT(top.at(35, 15)[1], 40);

  auto persp = parse_view("persp:200:30", o);
  ASSERT_TRUE(persp);
  RenderStats stats;
  const RgbImage p = render_cloud(c, *persp, &stats);
  EXPECT_GT(stats.points_drawn, 0u);
  EXPECT_GT(stats.pixels_covered, 1000u);
  EXPECT_EQ(p.data.size(), 160u * 120u * 3u);
}

TEST(Render, EmptyCloudGivesBackgroundAndBadViewsAreRejected) {
  RenderOptions o;
  o.width = 32;
  o.height = 32;
  RenderStats stats;
  const RgbImage img = render_cloud(Cloud{}, o, &stats);
  EXPECT_EQ(stats.points_drawn, 0u);
  EXPECT_EQ(img.at(3, 3)[0], 255);
  EXPECT_FALSE(parse_view("side"));
  EXPECT_FALSE(parse_view("persp:10"));
  EXPECT_FALSE(parse_view("persp:10:95"));
  EXPECT_TRUE(parse_view("persp"));
}

}  // namespace
}  // namespace lasercam::ws

// An offscreen point-splat renderer: clouds to pictures without a display, for the report
// and for `lasercam render`. Pure: pixels in memory; write_png() (lasercam/ws/image_io.hpp)
// writes them.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/image.hpp"

namespace lasercam::ws {

enum class ViewKind {
  kTop,          // orthographic, looking down -z, north (+y) up
  kPerspective,  // a perspective camera orbiting the cloud's centre
};

enum class ColourMode {
  kAuto,       // the point's colour where it has one, else height shading
  kRgb,        // colour only (uncoloured points drawn grey)
  kHeight,     // height (z) ramp
  kIntensity,  // laser reflectivity
};

struct RenderOptions {
  int width = 1024;
  int height = 768;
  ViewKind view = ViewKind::kTop;
  double azimuth_deg = 225.0;   // perspective: direction the camera looks from, about +z
  double elevation_deg = 35.0;  // perspective: above the horizon
  double fov_deg = 55.0;        // perspective: horizontal field of view
  double point_size_px = 0.0;   // splat size; 0 = from the cloud's density
  ColourMode colour = ColourMode::kAuto;
  bool shade = true;            // eye-dome style depth shading, for legible geometry
  std::uint8_t background = 255;
  // Points to ignore above this height (m), so ceilings do not hide floors;
  // NaN = keep everything.
  double max_z = std::numeric_limits<double>::quiet_NaN();
};

struct RenderStats {
  std::size_t points_drawn = 0;  // points that landed in the image
  std::size_t pixels_covered = 0;
  // Top view: pixel = (cx + (x - centre_x) * scale, cy - (y - centre_y) * scale), for overlays.
  Eigen::Vector2f top_centre = Eigen::Vector2f::Zero();
  float top_scale = 0.0f;
};

// Maps a world point (x, y) to top-view pixels with the mapping a render used.
[[nodiscard]] inline Eigen::Vector2f top_view_pixel(const RenderStats& s, const RgbImage& img,
                                                    float x, float y) {
  return {0.5f * static_cast<float>(img.width) + (x - s.top_centre.x()) * s.top_scale,
          0.5f * static_cast<float>(img.height) - (y - s.top_centre.y()) * s.top_scale};
}

// Draws a line (a trajectory overlay), `thickness` pixels wide; clipped to the image.
void draw_line(RgbImage& img, Eigen::Vector2f a, Eigen::Vector2f b, Rgb colour, int thickness = 2);
// Draws a filled disc (a pose marker).
void draw_disc(RgbImage& img, Eigen::Vector2f c, float radius, Rgb colour);

RgbImage render_cloud(const Cloud& cloud, const RenderOptions& opts, RenderStats* stats = nullptr);

// How render_cloud colours points: the height ramp spans [z0, z1], intensity ramps over
// [0, imax]; uncoloured points are grey in kRgb and height-shaded in kAuto.
struct ColourScale {
  float z0 = 0.0f, z1 = 1.0f;  // the robust height range (1st and 99th percentiles)
  float imax = 1.0f;           // the largest intensity, at least 1
};
[[nodiscard]] ColourScale colour_scale(const Cloud& cloud);
[[nodiscard]] Rgb point_colour(const Cloud& cloud, std::size_t i, ColourMode mode, const ColourScale& s);

// Parses "top", "persp" / "persp:AZ:EL" (degrees).
Result<RenderOptions> parse_view(const std::string& spec, RenderOptions base = {});

}  // namespace lasercam::ws

// `lasercam render CLOUD --out PNG [--view top|persp|persp:AZ:EL] ...`: the report's
// offscreen renderer, for any cloud.
#include <iostream>

#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/render.hpp"

namespace lasercam::app {
namespace {

struct Options {
  std::string cloud;
  std::string out;
  std::string view = "top";
  std::string colour = "auto";
  int width = 1280;
  int height = 960;
  double point_px = 0.0;
  double max_z = std::numeric_limits<double>::quiet_NaN();
  bool no_shade = false;
} opts;

ws::ColourMode colour_mode(const std::string& s) {
  if (s == "auto") return ws::ColourMode::kAuto;
  if (s == "rgb") return ws::ColourMode::kRgb;
  if (s == "height") return ws::ColourMode::kHeight;
  if (s == "intensity") return ws::ColourMode::kIntensity;
  throw CommandError(exit_code::kUsage,
                     "--colour " + s + ": expected auto, rgb, height or intensity");
}

int run(const GlobalOptions& g) {
  ws::RenderOptions base;
  base.width = opts.width;
  base.height = opts.height;
  base.point_size_px = opts.point_px;
  base.colour = colour_mode(opts.colour);
  base.shade = !opts.no_shade;
  base.max_z = opts.max_z;
  auto view = ws::parse_view(opts.view, base);
  if (!view) throw CommandError(exit_code::kUsage, view.error().message);

  auto cloud = ws::read_cloud(opts.cloud);
  if (!cloud) throw CommandError(exit_code::kBadInput, cloud.error().message);
  ws::RenderStats stats;
  const ws::RgbImage img = ws::render_cloud(*cloud, *view, &stats);
  if (auto w = ws::write_png(img, opts.out); !w) {
    throw CommandError(exit_code::kFailure, w.error().message);
  }
  if (!g.quiet) {
    std::cout << opts.out << ": " << stats.points_drawn << " of " << cloud->size()
              << " points drawn, " << stats.pixels_covered << " pixels covered\n";
  }
  return exit_code::kOk;
}

const Registration reg{{
    "render",
    "Render a cloud to a PNG without a display (point splats, top or perspective view)",
    [](CLI::App& c) {
      c.add_option("CLOUD", opts.cloud, "PCD or PLY file")->required()->check(CLI::ExistingFile);
      c.add_option("--out", opts.out, "PNG to write")->required();
      c.add_option("--view", opts.view, "top | persp | persp:AZIMUTH:ELEVATION (degrees)")
          ->capture_default_str();
      c.add_option("--colour", opts.colour, "auto | rgb | height | intensity")
          ->capture_default_str();
      c.add_option("--width", opts.width, "Image width, pixels")->capture_default_str();
      c.add_option("--height", opts.height, "Image height, pixels")->capture_default_str();
      c.add_option("--point-size", opts.point_px, "Splat size in pixels (0: from density)");
      c.add_option("--max-z", opts.max_z, "Drop points above this height (m), e.g. ceilings");
      c.add_flag("--no-shade", opts.no_shade, "No depth shading");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

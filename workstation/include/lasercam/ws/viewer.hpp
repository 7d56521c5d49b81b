// The report's interactive 3D map viewer: three.js (Debian's libjs-three, copied beside the
// report so that report.html works from file:// with no network) over the fused map, the
// trajectory and the pose graph.
//
// make_viewer() gives the viewer's section and its files, write_viewer() writes them into
// OUT/viewer/:
//   three.min.js, OrbitControls.js  copied from libjs-three (ViewerOptions::three_dir)
//   viewer.js                       the viewer (this project's own code)
//   viewer_data.js                  the scene as one global, window.LASERCAM_VIEWER_DATA:
//     total_points, shown_points, voxel_m (0: every point shown), origin [x,y,z] (the
//     positions are relative to it, for float precision), xyz (base64 little-endian
//     Float32, 3 per point), rgb / height / intensity (base64 Uint8, 3 per point: the
//     colours of the static renders' kRgb, kHeight and kIntensity; intensity null when the
//     map has none), trajectory and truth ([[x,y,z], ...] relative to origin), poses
//     ([[x,y,z,placed,flagged], ...], relative to origin) and edges ([[from,to,"class"], ...] with class
//     "odometry" (sequential, window and wheel-odometry edges in the graph), "loop" (loop
//     closures in the graph) or "rejected").
// A script file, not data fetched at run time: Chromium blocks fetch()/XHR from file://.
//
// The page's viewer honours a URL hash, so that a view can be linked and a test can move
// the camera: #view=AZ,EL,DIST[,TX,TY,TZ] (azimuth and elevation in degrees, as the static
// renders' persp:AZ:EL; distance in metres from the target; target in map metres),
// &colour=rgb|height|intensity, &size=PX, &trajectory=0|1, &graph=0|1.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/image_io.hpp"

namespace lasercam::ws {

// Which points of a map the viewer shows: every finite point when there are at most
// max_points (or max_points is 0), else the first point of each occupied cube of a voxel grid
// whose edge is the smallest (within 5 %) that leaves at most max_points (at least 8).
struct ViewerDecimation {
  std::vector<std::uint32_t> kept;  // indices into the cloud, in order
  double voxel_m = 0.0;             // 0: no decimation
};
[[nodiscard]] ViewerDecimation decimate_for_viewer(const Cloud& cloud, std::size_t max_points);

// A line of the map's graph.tsv (see `lasercam map`).
struct GraphPose {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  bool placed = false, flagged = false;
};
struct GraphEdge {
  std::string kind;  // sequential, window, loop, odometry, injected
  bool in_graph = false, rejected = false;
  int from = -1, to = -1;
};

struct ViewerScene {
  const Cloud* map = nullptr;
  std::vector<Eigen::Vector3d> trajectory;  // the estimate, map frame
  std::vector<Eigen::Vector3d> truth;       // the simulator's truth in the map frame (optional)
  std::vector<GraphPose> poses;
  std::vector<GraphEdge> edges;
  std::string fallback_image;  // a static render (relative to the report) shown without WebGL
};

struct ViewerOptions {
  std::size_t max_points = 1'500'000;
  std::string three_dir = "/usr/share/javascript/three";  // libjs-three
};

struct ViewerFigures {
  std::size_t total_points = 0, shown_points = 0;
  double voxel_m = 0.0;
  std::vector<std::string> files;  // the viewer's files, relative to out_dir
};

// The HTML of the viewer's section (a div, its controls, the fallback image and the script
// tags) and its files, named relative to the report (viewer/...), in memory; the error names
// the file that could not be read (a missing three.js names libjs-three).
struct ViewerOutput {
  std::string html;
  OutputFiles files;
};
Result<ViewerOutput> make_viewer(const ViewerScene& scene, const ViewerOptions& opts,
                                 ViewerFigures* figures = nullptr);

// make_viewer, its files written into out_dir (viewer/...); returns the section's HTML. The
// error names the file that could not be read or written.
Result<std::string> write_viewer(const ViewerScene& scene, const std::string& out_dir,
                                 const ViewerOptions& opts, ViewerFigures* figures = nullptr);

}  // namespace lasercam::ws

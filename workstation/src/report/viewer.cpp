// The report's 3D viewer: the scene as a script file beside the page, three.js copied from
// libjs-three, and the viewer's own script (viewer_js.inc).
#include "lasercam/ws/viewer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "lasercam/ws/render.hpp"
#include "registration/voxel_key.hpp"
#include "report/html.hpp"

namespace lasercam::ws {
namespace fs = std::filesystem;
namespace {

constexpr const char* kViewerJs =
#include "report/viewer_js.inc"
    ;

// The first finite point of each occupied voxel of edge `voxel_m`, in order; nothing when
// there are more than `limit` voxels (the set never holds more than limit + 1).
std::optional<std::vector<std::uint32_t>> one_per_voxel(const Cloud& cloud, float voxel_m,
                                                       std::size_t limit) {
  detail::VoxelSet seen(limit + 1);
  std::vector<std::uint32_t> kept;
  kept.reserve(limit + 1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.xyz[i];
    if (!p.allFinite() || !seen.insert(detail::pack_key(detail::voxel_key(p, voxel_m)))) continue;
    if (kept.size() == limit) return std::nullopt;
    kept.push_back(static_cast<std::uint32_t>(i));
  }
  return kept;
}

// RFC 4648 base64, streamed.
void write_base64(std::ostream& out, const std::uint8_t* data, std::size_t n) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  char quad[4];
  for (std::size_t i = 0; i < n; i += 3) {
    const std::uint32_t b0 = data[i];
    const std::uint32_t b1 = i + 1 < n ? data[i + 1] : 0;
    const std::uint32_t b2 = i + 2 < n ? data[i + 2] : 0;
    const std::uint32_t v = b0 << 16 | b1 << 8 | b2;
    quad[0] = kAlphabet[v >> 18 & 63];
    quad[1] = kAlphabet[v >> 12 & 63];
    quad[2] = i + 1 < n ? kAlphabet[v >> 6 & 63] : '=';
    quad[3] = i + 2 < n ? kAlphabet[v & 63] : '=';
    out.write(quad, 4);
  }
}

std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4f", v);
  return buf;
}

std::string points_json(const std::vector<Eigen::Vector3d>& pts, const Eigen::Vector3d& origin) {
  std::string s = "[";
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const Eigen::Vector3d q = pts[i] - origin;
    s += (i ? ",[" : "[") + num(q.x()) + "," + num(q.y()) + "," + num(q.z()) + "]";
  }
  return s + "]";
}

// The class an edge is drawn in: odometry (the chain of sequential, window and wheel
// odometry constraints), loop (loop closures, injected ones included) or rejected; null for
// an edge neither in the graph nor rejected (a candidate never tried), which is not drawn.
const char* edge_class(const GraphEdge& e) {
  if (e.rejected) return "rejected";
  if (!e.in_graph) return nullptr;
  return e.kind == "loop" || e.kind == "injected" ? "loop" : "odometry";
}

}  // namespace

ViewerDecimation decimate_for_viewer(const Cloud& cloud, std::size_t max_points) {
  ViewerDecimation d;
  // A voxel larger than the cloud leaves at most 8 (2 along each axis): the doubling ends.
  if (max_points > 0) max_points = std::max<std::size_t>(max_points, 8);
  std::size_t finite = 0;
  for (const auto& p : cloud.xyz) finite += p.allFinite() ? 1 : 0;
  if (finite <= max_points || max_points == 0) {
    d.kept.reserve(finite);
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (cloud.xyz[i].allFinite()) d.kept.push_back(static_cast<std::uint32_t>(i));
    }
    return d;
  }
  // Double the voxel until the grid leaves few enough voxels, then bisect (geometrically)
  // between the last edge that left too many and the first that did not, to within 5 %.
  float too_fine = 0.0f, fits = 0.005f;
  auto best = one_per_voxel(cloud, fits, max_points);
  while (!best) {
    too_fine = fits;
    fits *= 2.0f;
    best = one_per_voxel(cloud, fits, max_points);
  }
  while (too_fine > 0.0f && fits > 1.05f * too_fine) {
    const float mid = std::sqrt(too_fine * fits);
    if (auto k = one_per_voxel(cloud, mid, max_points)) {
      fits = mid;
      best = std::move(k);
    } else {
      too_fine = mid;
    }
  }
  d.voxel_m = fits;
  d.kept = std::move(*best);
  return d;
}

Result<ViewerOutput> make_viewer(const ViewerScene& scene, const ViewerOptions& opts, ViewerFigures* figures) {
  if (scene.map == nullptr) return fail("viewer: no map");
  const Cloud& map = *scene.map;
  ViewerOutput out;
  ViewerFigures f;
  const auto add = [&](const std::string& name, std::string bytes) {
    out.files.texts.emplace_back("viewer/" + name, std::move(bytes));
    f.files.push_back("viewer/" + name);
  };

  // three.js and its orbit controls, from libjs-three (the classic builds: a page opened from
  // file:// cannot load ES modules).
  const fs::path three(opts.three_dir);
  for (const auto& [from, to] : {std::pair{three / "build" / "three.min.js", "three.min.js"},
                                 std::pair{three / "examples" / "js" / "controls" / "OrbitControls.js",
                                           "OrbitControls.js"}}) {
    if (!fs::exists(from)) {
      return fail(from.string(), ": missing (the 3D viewer needs three.js: apt-get install libjs-three)");
    }
    std::ifstream in(from, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    if (!in) return fail(from.string(), ": cannot read");
    add(to, bytes.str());
  }
  add("viewer.js", kViewerJs);

  const ViewerDecimation d = decimate_for_viewer(map, opts.max_points);
  f.total_points = map.size();
  f.shown_points = d.kept.size();
  f.voxel_m = d.voxel_m;

  // Positions relative to the middle of the map's bounding box, for float precision.
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(INFINITY), hi = -lo;
  for (const std::uint32_t i : d.kept) {
    lo = lo.cwiseMin(map.xyz[i]);
    hi = hi.cwiseMax(map.xyz[i]);
  }
  const Eigen::Vector3d origin =
      d.kept.empty() ? Eigen::Vector3d::Zero() : (0.5f * (lo + hi)).cast<double>().eval();
  const std::size_t n = d.kept.size();
  std::vector<float> xyz(3 * n);
  std::vector<std::uint8_t> rgb(3 * n), height(3 * n), intensity(map.has_intensity() ? 3 * n : 0);
  const ColourScale scale = colour_scale(map);
  for (std::size_t k = 0; k < n; ++k) {
    const std::uint32_t i = d.kept[k];
    for (int a = 0; a < 3; ++a) xyz[3 * k + a] = static_cast<float>(map.xyz[i][a] - origin[a]);
    const auto put = [&](std::vector<std::uint8_t>& v, ColourMode m) {
      const Rgb c = point_colour(map, i, m, scale);
      v[3 * k] = c.r;
      v[3 * k + 1] = c.g;
      v[3 * k + 2] = c.b;
    };
    put(rgb, ColourMode::kRgb);
    put(height, ColourMode::kHeight);
    if (!intensity.empty()) put(intensity, ColourMode::kIntensity);
  }
  static_assert(sizeof(float) == 4);
  std::ostringstream js;
  js << "// lasercam report: the 3D viewer's scene (see lasercam/ws/viewer.hpp)\n"
        "window.LASERCAM_VIEWER_DATA = {\n"
     << "total_points: " << f.total_points << ", shown_points: " << n
     << ", voxel_m: " << num(d.voxel_m) << ",\norigin: [" << num(origin.x()) << ","
     << num(origin.y()) << "," << num(origin.z()) << "],\nxyz: \"";
  // Float32 little-endian: the byte order of every machine this runs on (x86-64, arm64).
  write_base64(js, reinterpret_cast<const std::uint8_t*>(xyz.data()), 4 * xyz.size());
  js << "\",\nrgb: \"";
  write_base64(js, rgb.data(), rgb.size());
  js << "\",\nheight: \"";
  write_base64(js, height.data(), height.size());
  js << "\",\nintensity: ";
  if (intensity.empty()) {
    js << "null";
  } else {
    js << '"';
    write_base64(js, intensity.data(), intensity.size());
    js << '"';
  }
  js << ",\ntrajectory: " << points_json(scene.trajectory, origin)
     << ",\ntruth: " << points_json(scene.truth, origin) << ",\nposes: [";
  for (std::size_t i = 0; i < scene.poses.size(); ++i) {
    const Eigen::Vector3d q = scene.poses[i].p - origin;
    js << (i ? ",[" : "[") << num(q.x()) << "," << num(q.y()) << "," << num(q.z()) << ","
       << (scene.poses[i].placed ? 1 : 0) << "," << (scene.poses[i].flagged ? 1 : 0) << "]";
  }
  js << "],\nedges: [";
  bool first = true;
  for (const auto& e : scene.edges) {
    const auto valid = [&](int i) {
      return i >= 0 && static_cast<std::size_t>(i) < scene.poses.size() &&
             scene.poses[static_cast<std::size_t>(i)].placed;
    };
    const char* cls = edge_class(e);
    if (cls == nullptr || !valid(e.from) || !valid(e.to)) continue;
    js << (first ? "[" : ",[") << e.from << "," << e.to << ",\"" << cls << "\"]";
    first = false;
  }
  js << "]\n};\n";
  add("viewer_data.js", js.str());

  // The section: the canvas's box, the controls, the fallback, then the scripts (the
  // viewer's last: it starts when the others have run).
  std::string h;
  h += "<div id=\"viewer\" class=\"viewer\" data-viewer=\"loading\">\n"
       "<div class=\"viewer-bar\">"
       "<label>colour <select id=\"viewer-colour\"><option value=\"rgb\">RGB</option>"
       "<option value=\"height\">height</option>";
  if (!intensity.empty()) h += "<option value=\"intensity\">intensity</option>";
  h += "</select></label> "
       "<label>point size <input id=\"viewer-size\" type=\"range\" min=\"1\" max=\"10\" step=\"0.5\" "
       "value=\"2\"></label> "
       "<label><input id=\"viewer-trajectory\" type=\"checkbox\" checked> trajectory</label> "
       "<label><input id=\"viewer-graph\" type=\"checkbox\" checked> pose graph</label> "
       "<button id=\"viewer-reset\" type=\"button\">reset view</button></div>\n"
       "<div id=\"viewer-canvas\" class=\"viewer-canvas\"></div>\n"
       "<div id=\"viewer-fallback\" class=\"viewer-fallback\" hidden>"
       "<p id=\"viewer-why\" class=\"note\"></p>";
  if (!scene.fallback_image.empty()) {
    h += "<img src=\"" + detail::html_escape(scene.fallback_image) + "\" alt=\"the map, static render\">";
  }
  char info[200];
  if (d.voxel_m > 0.0) {
    std::snprintf(info, sizeof info, "%zu of %zu points shown, voxel %.1f cm (one point per voxel)",
                  n, f.total_points, 100.0 * d.voxel_m);
  } else {
    std::snprintf(info, sizeof info, "%zu of %zu points shown", n, f.total_points);
  }
  h += "</div>\n<p id=\"viewer-info\" class=\"viewer-info\">" + std::string(info) +
       ". Drag to orbit, right-drag or shift-drag to pan, wheel to zoom. Trajectory red" +
       (scene.truth.empty() ? "" : ", truth blue") +
       "; pose graph: odometry edges grey, loop closures green, rejected edges magenta, "
       "flagged poses orange.</p>\n</div>\n"
       "<script src=\"viewer/three.min.js\"></script>\n"
       "<script src=\"viewer/OrbitControls.js\"></script>\n"
       "<script src=\"viewer/viewer_data.js\"></script>\n"
       "<script src=\"viewer/viewer.js\"></script>\n";
  out.html = std::move(h);
  if (figures != nullptr) *figures = f;
  return out;
}

Result<std::string> write_viewer(const ViewerScene& scene, const std::string& out_dir,
                                 const ViewerOptions& opts, ViewerFigures* figures) {
  auto v = make_viewer(scene, opts, figures);
  if (!v) return tl::unexpected(v.error());
  if (auto w = write_files(out_dir, v->files); !w) return tl::unexpected(w.error());
  return std::move(v->html);
}

}  // namespace lasercam::ws

// The HTML report. Plain C++ string building: the page is small and fixed in shape.
#include "lasercam/ws/report.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/image_io.hpp"
#include "lasercam/ws/log.hpp"
#include "lasercam/ws/render.hpp"
#include "lasercam/ws/trajectory.hpp"
#include "lasercam/ws/viewer.hpp"
#include "report/html.hpp"
#include "report/sections.hpp"

namespace lasercam::ws {
namespace fs = std::filesystem;
namespace {

using detail::figure;
using detail::fmt;
using detail::html_escape;

// A text input (a JSON summary, graph.tsv); empty when it cannot be read.
std::string read_text(const fs::path& p) { return detail::read_bytes(p).value_or(std::string()); }

// The map from above, coloured by height: what the trajectory and the graph are drawn on.
RgbImage top_view(const Cloud& map, const ReportInputs& in, RenderStats& stats) {
  RenderOptions o;
  o.width = in.render_width;
  o.height = in.render_height;
  o.colour = ColourMode::kHeight;
  return render_cloud(map, o, &stats);
}

struct Row {
  std::string name, value, note;
};

std::string table(const std::vector<Row>& rows) {
  std::string h = "<table><tr><th>figure</th><th>value</th><th>notes</th></tr>\n";
  for (const auto& r : rows) {
    h += "<tr><td>" + html_escape(r.name) + "</td><td class=\"num\">" + html_escape(r.value) +
         "</td><td>" + html_escape(r.note) + "</td></tr>\n";
  }
  return h + "</table>\n";
}

// Renders a cloud in the three views into `files`; returns the images' paths (relative to
// out_dir) and captions.
std::vector<std::pair<std::string, std::string>> render_views(const Cloud& cloud,
                                                              const std::string& stem,
                                                              const std::string& label,
                                                              const ReportInputs& in,
                                                              OutputFiles& files) {
  std::vector<std::pair<std::string, std::string>> out;
  struct View {
    std::string spec, name;
  };
  const std::vector<View> views = {{"top", "from above"},
                                   {"persp:225:35", "perspective from the south-west"},
                                   {"persp:45:35", "perspective from the north-east"}};
  // Ceilings hide everything from above: clip at a height that keeps walls legible, above
  // the floor (the heights' kFloorPercentile-th percentile).
  constexpr std::size_t kFloorPercentile = 5;
  constexpr double kClipAboveFloorM = 1.8;
  std::vector<float> zs;
  zs.reserve(cloud.size());
  for (const auto& p : cloud.xyz) zs.push_back(p.z());
  double clip = std::numeric_limits<double>::quiet_NaN();
  if (!zs.empty()) {
    const std::size_t at = zs.size() * kFloorPercentile / 100;
    std::nth_element(zs.begin(), zs.begin() + static_cast<std::ptrdiff_t>(at), zs.end());
    const double floor_z = zs[at];
    clip = floor_z + kClipAboveFloorM;
  }
  for (std::size_t i = 0; i < views.size(); ++i) {
    RenderOptions base;
    base.width = in.render_width;
    base.height = in.render_height;
    base.max_z = clip;
    base.colour = ColourMode::kRgb;  // uncoloured points grey, not a colour they do not have
    auto o = parse_view(views[i].spec, base);
    if (!o) continue;
    const std::string rel = "img/" + stem + "_" + std::to_string(i) + ".png";
    files.images.emplace_back(rel, render_cloud(cloud, *o));
    out.emplace_back(rel, label + ", " + views[i].name);
  }
  return out;
}

// Step 1 of write_report: the camera calibration and its error against the truth, and the
// calibration report's images (to be copied into img/) and summary.
void gather_calibration(const ReportInputs& in, ReportFigures& f, std::string& calib_html, OutputFiles& files) {
  std::error_code ec;
  std::optional<Calibration> calib;
  if (in.calib) {
    auto c = read_calibration(*in.calib);
    if (!c) {
      f.notes.push_back(c.error().message);
    } else {
      calib = *c;
      f.calib_method = calibration_method_name(c->method);
      f.rms_px = c->rms_px;
      f.heldout_rms_px = c->heldout_rms_px;
      f.n_correspondences = c->n_correspondences;
    }
  }
  if (calib && in.calib_truth && calib->method != CalibrationMethod::kHomography) {
    auto t = read_calibration(*in.calib_truth);
    if (!t) {
      f.notes.push_back(t.error().message);
    } else {
      const CalibErrors e = detail::calib_errors(*calib, *t);
      f.calib_errors = e;
      f.calib_translation_error_m = e.arm_translation_m;
      f.calib_rotation_error_deg = e.arm_rotation_deg;
    }
  }
  if (in.calib_report_dir) {
    std::vector<fs::path> pngs;
    for (const auto& e : fs::directory_iterator(*in.calib_report_dir, ec)) {
      if (e.path().extension() == ".png") pngs.push_back(e.path());
    }
    std::sort(pngs.begin(), pngs.end());
    for (const auto& p : pngs) {
      const std::string rel = "img/calib_" + p.filename().string();
      auto bytes = detail::read_bytes(p);
      if (!bytes) {
        f.notes.push_back("cannot copy " + bytes.error().message);
        continue;
      }
      files.texts.emplace_back(rel, std::move(*bytes));
      f.images.push_back(rel);
      calib_html += figure(rel, p.stem().string());
    }
    for (const auto& e : fs::directory_iterator(*in.calib_report_dir, ec)) {
      if (e.path().extension() == ".json") {
        calib_html += "<details><summary>" + html_escape(e.path().filename().string()) +
                      "</summary><pre>" + html_escape(read_text(e.path())) + "</pre></details>\n";
      }
    }
  }
}

// Step 2: the map before and after fusion, and the trajectory over it and against the truth.
// The fused map and the viewer's paths are kept for the steps after.
void gather_map(const ReportInputs& in, ReportFigures& f, Result<Cloud>& fused, ViewerScene& viewer,
                std::string& map_html, std::string& traj_html, OutputFiles& files) {
  Trajectory est;
  if (in.map_dir) {
    const fs::path dir(*in.map_dir);
    fused = read_cloud((dir / "map.pcd").string());
    if (!fused) {
      f.notes.push_back(fused.error().message);
    } else {
      f.map_points = fused->size();
      std::size_t coloured = 0;
      for (std::size_t i = 0; i < fused->size(); ++i) coloured += fused->coloured(i) ? 1 : 0;
      f.map_coloured_points = coloured;
      for (const auto& [rel, cap] : render_views(*fused, "map_fused", "after fusion", in, files)) {
        f.images.push_back(rel);
        map_html += figure(rel, "Coloured map " + cap);
        // Without WebGL the viewer shows the render of its own default view (south-west).
        if (viewer.fallback_image.empty() || cap.find("south-west") != std::string::npos) {
          viewer.fallback_image = rel;
        }
      }
    }
    for (const char* name : {"map_unfused.pcd", "map_raw.pcd"}) {
      if (!fs::exists(dir / name)) continue;
      auto raw = read_cloud((dir / name).string());
      if (!raw) {
        f.notes.push_back(raw.error().message);
        break;
      }
      for (const auto& [rel, cap] : render_views(*raw, "map_unfused", "before fusion", in, files)) {
        f.images.push_back(rel);
        map_html += figure(rel, "Coloured map " + cap);
      }
      break;
    }
    auto traj = read_tum((dir / "trajectory.tum").string());
    if (!traj) {
      f.notes.push_back(traj.error().message);
    } else {
      est = *traj;
    }
    for (const char* name : {"diagnostics.json", "registration.json", "map.json"}) {
      if (fs::exists(dir / name)) {
        map_html += "<details><summary>" + std::string(name) + "</summary><pre>" +
                    html_escape(read_text(dir / name)) + "</pre></details>\n";
      }
    }
    if (fused && !est.empty()) {
      // The trajectory over the map seen from above: estimate in red, truth in blue.
      RenderStats s;
      RgbImage img = top_view(*fused, in, s);
      auto path_px = [&](const Trajectory& t, const Isometry& to_map, Rgb c, float width,
                         std::vector<Eigen::Vector3d>& in_map) {
        for (std::size_t i = 0; i < t.size(); ++i) {
          const Eigen::Vector3d p = to_map * t[i].T.translation();
          in_map.push_back(p);
          const Eigen::Vector2f px = top_view_pixel(s, img, static_cast<float>(p.x()),
                                                    static_cast<float>(p.y()));
          draw_disc(img, px, 1.6f * width, c);
          if (i > 0) {
            const Eigen::Vector3d q = to_map * t[i - 1].T.translation();
            draw_line(img, top_view_pixel(s, img, static_cast<float>(q.x()),
                                          static_cast<float>(q.y())),
                      px, c, static_cast<int>(width));
          }
        }
      };
      Trajectory truth;
      if (in.poses_truth) {
        auto t = read_tum(*in.poses_truth);
        if (!t) {
          f.notes.push_back(t.error().message);
        } else {
          truth = *t;
        }
      }
      if (!truth.empty()) {
        // Express the truth in the estimate's map frame through the first matched pose.
        const StampedPose* first = &truth.front();
        for (const auto& p : truth) {
          if (std::abs(p.t_s - est.front().t_s) < std::abs(first->t_s - est.front().t_s)) first = &p;
        }
        // The truth wide underneath, the estimate narrow on top: both stay visible.
        path_px(truth, est.front().T * first->T.inverse(), Rgb{30, 90, 230}, 8.0f, viewer.truth);
      }
      path_px(est, Isometry::Identity(), Rgb{220, 30, 30}, 3.0f, viewer.trajectory);
      const std::string rel = "img/trajectory.png";
      files.images.emplace_back(rel, std::move(img));
      f.images.push_back(rel);
      traj_html += figure(rel, truth.empty()
                                   ? "Estimated trajectory (red) over the map"
                                   : "Estimated trajectory (red) and the truth (blue)");
      if (!truth.empty()) {
        auto e = compare_trajectories(est, truth);
        if (!e) {
          f.notes.push_back("trajectory vs truth: " + e.error().message);
        } else {
          f.poses_matched = e->matched;
          f.ate_rmse_m = e->ate_rmse_m;
          f.ate_aligned_rmse_m = e->ate_aligned_rmse_m;
          f.rpe_trans_max_m = e->rpe_trans_max_m;
          f.rpe_rot_max_deg = e->rpe_rot_max_deg;
          f.rpe_trans_rmse_m = e->rpe_trans_rmse_m;
          f.rpe_rot_rmse_deg = e->rpe_rot_rmse_deg;
          traj_html += "<table><tr><th>pair</th><th>translation error (cm)</th>"
                       "<th>rotation error (deg)</th></tr>\n";
          for (std::size_t i = 0; i < e->rpe.size(); ++i) {
            traj_html += "<tr><td>" + std::to_string(i) + " &rarr; " + std::to_string(i + 1) +
                         "</td><td class=\"num\">" + fmt(100.0 * e->rpe[i].translation_m, 2) +
                         "</td><td class=\"num\">" + fmt(e->rpe[i].rotation_deg, 3) +
                         "</td></tr>\n";
          }
          traj_html += "</table>\n";
        }
      }
    }
  }
}

// Step 3: the pose graph over the map (graph.tsv): sequential and window edges grey, loop
// closures green, rejected edges magenta, flagged poses orange.
void gather_graph(const ReportInputs& in, ReportFigures& f, const Result<Cloud>& fused, ViewerScene& viewer,
                  std::string& traj_html, OutputFiles& files) {
  if (in.map_dir && fs::exists(fs::path(*in.map_dir) / "graph.tsv")) {
    std::vector<GraphPose>& poses = viewer.poses;
    std::vector<GraphEdge>& edges = viewer.edges;
    std::istringstream gs(read_text(fs::path(*in.map_dir) / "graph.tsv"));
    std::string line;
    while (std::getline(gs, line)) {
      std::istringstream ls(line);
      std::string tag;
      ls >> tag;
      if (tag == "pose") {
        std::size_t idx = 0;
        int sweep = 0, placed = 0, flagged = 0;
        double x = 0, y = 0, z = 0;
        ls >> idx >> sweep >> x >> y >> z >> placed >> flagged;
        std::string reasons;
        std::getline(ls, reasons);
        if (!ls && !ls.eof()) continue;
        if (poses.size() <= idx) poses.resize(idx + 1);
        poses[idx] = {Eigen::Vector3d(x, y, z), placed != 0, flagged != 0};
        if (flagged || !placed) {
          const auto b = reasons.find_first_not_of(" \t");
          f.flagged_poses.push_back("sweep " + std::to_string(sweep) + ": " +
                                    (b == std::string::npos ? std::string("flagged") : reasons.substr(b)));
        }
      } else if (tag == "edge") {
        GraphEdge e;
        std::string verdict;
        int ig = 0, rj = 0;
        ls >> e.kind >> verdict >> ig >> rj >> e.from >> e.to;
        if (!ls) continue;
        e.in_graph = ig != 0;
        e.rejected = rj != 0;
        edges.push_back(e);
      }
    }
    f.graph_poses = poses.size();
    f.graph_flagged = f.flagged_poses.size();
    f.graph_loops = static_cast<std::size_t>(std::count_if(edges.begin(), edges.end(), [](const GraphEdge& e) {
      return e.kind == "loop" && e.in_graph && !e.rejected;
    }));
    f.graph_rejected = static_cast<std::size_t>(std::count_if(edges.begin(), edges.end(), [](const GraphEdge& e) {
      return e.rejected && e.kind != "odometry";
    }));
    if (fused && !poses.empty()) {
      RenderStats st;
      RgbImage img = top_view(*fused, in, st);
      const auto px = [&](int i) {
        const Eigen::Vector3d& p = poses[static_cast<std::size_t>(i)].p;
        return top_view_pixel(st, img, static_cast<float>(p.x()), static_cast<float>(p.y()));
      };
      const auto valid = [&](int i) { return i >= 0 && static_cast<std::size_t>(i) < poses.size() && poses[static_cast<std::size_t>(i)].placed; };
      // Rejected first (underneath), then the graph's edges, loop closures on top.
      for (int pass = 0; pass < 3; ++pass) {
        for (const auto& e : edges) {
          if (!valid(e.from) || !valid(e.to) || e.kind == "odometry") continue;
          const bool loop = e.kind == "loop" || e.kind == "injected";
          if (pass == 0 && e.rejected && loop) draw_line(img, px(e.from), px(e.to), Rgb{220, 0, 220}, 2);
          if (pass == 0 && e.rejected && !loop) draw_line(img, px(e.from), px(e.to), Rgb{220, 0, 220}, 1);
          if (pass == 1 && e.in_graph && !loop) draw_line(img, px(e.from), px(e.to), Rgb{60, 60, 60}, e.kind == "sequential" ? 3 : 1);
          if (pass == 2 && e.in_graph && loop) draw_line(img, px(e.from), px(e.to), Rgb{0, 170, 60}, 3);
        }
      }
      for (std::size_t i = 0; i < poses.size(); ++i) {
        if (!poses[i].placed) continue;
        draw_disc(img, px(static_cast<int>(i)), poses[i].flagged ? 7.0f : 4.0f,
                  poses[i].flagged ? Rgb{255, 140, 0} : Rgb{30, 30, 30});
      }
      const std::string rel = "img/graph.png";
      files.images.emplace_back(rel, std::move(img));
      f.images.push_back(rel);
      traj_html += figure(rel, "The pose graph over the map: edges in the graph grey (sequential thick, window thin), "
                               "loop closures green, rejected edges magenta, flagged poses orange");
    }
    if (!f.flagged_poses.empty()) {
      traj_html += "<p class=\"note\">Flagged poses (their place in the map is uncertain):</p><ul>\n";
      for (const auto& fp : f.flagged_poses) traj_html += "<li class=\"note\">" + html_escape(fp) + "</li>\n";
      traj_html += "</ul>\n";
    }
  }
}

// Step 4: the 3D viewer over all of it, at the head of the map section; the static renders
// stay below it (and are its fallback without WebGL).
void add_viewer(const ReportInputs& in, ReportFigures& f, const Result<Cloud>& fused, ViewerScene& viewer,
                std::string& map_html, OutputFiles& files) {
  if (fused && in.viewer) {
    viewer.map = &*fused;
    ViewerOptions vo;
    vo.max_points = in.viewer_max_points;
    vo.three_dir = in.three_js_dir;
    ViewerFigures vf;
    if (auto v = make_viewer(viewer, vo, &vf); !v) {
      f.notes.push_back("3D viewer: " + v.error().message);
    } else {
      map_html = v->html + map_html;
      for (auto& file : v->files.texts) files.texts.push_back(std::move(file));
      f.viewer_points = vf.shown_points;
      f.viewer_voxel_m = vf.voxel_m;
    }
  }
}

// Step 6: the logs' message counts by channel, and their problems.
void gather_logs(const ReportInputs& in, ReportFigures& f, std::string& logs_html) {
  for (const auto& path : in.logs) {
    LogReadOptions o;
    o.keep_image_data = false;
    auto log = read_log(path, o);
    if (!log) {
      f.notes.push_back(log.error().message);
      continue;
    }
    f.log_messages.emplace_back(path, log->events);
    logs_html += "<h3>" + html_escape(fs::path(path).filename().string()) + "</h3><table>"
                 "<tr><th>channel</th><th>messages</th></tr>\n";
    for (const auto& [ch, st] : log->channels) {
      logs_html += "<tr><td>" + html_escape(ch) + "</td><td class=\"num\">" +
                   std::to_string(st.count) + "</td></tr>\n";
    }
    logs_html += "</table>\n";
    for (const auto& p : log->problems) logs_html += "<p class=\"note\">" + html_escape(describe(p)) + "</p>\n";
  }
}

// The figures table, from the figures alone.
std::vector<Row> figure_rows(const ReportFigures& f, const ReportInputs& in) {
  std::vector<Row> rows;
  for (const auto& [path, n] : f.log_messages) {
    rows.push_back({"messages recorded", std::to_string(n), fs::path(path).filename().string()});
  }
  if (f.calib_method) rows.push_back({"calibration method", *f.calib_method, ""});
  if (f.n_correspondences) {
    rows.push_back({"correspondences", std::to_string(*f.n_correspondences), "targets x captures"});
  }
  if (f.rms_px) rows.push_back({"reprojection RMS", fmt(*f.rms_px, 3) + " px", ""});
  if (f.heldout_rms_px) {
    rows.push_back({"held-out reprojection RMS", fmt(*f.heldout_rms_px, 3) + " px",
                    "each target predicted by a fit without it (pnp: without its capture)"});
  }
  if (f.calib_errors && f.calib_errors->laser_translation_m) {
    rows.push_back({"calibration translation error", fmt(100.0 * *f.calib_errors->laser_translation_m, 2) + " cm",
                    "the camera against the laser vs the simulator's truth (on the arm: " +
                        fmt(100.0 * f.calib_errors->arm_translation_m, 2) + " cm)"});
    rows.push_back({"calibration rotation error", fmt(*f.calib_errors->laser_rotation_deg, 3) + " deg",
                    "the camera against the laser (on the arm: " + fmt(f.calib_errors->arm_rotation_deg, 3) +
                        " deg)"});
  } else if (f.calib_translation_error_m) {
    rows.push_back({"calibration translation error", fmt(100.0 * *f.calib_translation_error_m, 2) +
                    " cm", "camera position vs the simulator's truth"});
    rows.push_back({"calibration rotation error", fmt(*f.calib_rotation_error_deg, 3) + " deg",
                    "vs the simulator's truth"});
  }
  if (f.rig) {
    rows.push_back({"rig calibration", "encoder " + fmt(f.rig->encoder_offset_deg, 3) + " deg, backlash " +
                                           fmt(f.rig->backlash_deg, 3) + " deg",
                    "mount moved " + fmt(f.rig->mount_translation_mm, 2) + " mm / " +
                        fmt(f.rig->mount_rotation_deg, 3) + " deg; " + std::to_string(f.rig->held.size()) +
                        " quantities held (see the rig section)"});
    rows.push_back({"planes' flatness (point-to-plane RMS)", fmt(*f.rig->rms_mm, 2) + " mm",
                    "nominal rig " + fmt(*f.rig->rms_nominal_mm, 2) + " mm"});
  }
  if (f.map_points) {
    rows.push_back({"points in the map", std::to_string(*f.map_points), ""});
    rows.push_back({"coloured points", std::to_string(*f.map_coloured_points), ""});
  }
  if (f.viewer_points) {
    rows.push_back({"points in the 3D viewer", std::to_string(*f.viewer_points),
                    *f.viewer_voxel_m > 0.0
                        ? "one per voxel of " + fmt(100.0 * *f.viewer_voxel_m, 1) + " cm (the map has more than " +
                              std::to_string(in.viewer_max_points) + ")"
                        : "every point of the map"});
  }
  if (f.graph_poses) {
    rows.push_back({"poses in the graph", std::to_string(*f.graph_poses),
                    std::to_string(*f.graph_loops) + " loop closures, " + std::to_string(*f.graph_rejected) +
                        " edges rejected"});
    rows.push_back({"flagged poses", std::to_string(*f.graph_flagged),
                    *f.graph_flagged ? "see the trajectory section: these poses may be wrong" : "every pose verified"});
  }
  if (f.ate_rmse_m) {
    rows.push_back({"trajectory ATE (RMSE)", fmt(100.0 * *f.ate_rmse_m, 2) + " cm",
                    std::to_string(*f.poses_matched) +
                        " poses matched to the truth, in the first pose's frame"});
    rows.push_back(
        {"trajectory ATE after rigid alignment", fmt(100.0 * *f.ate_aligned_rmse_m, 2) + " cm",
         "a turn of the laser about the vertical on the robot, which sweeps alone cannot observe, "
         "turns the whole trajectory: the figure above holds it, this one does not"});
    rows.push_back({"relative pose error, worst pair",
                    fmt(100.0 * *f.rpe_trans_max_m, 2) + " cm, " + fmt(*f.rpe_rot_max_deg, 3) +
                        " deg",
                    "RMSE " + fmt(100.0 * *f.rpe_trans_rmse_m, 2) + " cm, " +
                        fmt(*f.rpe_rot_rmse_deg, 3) + " deg"});
  }

  return rows;
}

// The page, from the figures and the sections' HTML.
struct Sections {
  std::string calib, map, traj, rig, logs;
};
std::string page_html(const ReportInputs& in, const ReportFigures& f, const std::vector<Row>& rows,
                      const Sections& sec) {
  std::string page;
  page += "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" +
          html_escape(in.title) + "</title>\n<style>\n"
          "body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}\n"
          "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;padding:4px 10px}\n"
          "th{background:#f0f0f0}td.num{text-align:right;font-family:monospace}\n"
          "figure{display:inline-block;margin:0.5em;vertical-align:top}\n"
          "figure img{max-width:520px;border:1px solid #ddd}figcaption{font-size:90%;color:#555}\n"
          ".note{color:#a40}pre{background:#f7f7f7;padding:8px;overflow:auto;max-height:30em}\n"
          ".viewer{margin:1em 0}.viewer-canvas{width:100%;height:560px;border:1px solid #ddd}\n"
          ".viewer-canvas canvas{display:block}.viewer-bar{margin:0.3em 0}.viewer-bar label{margin-right:1em}\n"
          ".viewer-fallback img{max-width:100%;border:1px solid #ddd}.viewer-info{font-size:90%;color:#555}\n"
          "</style></head>\n<body>\n<h1>" +
          html_escape(in.title) + "</h1>\n<h2>Figures</h2>\n" + table(rows);
  for (const auto& n : f.notes) page += "<p class=\"note\">" + html_escape(n) + "</p>\n";
  if (!sec.map.empty()) page += "<h2>Map</h2>\n" + sec.map;
  if (!sec.traj.empty()) page += "<h2>Trajectory</h2>\n" + sec.traj;
  if (!sec.rig.empty()) {
    page += "<h2>Rig</h2>\n<p>The laser's mount on the arm, the tilt encoder's offset and the gears' backlash, "
            "from the sweeps' planes (lasercam calibrate-rig, docs/rig-calibration.md), and what they change.</p>\n" +
            sec.rig;
  }
  if (!sec.calib.empty()) {
    page += "<h2>Calibration</h2>\n<p>Detected targets, matches, reprojected 3D centroids and "
            "their residuals; the laser intensity image.</p>\n" + sec.calib;
  }
  if (!sec.logs.empty()) page += "<h2>Logs</h2>\n" + sec.logs;
  // Marks the page once every image has loaded (the browser test reads it).
  page += "<script>\nwindow.addEventListener('load',function(){var im=document.images,ok=0;"
          "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
          "document.body.setAttribute('data-images',ok+'/'+im.length);});\n</script>\n";
  page += "</body></html>\n";

  return page;
}

}  // namespace

// Gathering, in memory: 1. the calibration; 2. the map and trajectory; 3. the pose graph;
// 4. the 3D viewer; 5. the rig's calibration (after the figures it sets beside the nominal
// rig's); 6. the logs. Then 7. the figures table and the page from the figures, and 8. one
// step that writes every file. The output folder is checked first, before the work.
Result<ReportFigures> write_report(const ReportInputs& in) {
  std::error_code ec;
  fs::create_directories(fs::path(in.out_dir) / "img", ec);
  if (ec) return fail(in.out_dir, ": cannot create: ", ec.message());
  ReportFigures f;
  Sections sec;
  OutputFiles files;  // relative to out_dir: img/*.png, viewer/*, report.html
  gather_calibration(in, f, sec.calib, files);
  Result<Cloud> fused = fail("no map");  // the fused map: its views, the plots, the viewer
  ViewerScene viewer;
  gather_map(in, f, fused, viewer, sec.map, sec.traj, files);
  gather_graph(in, f, fused, viewer, sec.traj, files);
  add_viewer(in, f, fused, viewer, sec.map, files);
  sec.rig = detail::rig_section(in, f, files);
  gather_logs(in, f, sec.logs);

  files.texts.emplace_back("report.html", page_html(in, f, figure_rows(f, in), sec));
  if (auto w = write_files(in.out_dir, files); !w) return tl::unexpected(w.error());
  return f;
}

std::string summary_text(const ReportFigures& f, const ReportInputs& in) {
  std::ostringstream s;
  for (const auto& [path, n] : f.log_messages) {
    s << "  messages recorded:      " << n << " in " << path << "\n";
  }
  if (f.rig) {
    s << "  rig calibration:        encoder offset " << fmt(f.rig->encoder_offset_deg, 3) << " deg, backlash "
      << fmt(f.rig->backlash_deg, 3) << " deg, mount moved " << fmt(f.rig->mount_translation_mm, 2) << " mm / "
      << fmt(f.rig->mount_rotation_deg, 3) << " deg; planes' RMS " << fmt(*f.rig->rms_nominal_mm, 2) << " -> "
      << fmt(*f.rig->rms_mm, 2) << " mm; " << f.rig->held.size() << " held\n";
    if (f.rig->calibrated_vs_truth) {
      const RigDifference& a = *f.rig->nominal_vs_truth;
      const RigDifference& b = *f.rig->calibrated_vs_truth;
      s << "  rig vs simulator truth: about the axis " << fmt(a.about_axis_deg, 3) << " -> " << fmt(b.about_axis_deg, 3)
        << " deg, across " << fmt(a.across_axis_deg, 3) << " -> " << fmt(b.across_axis_deg, 3) << " deg, backlash "
        << fmt(a.backlash_deg, 3) << " -> " << fmt(b.backlash_deg, 3) << " deg, translation "
        << fmt(1e3 * a.translation_m, 2) << " -> " << fmt(1e3 * b.translation_m, 2) << " mm (nominal -> calibrated)\n";
    }
  }
  if (f.calib_errors && f.calib_errors->laser_translation_m) {
    s << "  calibration error:      " << fmt(100.0 * *f.calib_errors->laser_translation_m, 2) << " cm, "
      << fmt(*f.calib_errors->laser_rotation_deg, 3) << " deg, the camera against the laser (on the arm "
      << fmt(100.0 * f.calib_errors->arm_translation_m, 2) << " cm, " << fmt(f.calib_errors->arm_rotation_deg, 3)
      << " deg; vs simulator truth)";
    if (f.heldout_rms_px) s << ", held-out " << fmt(*f.heldout_rms_px, 2) << " px";
    s << "\n";
  } else if (f.calib_translation_error_m) {
    s << "  calibration error:      " << fmt(100.0 * *f.calib_translation_error_m, 2) << " cm, "
      << fmt(*f.calib_rotation_error_deg, 3) << " deg (vs simulator truth)";
    if (f.heldout_rms_px) s << ", held-out " << fmt(*f.heldout_rms_px, 2) << " px";
    s << "\n";
  }
  if (f.ate_rmse_m) {
    s << "  trajectory error:       ATE " << fmt(100.0 * *f.ate_rmse_m, 2) << " cm (aligned "
      << fmt(100.0 * *f.ate_aligned_rmse_m, 2) << " cm), worst pair "
      << fmt(100.0 * *f.rpe_trans_max_m, 2) << " cm / " << fmt(*f.rpe_rot_max_deg, 3) << " deg\n";
  }
  if (f.nominal_rig_calib_errors || f.nominal_rig_ate_rmse_m) {
    s << "  with the nominal rig:  ";
    if (const auto& e = f.nominal_rig_calib_errors; e && e->laser_translation_m) {
      s << " calibration " << fmt(100.0 * *e->laser_translation_m, 2) << " cm, " << fmt(*e->laser_rotation_deg, 3)
        << " deg (on the arm " << fmt(100.0 * e->arm_translation_m, 2) << " cm, " << fmt(e->arm_rotation_deg, 3)
        << " deg)";
      if (f.nominal_rig_heldout_rms_px) s << ", held-out " << fmt(*f.nominal_rig_heldout_rms_px, 2) << " px";
      s << ";";
    }
    if (f.nominal_rig_ate_rmse_m) {
      s << " ATE " << fmt(100.0 * *f.nominal_rig_ate_rmse_m, 2) << " cm (aligned "
        << fmt(100.0 * *f.nominal_rig_ate_aligned_rmse_m, 2) << " cm), worst pair "
        << fmt(100.0 * *f.nominal_rig_rpe_trans_max_m, 2) << " cm / "
        << fmt(*f.nominal_rig_rpe_rot_max_deg, 3) << " deg";
    }
    s << "\n";
  }
  if (f.map_points) {
    s << "  points in the map:      " << *f.map_points << " (" << *f.map_coloured_points
      << " coloured)\n";
  }
  if (f.viewer_points) {
    s << "  3D viewer:              " << *f.viewer_points << " points";
    if (*f.viewer_voxel_m > 0.0) s << ", one per " << fmt(100.0 * *f.viewer_voxel_m, 1) << " cm voxel";
    s << "\n";
  }
  if (f.graph_poses) {
    s << "  pose graph:             " << *f.graph_poses << " poses, " << *f.graph_loops << " loop closures, "
      << *f.graph_rejected << " edges rejected, " << *f.graph_flagged << " poses flagged\n";
    for (const auto& p : f.flagged_poses) s << "  FLAGGED " << p << "\n";
  }
  s << "  report:                 " << (fs::path(in.out_dir) / "report.html").string() << "\n";
  for (const auto& n : f.notes) s << "  note: " << n << "\n";
  return s.str();
}

}  // namespace lasercam::ws

// `lasercam map LOG --calib calib.yaml --out DIR [--rig RIG.toml]`: the whole chain on a log.
//
//   sweeps (arm frame at each image's tilt) -> colour each sweep with its image (capture =
//   sweep index) -> into the robot base: T_base_arm(tilt) -> the map graph (ws/mapping.hpp:
//   each sweep against its predecessors, loop closures, the robust pose graph, a verdict on
//   every constraint) -> T_map_base per placed sweep (map = the first sweep's base) ->
//   merged map -> colour fusion over the captures.
//
// Writes DIR/map.pcd, DIR/map.ply, DIR/trajectory.tum (one pose per placed sweep, stamped
// with the sweep's start utime in seconds), DIR/map.json (per sweep, the graph: poses with
// status and uncertainty, edges with verdicts and residuals), DIR/pairs.jsonl (per edge
// registration diagnostics) and DIR/map_unfused.pcd (before gain compensation and fusion).
// --format FMT[,FMT...] (pcd, ply, las) chooses the map's formats, DIR/map.FMT for each; the
// default is pcd,ply (`lasercam report` reads map.pcd and map_unfused.pcd, which is always PCD).
// Exit 6 when the map was written but some poses are flagged.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <filesystem>
#include <fstream>

#include "cloud_option.hpp"
#include "commands.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/colour.hpp"
#include "lasercam/ws/fusion.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/session.hpp"
#include "lasercam/ws/sweeps.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::string log;
  std::string calib;
  std::string out;
  std::string rig;
  std::string method = "planes+icp";
  float fusion_radius = 0.05f;
  bool no_fusion = false;
  bool no_gain_compensation = false;
  int window = 3;
  bool no_loop_closure = false;
  bool no_odometry = false;
  std::vector<std::string> formats = {"pcd", "ply"};
} opts;

struct SweepInfo {
  int id = -1;
  std::size_t points = 0;
  std::size_t coloured = 0;
  bool has_image = false;
  std::string colour_problem;
};

int run(const GlobalOptions& g) {
  const auto method = ws::parse_method(opts.method);
  if (!method) throw CommandError(exit_code::kUsage, "--method: expected planes, icp or planes+icp, got '" + opts.method + "'");
  if (opts.formats.empty()) throw CommandError(exit_code::kUsage, "--format: give at least one of pcd, ply, las");
  std::vector<std::string> map_files;  // map.EXT per --format
  for (const auto& f : opts.formats) map_files.push_back(std::string("map.") + ws::cloud_extension(cloud_format_option(f)));
  const std::string unfused_file = "map_unfused.pcd";
  StageClock clock;
  clock.start("read");
  auto cal = ws::read_calibration(opts.calib);
  if (!cal) throw CommandError(exit_code::kBadInput, cal.error().message);
  ws::SessionOptions so;
  so.rig_path = opts.rig;
  so.before_assembly = [&](const ws::Log&) { clock.start("assembly"); };
  auto session = ws::open_session(opts.log, so);
  if (!session) throw CommandError(exit_code::kBadInput, session.error().message);
  const ws::Log& log = session->log;
  const ws::SweepSet& set = session->sweeps;
  std::error_code ec;
  std::filesystem::create_directories(opts.out, ec);
  if (ec) throw CommandError(exit_code::kFailure, opts.out + ": " + ec.message());

  // Colour, then into the base frame at the sweep's reference tilt.
  std::vector<ws::Cloud> base;
  std::vector<SweepInfo> info(set.sweeps.size());
  clock.start("colour");
  {
    Progress p("colour", set.sweeps.size(), g);
    for (std::size_t k = 0; k < set.sweeps.size(); ++k) {
      const ws::Sweep& sw = set.sweeps[k];
      info[k].id = sw.id;
      auto colour = ws::colour_sweep(set, k, *cal, opts.calib);
      if (!colour) throw CommandError(exit_code::kBadInput, colour.error().message);
      info[k].has_image = colour->has_image;
      info[k].colour_problem = colour->skipped;
      if (colour->coloured) info[k].coloured = colour->coloured->stats.n_coloured;
      ws::Cloud c = ws::in_base_frame(sw, colour->coloured ? std::move(colour->coloured->cloud) : sw.cloud);
      info[k].points = c.size();
      base.push_back(std::move(c));
      p.update(k + 1);
    }
  }

  ws::MappingOptions mo;
  mo.registration.method = *method;
  mo.window = opts.window;
  mo.loop_closure = !opts.no_loop_closure;
  mo.viewpoint = ws::laser_viewpoint(set.rig);
  // Odometry (ODOMETRY, docs/odometry.md): the reading at each sweep's middle.
  const std::vector<std::optional<ws::OdometryPose>> odometry =
      opts.no_odometry ? std::vector<std::optional<ws::OdometryPose>>{} : ws::odometry_at_sweeps(log, set.sweeps);
  struct ProgressState {
    const GlobalOptions* g;
    StageClock* clock;
    std::unique_ptr<Progress> bar;
    std::string stage;
  } ps{&g, &clock, nullptr, ""};
  const ws::MapGraph graph = ws::build_map_graph(
      base, odometry, mo,
      [](void* u, const char* stage, std::size_t done, std::size_t total) {
        auto* s = static_cast<ProgressState*>(u);
        if (s->stage != stage) {
          s->bar = std::make_unique<Progress>(stage, total, *s->g);
          s->stage = stage;
          s->clock->start(stage);  // register, loops, graph
        }
        s->bar->update(done);
      },
      &ps);
  ps.bar.reset();

  clock.start("merge");
  ws::Trajectory traj;
  ws::Cloud map;
  std::vector<int> ids;
  for (const auto& sw : set.sweeps) ids.push_back(sw.id);
  for (std::size_t k = 0; k < base.size(); ++k) {
    if (!graph.poses[k].placed) continue;
    traj.push_back({static_cast<double>(set.sweeps[k].start_utime) * 1e-6, graph.T_map_base[k]});
    map.append(base[k], graph.T_map_base[k].matrix().cast<float>());
  }
  map.row.clear();
  map.col.clear();
  map.grid_rows = map.grid_cols = 0;

  const std::string dir = opts.out;
  auto write_or_throw = [](const Result<void>& r) {
    if (!r) throw CommandError(exit_code::kFailure, r.error().message);
  };
  // The merged map before any colour processing, for comparison (the report shows both).
  clock.start("write");
  write_or_throw(ws::write_pcd(dir + "/" + unfused_file, map));

  // Lighting changes between captures (the paper's colour bands): one gain per capture,
  // estimated where captures overlap, before fusion.
  ws::CaptureGains gains;
  const bool gain_compensated = !opts.no_gain_compensation && map.has_colour() && map.has_capture();
  if (gain_compensated) {
    clock.start("gains");
    ws::GainOptions go;
    go.radius_m = opts.fusion_radius;
    gains = ws::estimate_gains(map, go);
    map = ws::apply_gains(map, gains);
  }

  ws::FusionStats fs;
  const bool fused = !opts.no_fusion && map.has_colour();
  if (fused) {
    clock.start("fusion");
    ws::FusionOptions fo;
    fo.radius_m = opts.fusion_radius;
    map = ws::fuse(map, fo, &fs);
  }

  clock.start("write");
  std::string written;  // for the summary: "map.pcd,map.ply,map_unfused.pcd"
  for (const auto& f : map_files) {
    write_or_throw(ws::write_cloud(dir + "/" + f, map));
    written += f + ",";
  }
  written += unfused_file;
  write_or_throw(ws::write_tum(dir + "/trajectory.tum", traj));
  clock.stop();  // left out: map.json, pairs.jsonl and graph.tsv, small and written last
  {
    std::ofstream js(dir + "/map.json");
    if (!js) throw CommandError(exit_code::kFailure, dir + "/map.json: cannot write");
    ws::JsonWriter j(js);
    j.begin_object();
    j.key("log").value(opts.log);
    j.key("calibration").value(opts.calib);
    j.key("method").value(ws::method_name(mo.registration.method));
    j.key("rig_source").value(set.rig_source);
    j.key("odometry_messages").value(static_cast<double>(log.odometry.size()));
    j.key("odometry_used").value(graph.odometry);
    j.key("map_points").value(static_cast<double>(map.size()));
    j.key("fused").value(fused);
    j.key("gain_compensated").value(gain_compensated);
    if (gain_compensated) {
      j.key("capture_gains").begin_array();
      for (const auto& g3 : gains.gain) {
        j.begin_array();
        for (int c = 0; c < 3; ++c) j.value(static_cast<double>(g3[c]));
        j.end_array();
      }
      j.end_array();
    }
    if (fused) {
      j.key("fusion").begin_object();
      j.key("radius_m").value(static_cast<double>(opts.fusion_radius));
      j.key("coloured_in").value(static_cast<double>(fs.n_coloured_in));
      j.key("coloured_out").value(static_cast<double>(fs.n_coloured_out));
      j.key("mean_neighbours").value(fs.mean_neighbours);
      j.end_object();
    }
    j.key("stage_seconds").begin_object();
    for (const auto& st : clock.stages()) j.key(st.name).value(st.seconds);
    j.end_object();
    j.key("stage_cpu_seconds").begin_object();
    for (const auto& st : clock.stages()) j.key(st.name).value(st.cpu_seconds);
    j.end_object();
    j.key("total_seconds").value(clock.total_seconds());
    j.key("total_cpu_seconds").value(clock.total_cpu_seconds());
    j.key("peak_rss_bytes").value(peak_rss_bytes());
    j.key("sweeps").begin_array();
    for (const auto& s : info) {
      j.begin_object();
      j.key("id").value(static_cast<double>(s.id));
      j.key("points").value(static_cast<double>(s.points));
      j.key("image").value(s.has_image);
      j.key("coloured").value(static_cast<double>(s.coloured));
      if (!s.colour_problem.empty()) j.key("colour_problem").value(s.colour_problem);
      j.end_object();
    }
    j.end_array();
    j.key("problems").begin_array();
    for (const auto& p : set.problems) j.value(p);
    for (const auto& p : graph.problems) j.value(p);
    j.end_array();
    ws::write_graph_json(j, graph, ids);
    j.end_object();
    js << "\n";
    // Per-edge registration diagnostics, one JSON object per line (the register command's).
    std::ofstream pj(dir + "/pairs.jsonl");
    for (const auto& e : graph.edges) {
      if (e.kind == ws::EdgeKind::kOdometry || e.kind == ws::EdgeKind::kInjected) continue;
      ws::JsonWriter line(pj, false);  // one object, then the writer's newline
      line.begin_object()
          .field("source_sweep", ids[static_cast<std::size_t>(e.to)])
          .field("target_sweep", ids[static_cast<std::size_t>(e.from)])
          .field("kind", ws::edge_kind_name(e.kind))
          .field("verdict", ws::verdict_name(e.verdict));
      line.key("result");
      ws::write_json(line, e.registration);
      line.end_object();
    }
  }
  {
    std::ofstream gt(dir + "/graph.tsv");
    gt << ws::graph_tsv(graph, ids);
    if (!gt) throw CommandError(exit_code::kFailure, dir + "/graph.tsv: cannot write");
  }

  const std::size_t flagged = graph.flagged_poses();
  if (!g.quiet) {
    for (const auto& p : set.problems) std::fprintf(stderr, "sweeps: %s\n", p.c_str());
    for (const auto& p : graph.problems) std::fprintf(stderr, "map: %s\n", p.c_str());
    for (const auto& e : graph.edges) {
      if (e.kind != ws::EdgeKind::kSequential) continue;
      std::string flags;
      for (const auto& f : e.flags) flags += " " + f;
      std::fprintf(stderr, "sweep %d -> %d: %s%s, overlap %.3f, ambiguity %.2f, rmse %.4f m, residual %.3f m %.2f deg%s\n",
                   ids[static_cast<std::size_t>(e.to)], ids[static_cast<std::size_t>(e.from)], ws::verdict_name(e.verdict),
                   flags.c_str(), e.evidence.overlap, e.evidence.ambiguity, e.evidence.inlier_rmse_m, e.residual_m,
                   e.residual_deg, e.rejected ? " (rejected)" : "");
    }
    for (std::size_t k = 0; k < graph.poses.size(); ++k)
      for (const auto& r : graph.poses[k].reasons)
        std::fprintf(stderr, "sweep %d FLAGGED: %s\n", ids[k], r.c_str());
    std::fprintf(stderr, "stages: %s; peak memory %.0f MB\n", clock.summary().c_str(), peak_rss_bytes() / 1e6);
    std::printf("%zu sweeps (%zu placed, %zu flagged), %zu map points%s; graph: %zu sequential, %zu window, "
                "%zu loop closures, %zu odometry edges, %zu rejected: wrote %s/{%s,"
                "trajectory.tum,map.json,pairs.jsonl,graph.tsv}\n",
                base.size(), graph.placed_poses(), flagged, map.size(), fused ? " (colours fused)" : "",
                graph.count(ws::EdgeKind::kSequential, true), graph.count(ws::EdgeKind::kWindow, true),
                graph.count(ws::EdgeKind::kLoop, true), graph.count(ws::EdgeKind::kOdometry, true),
                static_cast<std::size_t>(std::count_if(graph.edges.begin(), graph.edges.end(),
                                                       [](const ws::GraphEdge& e) { return e.rejected; })),
                dir.c_str(), written.c_str());
  }
  if (flagged > 0)
    throw CommandError(exit_code::kUncertain, std::to_string(flagged) + " of " + std::to_string(base.size()) +
                                                  " sweep poses are flagged (not placed, or held only by ambiguous, "
                                                  "degenerate or poorly overlapping constraints): see " + dir + "/map.json");
  return exit_code::kOk;
}

const Registration reg{{
    "map",
    "Sweeps, colour, registration, merged map and colour fusion from a log",
    [](CLI::App& c) {
      c.add_option("LOG", opts.log, "lcm-logger file")->required();
      c.add_option("--calib", opts.calib, "Calibration YAML (calibrate's output, or the simulator's rig.yaml)")->required();
      c.add_option("--out", opts.out, "Output folder")->required();
      c.add_option("--rig", opts.rig, "Rig TOML overriding the log's LASERCAM_RIG");
      c.add_option("--method", opts.method, "planes, icp or planes+icp")->capture_default_str();
      c.add_option("--fusion-radius", opts.fusion_radius, "Colour fusion radius, m")->capture_default_str();
      c.add_flag("--no-fusion", opts.no_fusion, "Keep each point's own colour");
      c.add_option("--window", opts.window, "Register each sweep against this many earlier sweeps")
          ->capture_default_str()->check(CLI::Range(1, 20));
      c.add_flag("--no-loop-closure", opts.no_loop_closure, "Do not look for loop closures");
      c.add_flag("--no-odometry", opts.no_odometry, "Ignore the log's ODOMETRY (register from the sweeps alone)");
      c.add_flag("--no-gain-compensation", opts.no_gain_compensation,
                 "Do not equalise the captures' lighting before fusion");
      c.add_option("--format", opts.formats,
                   "Map formats, comma separated: pcd, ply, las (map.FMT each; the report reads map.pcd)")
          ->delimiter(',')
          ->capture_default_str();
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

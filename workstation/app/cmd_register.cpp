// `lasercam register CLOUD... --out trajectory.tum [--method planes|icp|planes+icp]`:
// the map graph over the clouds (ws/mapping.hpp: each cloud against its predecessors, loop
// closures, the robust pose graph, a verdict on every constraint) and the pose of every
// placed cloud in the first one's frame (TUM), plus the consecutive pairs' diagnostics and
// the graph as JSON. Exit 1 if a consecutive pair did not converge, 6 if a pose is flagged.
#include <fstream>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"
#include "lasercam/ws/json.hpp"
#include "lasercam/ws/mapping.hpp"
#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/trajectory.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::vector<std::string> clouds;
  std::string out;
  std::string json;
  std::string method = "planes+icp";
  double cell_m = 0.3;
  double coarse_cell_m = 1.0;
  double source_voxel_m = 0.1;
  int window = 3;
  bool no_loop_closure = false;
} opts;

std::string default_json(const std::string& out) {
  const auto dot = out.find_last_of('.');
  const auto slash = out.find_last_of('/');
  const std::string stem =
      (dot != std::string::npos && (slash == std::string::npos || dot > slash)) ? out.substr(0, dot) : out;
  return stem + ".json";
}

int run(const GlobalOptions& g) {
  const auto method = ws::parse_method(opts.method);
  if (!method) throw CommandError(exit_code::kUsage, "--method: expected planes, icp or planes+icp, got '" + opts.method + "'");
  ws::RegistrationOptions ro;
  ro.method = *method;
  ro.icp.cell_m = opts.cell_m;
  ro.coarse_cell_m = opts.coarse_cell_m;
  ro.icp.source_voxel_m = opts.source_voxel_m;

  std::vector<ws::Cloud> clouds;
  {
    Progress p("reading", opts.clouds.size(), g);
    for (const auto& path : opts.clouds) {
      auto c = ws::read_cloud(path);
      if (!c) throw CommandError(exit_code::kBadInput, c.error().message);
      if (c->empty()) throw CommandError(exit_code::kBadInput, path + ": no points");
      clouds.push_back(std::move(*c));
      p.update(clouds.size());
    }
  }
  ws::MappingOptions mo;
  mo.registration = ro;
  mo.window = opts.window;
  mo.loop_closure = !opts.no_loop_closure;
  const ws::MapGraph graph = ws::build_map_graph(clouds, {}, mo);
  std::vector<const ws::GraphEdge*> pairs;  // the sequential edges, in order
  for (const auto& e : graph.edges)
    if (e.kind == ws::EdgeKind::kSequential) pairs.push_back(&e);

  // Timestamp = the cloud's index (clouds carry no time).
  ws::Trajectory traj;
  for (std::size_t k = 0; k < graph.T_map_base.size(); ++k)
    if (graph.poses[k].placed) traj.push_back({static_cast<double>(k), graph.T_map_base[k]});
  if (auto w = ws::write_tum(opts.out, traj); !w) throw CommandError(exit_code::kFailure, w.error().message);

  const std::string json_path = opts.json.empty() ? default_json(opts.out) : opts.json;
  std::ofstream js(json_path);
  if (!js) throw CommandError(exit_code::kFailure, json_path + ": cannot write");
  std::size_t failed = 0;
  {
    // One writer for the whole document: the clouds, each pair's verdict and diagnostics, then
    // the graph (write_graph_json's key).
    ws::JsonWriter j(js, false);
    j.begin_object();
    j.field("method", ws::method_name(ro.method));
    j.key("clouds").begin_array();
    for (const auto& c : opts.clouds) j.value(c);
    j.end_array();
    j.key("pairs").begin_array();
    for (const auto* p : pairs) {
      if (!p->registration.converged) ++failed;
      j.begin_object().field("source", p->to).field("target", p->from).field("verdict", ws::verdict_name(p->verdict));
      j.key("result");
      ws::write_json(j, p->registration);
      j.end_object();
    }
    j.end_array();
    std::vector<int> ids(clouds.size());
    for (std::size_t k = 0; k < ids.size(); ++k) ids[k] = static_cast<int>(k);
    ws::write_graph_json(j, graph, ids);
    j.end_object();
  }
  if (!js) throw CommandError(exit_code::kFailure, json_path + ": write failed");

  if (!g.quiet) {
    for (const auto* p : pairs) {
      const auto& r = p->registration;
      std::string flags;
      for (const auto& f : p->flags) flags += " " + f;
      std::cerr << "pair " << p->to << "->" << p->from << ": " << (r.converged ? ws::verdict_name(p->verdict) : "NOT CONVERGED")
                << flags << ", planes " << r.planes_source << "/" << r.planes_target << " matched "
                << r.planes_matched << ", icp " << r.iterations << " it, inlier rmse " << r.inlier_rmse_m
                << " m, overlap " << r.overlap << ", ambiguity " << p->evidence.ambiguity << "\n";
    }
    for (std::size_t k = 0; k < graph.poses.size(); ++k)
      for (const auto& why : graph.poses[k].reasons) std::cerr << "cloud " << k << " FLAGGED: " << why << "\n";
    for (const auto& why : graph.problems) std::cerr << "register: " << why << "\n";
    std::cerr << "wrote " << opts.out << " and " << json_path << " (" << graph.count(ws::EdgeKind::kLoop, true)
              << " loop closures, " << graph.flagged_poses() << " poses flagged)\n";
  }
  if (failed > 0)
    throw CommandError(exit_code::kFailure, std::to_string(failed) + " of " +
                                                std::to_string(pairs.size()) +
                                                " pairs did not converge (see " + json_path + ")");
  if (graph.flagged_poses() > 0)
    throw CommandError(exit_code::kUncertain, std::to_string(graph.flagged_poses()) + " of " +
                                                  std::to_string(clouds.size()) + " poses are flagged (see " +
                                                  json_path + ")");
  return exit_code::kOk;
}

const Registration reg{{
    "register",
    "Register a sequence of clouds (PCD/PLY): poses in the first cloud's frame (TUM) + JSON",
    [](CLI::App& c) {
      c.add_option("CLOUD", opts.clouds, "Clouds in order (PCD or PLY)")->required()->expected(1, -1);
      c.add_option("--out", opts.out, "Trajectory file (TUM)")->required();
      c.add_option("--json", opts.json, "Per-pair diagnostics (default: the --out name with .json)");
      c.add_option("--method", opts.method, "planes, icp or planes+icp")->capture_default_str();
      c.add_option("--cell", opts.cell_m, "Fine ICP correspondence distance, m")->capture_default_str();
      c.add_option("--coarse-cell", opts.coarse_cell_m, "Coarse ICP correspondence distance, m")
          ->capture_default_str();
      c.add_option("--voxel", opts.source_voxel_m, "Source downsampling for ICP, m")->capture_default_str();
      c.add_option("--window", opts.window, "Register each cloud against this many earlier clouds")
          ->capture_default_str()->check(CLI::Range(1, 20));
      c.add_flag("--no-loop-closure", opts.no_loop_closure, "Do not look for loop closures");
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

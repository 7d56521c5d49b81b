// `lasercam register CLOUD... --out trajectory.tum [--method planes|icp|planes+icp]`:
// registers each cloud onto the previous one (the previous motion as the prior; none for the
// first pair) and writes the pose of every cloud in the first one's frame (TUM), plus per-pair
// diagnostics as JSON.
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "lasercam/ws/cloud_io.hpp"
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
  const ws::SequenceResult seq = ws::register_sequence(clouds, ro);

  // Timestamp = the cloud's index (clouds carry no time).
  ws::Trajectory traj;
  for (std::size_t k = 0; k < seq.T_first_k.size(); ++k)
    traj.push_back({static_cast<double>(k), seq.T_first_k[k]});
  if (auto w = ws::write_tum(opts.out, traj); !w) throw CommandError(exit_code::kFailure, w.error().message);

  const std::string json_path = opts.json.empty() ? default_json(opts.out) : opts.json;
  std::ofstream js(json_path);
  if (!js) throw CommandError(exit_code::kFailure, json_path + ": cannot write");
  js << "{\"method\":\"" << ws::method_name(ro.method) << "\",\"clouds\":[";
  for (std::size_t k = 0; k < opts.clouds.size(); ++k) {
    std::string s;
    for (char ch : opts.clouds[k]) {
      if (ch == '"' || ch == '\\') s += '\\';
      s += ch;
    }
    js << (k ? "," : "") << '"' << s << '"';
  }
  js << "],\"pairs\":[\n";
  std::size_t failed = 0;
  for (std::size_t k = 0; k < seq.pairs.size(); ++k) {
    const auto& r = seq.pairs[k];
    if (!r.converged) ++failed;
    js << "{\"source\":" << k + 1 << ",\"target\":" << k << ",\"result\":" << ws::to_json(r) << "}"
       << (k + 1 < seq.pairs.size() ? ",\n" : "\n");
  }
  js << "]}\n";
  if (!js) throw CommandError(exit_code::kFailure, json_path + ": write failed");

  if (!g.quiet) {
    for (std::size_t k = 0; k < seq.pairs.size(); ++k) {
      const auto& r = seq.pairs[k];
      std::cerr << "pair " << k + 1 << "->" << k << ": " << (r.converged ? "ok" : "NOT CONVERGED")
                << ", planes " << r.planes_source << "/" << r.planes_target << " matched "
                << r.planes_matched << (r.degenerate ? " (degenerate)" : "") << ", icp "
                << r.iterations << " it, inlier rmse " << r.inlier_rmse_m << " m, overlap "
                << r.overlap << "\n";
    }
    std::cerr << "wrote " << opts.out << " and " << json_path << "\n";
  }
  if (failed > 0)
    throw CommandError(exit_code::kFailure, std::to_string(failed) + " of " +
                                                std::to_string(seq.pairs.size()) +
                                                " pairs did not converge (see " + json_path + ")");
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
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

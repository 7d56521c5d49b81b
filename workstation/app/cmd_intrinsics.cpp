// `lasercam intrinsics IMAGE...`: the camera matrix and distortion from chessboard images.
#include <cstdio>
#include <utility>
#include <vector>

#include "commands.hpp"
#include "lasercam/ws/calib.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/image_io.hpp"

namespace lasercam::app {
namespace {

struct Opts {
  std::vector<std::string> images;
  std::string board;
  double square = 0;
  std::string out;
} opts;

int run(const GlobalOptions& g) {
  int cols = 0, rows = 0;
  char x = 0;
  if (std::sscanf(opts.board.c_str(), "%d%c%d", &cols, &x, &rows) != 3 || (x != 'x' && x != 'X') || cols < 2 ||
      rows < 2) {
    throw CommandError(exit_code::kUsage, "--board " + opts.board + ": expected COLSxROWS inner corners, e.g. 9x6");
  }
  if (!(opts.square > 0)) throw CommandError(exit_code::kUsage, "--square must be positive (metres)");
  // The images as grey; one that cannot be read goes in empty, and is rejected as unreadable.
  std::vector<ws::calib::ChessboardImage> images;
  for (const std::string& path : opts.images) {
    auto grey = ws::read_grey(path);
    images.push_back({path, grey ? std::move(*grey) : ws::GreyImage{}});
  }
  auto r = ws::calib::calibrate_intrinsics(images, cols, rows, opts.square);
  if (!r) throw CommandError(exit_code::kCalibration, r.error().message);
  for (const auto& [img, why] : r->rejected) std::fprintf(stderr, "rejected %s: %s\n", img.c_str(), why.c_str());
  auto w = ws::write_camera_model(r->camera, r->rms_px, opts.out);
  if (!w) throw CommandError(exit_code::kFailure, w.error().message);
  if (!g.quiet) {
    const auto& K = r->camera.K;
    std::printf("%zu of %zu images used, rms %.4f px\n", r->used.size(), opts.images.size(), r->rms_px);
    std::printf("fx %.3f fy %.3f cx %.3f cy %.3f\ndistortion", K(0, 0), K(1, 1), K(0, 2), K(1, 2));
    for (double d : r->camera.distortion) std::printf(" %.5f", d);
    std::printf("\nwrote %s\n", opts.out.c_str());
  }
  return exit_code::kOk;
}

const Registration reg{{
    "intrinsics",
    "Camera matrix and distortion from chessboard images",
    [](CLI::App& c) {
      c.add_option("IMAGE", opts.images, "chessboard images (PNG, JPEG)")->required();
      c.add_option("--board", opts.board, "inner corners COLSxROWS, e.g. 9x6")->required();
      c.add_option("--square", opts.square, "square size, metres")->required();
      c.add_option("--out", opts.out, "camera.yaml to write")->required();
    },
    run,
}};

}  // namespace
}  // namespace lasercam::app

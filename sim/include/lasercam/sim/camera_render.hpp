// The camera: a ray per pixel through the distorted lens (OpenCV's k1 k2 p1 p2 k3 model,
// inverted once per pixel at construction), the scene's textures and reflectors, the sweep's
// lighting (gain, white balance), vignetting and noise. 8-bit RGB out; JPEG and image files
// in image_io (OpenCV).
//
// Pixel = 255 * clamp(colour * white_balance * gain * shade * vignette) + noise, where
// shade = ambient + (1 - ambient) * max(0, n . light) for ordinary surfaces and 1 for
// retro-reflectors (lit by the camera's own light), vignette = 1 - vignetting * (r / r_corner)^2.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/sim/raycast.hpp"
#include "lasercam/sim/scene.hpp"

namespace lasercam::sim {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;  // row-major, 3 bytes a pixel
};

class CameraRenderer {
 public:
  // supersample: n x n rays a pixel (anti-aliasing; 1 for live frames); threads: rows are
  // split between this many threads.
  CameraRenderer(const Scene& scene, const RayCaster& caster, int supersample = 1, int threads = 1);

  [[nodiscard]] RgbImage render(const Isometry& T_world_camera, const SweepLight& light,
                                std::uint64_t noise_seed) const;
  // The two halves of render(): the shaded surface colours seen from a pose (the costly part,
  // which a caller may keep while the camera does not move), then lighting, vignetting and
  // noise.
  // step > 1 traces every step-th pixel and repeats it (cheap frames while the arm moves,
  // which a real camera blurs anyway).
  [[nodiscard]] std::vector<float> trace(const Isometry& T_world_camera, int step = 1) const;
  [[nodiscard]] RgbImage finish(const std::vector<float>& traced, const SweepLight& light,
                                std::uint64_t noise_seed) const;

  // The unit ray (camera frame) of a distorted pixel position, and the projection of a
  // camera-frame point (with distortion), for tests.
  [[nodiscard]] Eigen::Vector3d pixel_ray(double u, double v) const;
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector3d& p_camera) const;

 private:
  const Scene& scene_;
  const RayCaster& caster_;
  void trace_rows(const Isometry& T, int step, int y0, int y1, std::vector<float>& out) const;
  int ss_ = 1;
  int threads_ = 1;
  std::vector<Eigen::Vector3f> rays_;  // width*ss x height*ss
  std::vector<float> vignette_;        // per pixel
};

// JPEG-encodes (quality 1..100).
Result<std::vector<std::uint8_t>> encode_jpeg(const RgbImage& img, int quality);
// Writes PNG or JPEG by the file's extension.
Result<void> save_image(const std::string& path, const RgbImage& img);
Result<void> save_bytes(const std::string& path, const std::vector<std::uint8_t>& bytes);

}  // namespace lasercam::sim

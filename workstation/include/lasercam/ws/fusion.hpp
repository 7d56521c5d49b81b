// The paper's colour fusion (section "Color Fusion"), and gain compensation before it
// (docs/colour.md).
//
// Radius fusion: for each point p, each colour band becomes
//     I_p = sum_{|p_i - p| <= r} I_i w_i / sum_{|p_i - p| <= r} w_i
// over the coloured points within r (p itself included), written to a new cloud. With a
// dynamic radius the radius grows from r until at least K coloured neighbours (other than p)
// are inside, up to R2. The voxel variant gives one point per voxel of size V: the centroid,
// and the weighted mean colour of the voxel's coloured points.
//
// The neighbour search is a grid of cells of size r, the points sorted by cell once (radix
// sort; no k-d tree, no hash table), and the work is spread over all cores.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

struct FusionOptions {
  float radius_m = 0.05f;
  int min_neighbors = 0;      // K; 0 = fixed radius
  float max_radius_m = 0.0f;  // R2 (>= radius_m) when min_neighbors > 0
  bool colour_uncoloured = true;  // points without colour take their neighbours' mean
  int threads = 0;                // 0 = all cores
  bool simd = true;               // false: the plain loop, not the AVX2 kernel (for tests)
};

struct FusionStats {
  std::size_t n_points = 0;
  std::size_t n_coloured_in = 0;
  std::size_t n_coloured_out = 0;
  std::size_t n_grown = 0;      // dynamic radius: points whose radius grew past r
  std::size_t n_below_k = 0;    // dynamic radius: points with fewer than K even at R2
  double mean_neighbours = 0.0; // coloured points averaged per coloured output point
};

// Fused colours before rounding to 8 bits (benchmarks and tests compare these).
struct FusedColours {
  std::vector<Eigen::Vector3f> rgb;   // 0..255
  std::vector<float> weight;          // mean weight of the contributors; kNoColour if none
  std::vector<std::uint32_t> count;   // coloured points averaged
};

[[nodiscard]] FusedColours fuse_colours(const Cloud& cloud, const FusionOptions& options,
                                        FusionStats* stats = nullptr);
// A copy of `cloud` whose rgb and weight are the fused ones.
[[nodiscard]] Cloud fuse(const Cloud& cloud, const FusionOptions& options,
                         FusionStats* stats = nullptr);

struct VoxelFusion {
  Cloud cloud;                         // one point per occupied voxel (centroid)
  std::vector<Eigen::Vector3f> rgb;    // fused colours before rounding
  std::vector<std::uint32_t> count;    // points in the voxel
};
// Voxel index = floor(p / voxel_m) per axis; output ordered by voxel index (x, then y, then z).
[[nodiscard]] VoxelFusion fuse_voxels(const Cloud& cloud, float voxel_m, int threads = 0);

// Gain compensation, per capture and per colour channel (in the spirit of Brown & Lowe's
// gain compensation for panoramas): observed colour = L_k * surface colour under capture
// k's lighting, so where captures a and b see the same surface, the mean colour Ibar_ab of
// a's points there and the mean Jbar_ab of b's points around them (within radius_m) give
// L_b / L_a = Jbar_ab / Ibar_ab. The log gains solve, by weighted least squares,
//   minimise sum_ab N_ab (log g_a - log g_b - log(Jbar_ab / Ibar_ab))^2 + prior sum_k (log g_k)^2
// so that g_a L_a = g_b L_b; the weak prior fixes the common scale (the gains' weighted
// geometric mean is 1; a capture that overlaps no other keeps gain 1).
// Corrected colour = g_k * colour (saturated and black points take no part in the estimate).
struct GainOptions {
  float radius_m = 0.05f;
  double prior_weight = 1e-6;  // relative to the mean overlap per capture
  int threads = 0;
};

struct CaptureGains {
  std::vector<Eigen::Vector3f> gain;        // indexed by capture id; 1 1 1 where unknown
  std::vector<std::size_t> n_overlap;       // points of each capture seen by another capture
  std::size_t n_pairs = 0;                  // capture pairs with overlap
};

[[nodiscard]] CaptureGains estimate_gains(const Cloud& cloud, const GainOptions& options = {});
[[nodiscard]] Cloud apply_gains(const Cloud& cloud, const CaptureGains& gains);

}  // namespace lasercam::ws

// The workstation's point cloud: structure of arrays, so that the hot loops (sweep
// assembly, colouring, fusion, registration) stream over plain float arrays, and optional
// attributes cost nothing when absent (an attribute is either empty or has size() entries).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace lasercam::ws {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb&) const = default;
};

struct Cloud {
  std::vector<Eigen::Vector3f> xyz;  // metres, in the cloud's frame

  // Optional per-point attributes (empty, or one entry per point).
  std::vector<float> intensity;        // laser reflectivity (LMS mode 0x03: 0..3)
  std::vector<std::uint16_t> row;      // grid: scan index within the sweep
  std::vector<std::uint16_t> col;      // grid: beam index within the scan
  std::vector<double> time_s;          // seconds since the sweep's first beam
  std::vector<Rgb> rgb;                // colour; meaningful only where weight > 0
  std::vector<float> weight;           // paper's colour weight: 1 image centre .. 0 border;
                                       // kNoColour where the point got no colour
  std::vector<std::uint16_t> capture;  // which capture (sweep/image) coloured the point

  // Organised sweeps: the grid size (rows = scans, cols = beams); 0 when unorganised.
  int grid_rows = 0;
  int grid_cols = 0;

  static constexpr float kNoColour = -1.0f;

  [[nodiscard]] std::size_t size() const { return xyz.size(); }
  [[nodiscard]] bool empty() const { return xyz.empty(); }
  [[nodiscard]] bool has_intensity() const { return !intensity.empty(); }
  [[nodiscard]] bool has_grid() const { return !row.empty() && !col.empty(); }
  [[nodiscard]] bool has_time() const { return !time_s.empty(); }
  [[nodiscard]] bool has_colour() const { return !rgb.empty() && !weight.empty(); }
  [[nodiscard]] bool has_capture() const { return !capture.empty(); }
  [[nodiscard]] bool coloured(std::size_t i) const { return has_colour() && weight[i] >= 0.0f; }

  void reserve(std::size_t n);
  // Appends point i of `other` (attributes present in this cloud are copied, or defaulted).
  void push_from(const Cloud& other, std::size_t i);
  // Appends all of `other`, transformed by T (other -> this frame).
  void append(const Cloud& other, const Eigen::Matrix4f& T = Eigen::Matrix4f::Identity());
  // Keeps the points where keep[i] is true, in order.
  void filter(const std::vector<bool>& keep);
};

}  // namespace lasercam::ws

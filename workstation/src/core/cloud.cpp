#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {
namespace {

template <typename T>
void push_attr(std::vector<T>& dst, const std::vector<T>& src, std::size_t i, std::size_t n_dst,
               T fallback) {
  // An attribute present in the destination stays present: copy it or use the fallback.
  if (dst.empty() && n_dst > 0) return;
  dst.push_back(src.empty() ? fallback : src[i]);
}

template <typename T>
void keep_attr(std::vector<T>& v, const std::vector<bool>& keep) {
  if (v.empty()) return;
  std::size_t out = 0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (keep[i]) v[out++] = v[i];
  }
  v.resize(out);
}

}  // namespace

void Cloud::reserve(std::size_t n) {
  xyz.reserve(n);
  if (has_intensity()) intensity.reserve(n);
  if (has_grid()) {
    row.reserve(n);
    col.reserve(n);
  }
  if (has_time()) time_s.reserve(n);
  if (has_colour()) {
    rgb.reserve(n);
    weight.reserve(n);
  }
  if (has_capture()) capture.reserve(n);
}

void Cloud::push_from(const Cloud& other, std::size_t i) {
  const std::size_t n = size();
  // A first point into an empty cloud takes every attribute the source has.
  const bool first = n == 0;
  auto push = [&](auto& dst, const auto& src, auto fallback) {
    if (first) {
      if (!src.empty()) dst.push_back(src[i]);
      return;
    }
    push_attr(dst, src, i, n, fallback);
  };
  push(intensity, other.intensity, 0.0f);
  push(row, other.row, std::uint16_t{0});
  push(col, other.col, std::uint16_t{0});
  push(time_s, other.time_s, 0.0);
  push(rgb, other.rgb, Rgb{});
  push(weight, other.weight, kNoColour);
  push(capture, other.capture, std::uint16_t{0});
  xyz.push_back(other.xyz[i]);
}

void Cloud::append(const Cloud& other, const Eigen::Matrix4f& T) {
  const std::size_t start = size();
  reserve(start + other.size());
  for (std::size_t i = 0; i < other.size(); ++i) push_from(other, i);
  if (!T.isIdentity()) {
    const Eigen::Matrix3f R = T.topLeftCorner<3, 3>();
    const Eigen::Vector3f t = T.topRightCorner<3, 1>();
    for (std::size_t i = start; i < xyz.size(); ++i) xyz[i] = R * xyz[i] + t;
  }
  if (start > 0) {
    grid_rows = 0;  // a merged cloud is no longer one sweep's grid
    grid_cols = 0;
  } else {
    grid_rows = other.grid_rows;
    grid_cols = other.grid_cols;
  }
}

void Cloud::filter(const std::vector<bool>& keep) {
  keep_attr(xyz, keep);
  keep_attr(intensity, keep);
  keep_attr(row, keep);
  keep_attr(col, keep);
  keep_attr(time_s, keep);
  keep_attr(rgb, keep);
  keep_attr(weight, keep);
  keep_attr(capture, keep);
}

}  // namespace lasercam::ws

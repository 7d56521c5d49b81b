// Range images and free-space violations (ws/visibility.hpp).
#include "lasercam/ws/visibility.hpp"

#include <algorithm>
#include <cmath>

namespace lasercam::ws {

RangeImage::RangeImage(const Cloud& cloud, const Eigen::Vector3d& viewpoint, const VisibilityOptions& opt)
    : opt_(opt), viewpoint_(viewpoint) {
  cols_ = static_cast<int>(std::ceil(360.0 / opt.bin_deg));
  rows_ = static_cast<int>(std::ceil(180.0 / opt.bin_deg)) + 1;
  near_.assign(static_cast<std::size_t>(rows_ * cols_), 0.0f);
  far_.assign(near_.size(), 0.0f);
  const Eigen::Vector3f v = viewpoint.cast<float>();
  for (const auto& p : cloud.xyz) {
    int r = 0, c = 0;
    float range = 0.0f;
    if (!bin(p - v, r, c, range)) continue;
    const auto i = static_cast<std::size_t>(r * cols_ + c);
    near_[i] = near_[i] == 0.0f ? range : std::min(near_[i], range);
    far_[i] = std::max(far_[i], range);
  }
}

bool RangeImage::bin(const Eigen::Vector3f& d, int& row, int& col, float& range) const {
  range = d.norm();
  if (!(range > 1e-3f) || !std::isfinite(range)) return false;
  const double az = std::atan2(static_cast<double>(d.y()), static_cast<double>(d.x()));  // -pi .. pi
  const double el = std::asin(std::clamp(static_cast<double>(d.z() / range), -1.0, 1.0));
  const double step = opt_.bin_deg * M_PI / 180.0;
  col = std::clamp(static_cast<int>((az + M_PI) / step), 0, cols_ - 1);
  row = std::clamp(static_cast<int>((el + 0.5 * M_PI) / step), 0, rows_ - 1);
  return true;
}

RangeImage::Lookup RangeImage::lookup(const Eigen::Vector3f& q) const {
  Lookup out;
  int r = 0, c = 0;
  if (empty() || !bin(q - viewpoint_.cast<float>(), r, c, out.range)) return out;
  if (near_[static_cast<std::size_t>(r * cols_ + c)] == 0.0f) return out;
  float lo = 0.0f, hi = 0.0f;
  for (int dr = -1; dr <= 1; ++dr) {
    const int rr = r + dr;
    if (rr < 0 || rr >= rows_) continue;
    for (int dc = -1; dc <= 1; ++dc) {
      const int cc = (c + dc + cols_) % cols_;  // azimuth wraps
      const auto i = static_cast<std::size_t>(rr * cols_ + cc);
      if (near_[i] == 0.0f) continue;
      lo = lo == 0.0f ? near_[i] : std::min(lo, near_[i]);
      hi = std::max(hi, far_[i]);
    }
  }
  out.nearest = lo;
  out.farthest = hi;
  return out;
}

VisibilityCheck check_visibility(const Cloud& source, const RangeImage& target, const Eigen::Isometry3d& T,
                                 std::size_t samples) {
  VisibilityCheck c;
  if (source.empty() || target.empty()) return c;
  const VisibilityOptions& o = target.options();
  const std::size_t step = std::max<std::size_t>(1, source.size() / std::max<std::size_t>(1, samples));
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  for (std::size_t i = 0; i < source.size(); i += step) {
    ++c.sampled;
    const RangeImage::Lookup l = target.lookup(R * source.xyz[i] + t);
    if (l.nearest == 0.0f) continue;
    const float margin = static_cast<float>(o.margin_m + o.margin_fraction * l.range);
    const float hidden = static_cast<float>(o.hidden_m + o.margin_fraction * l.range);
    if (l.range > l.farthest + hidden) continue;  // behind what the target saw: hidden from it
    ++c.tested;
    if (l.range < l.nearest - margin) ++c.violations;
  }
  return c;
}

VisibilityCheck check_visibility_both(const Cloud& source, const RangeImage& source_image, const Cloud& target,
                                      const RangeImage& target_image, const Eigen::Isometry3d& T,
                                      std::size_t samples) {
  const VisibilityCheck a = check_visibility(source, target_image, T, samples);
  const VisibilityCheck b = check_visibility(target, source_image, T.inverse(), samples);
  VisibilityCheck c;
  c.sampled = a.sampled + b.sampled;
  c.tested = a.tested + b.tested;
  c.violations = a.violations + b.violations;
  return c;
}

}  // namespace lasercam::ws

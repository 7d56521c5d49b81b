// What a sweep saw, as a range image from its sensor: free space up to each return. Two
// sweeps under a motion hypothesis contradict each other where a point of one lies in the
// other's free space (the other's beam went through where the point is). Matching points
// cannot tell a true shift along a corridor from no shift at all (walls, floor and ceiling
// match either way, and the unshifted one even matches more: the two sweeps' range limits
// coincide); a door recess seen through the other sweep's wall can.
//
//   RangeImage a(cloud_a, viewpoint), b(cloud_b, viewpoint);
//   VisibilityCheck c = check_visibility(cloud_b, a, T_a_b, samples);   // b's points in a
//   c.violations: b's points in front of what a saw (in a's free space)
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

struct VisibilityOptions {
  double bin_deg = 0.5;          // azimuth and elevation bins of the range image
  double margin_m = 0.15;        // a point is in front of a return by more than
  double margin_fraction = 0.03;  //   margin_m + margin_fraction * range: a violation
  double hidden_m = 0.15;        // beyond the farthest return by more than this (plus the
                                 //   fraction): hidden behind what was seen, no evidence
};

// A cloud seen from `viewpoint` (the sensor in the cloud's frame): per bin, the nearest and
// farthest return. Bins with no return hold nothing (no evidence: beyond the range, outside
// the field of view, or a beam that came back empty).
class RangeImage {
 public:
  RangeImage() = default;
  RangeImage(const Cloud& cloud, const Eigen::Vector3d& viewpoint, const VisibilityOptions& opt = {});

  // The nearest return around q's direction (its bin and the 8 around it; 0 when its own bin
  // is empty) and q's range from the viewpoint.
  struct Lookup {
    float range = 0.0f;    // q's distance from the viewpoint
    float nearest = 0.0f;  // 0: no evidence
    float farthest = 0.0f;
  };
  [[nodiscard]] Lookup lookup(const Eigen::Vector3f& q) const;
  [[nodiscard]] const Eigen::Vector3d& viewpoint() const { return viewpoint_; }
  [[nodiscard]] const VisibilityOptions& options() const { return opt_; }
  [[nodiscard]] bool empty() const { return near_.empty(); }

 private:
  [[nodiscard]] bool bin(const Eigen::Vector3f& d, int& row, int& col, float& range) const;
  VisibilityOptions opt_;
  Eigen::Vector3d viewpoint_ = Eigen::Vector3d::Zero();
  int rows_ = 0, cols_ = 0;
  std::vector<float> near_, far_;
};

struct VisibilityCheck {
  std::size_t sampled = 0;
  std::size_t tested = 0;      // with evidence in the other image, not behind what it saw
  std::size_t violations = 0;  // in the other's free space
  [[nodiscard]] double violation_fraction() const {
    return tested ? static_cast<double>(violations) / static_cast<double>(tested) : 0.0;
  }
};

// An even sample of (at most `samples`) source points under T_target_source against what
// the target saw.
[[nodiscard]] VisibilityCheck check_visibility(const Cloud& source, const RangeImage& target,
                                               const Eigen::Isometry3d& T_target_source,
                                               std::size_t samples);

// Both ways: source in target under T, and target in source under T^-1, summed.
[[nodiscard]] VisibilityCheck check_visibility_both(const Cloud& source, const RangeImage& source_image,
                                                    const Cloud& target, const RangeImage& target_image,
                                                    const Eigen::Isometry3d& T_target_source,
                                                    std::size_t samples);

}  // namespace lasercam::ws

// The point-on-plane residual of the rig calibration (rig_calibration.cpp) and its Jacobian,
// open to the test that holds the closed form the solver uses against Ceres's automatic
// differentiation of the same residual. No Ceres here: it stays in rig_calibration.cpp.
//
// A laser point q (arm frame, nominal mount) is moved by the mount's correction, the rotation
// w = rot[0] u + rot[1] v (angle-axis) and the translation trans[0] u + trans[1] v; turned
// about the tilt axis k by phi = reported - offset - 0.5 direction backlash (Rodrigues); put
// in the world by the sweep's pose (angle-axis pose[0..2], translation pose[3..5]); its
// residual is its distance n . p - d from the plane (n on the unit sphere).
#pragma once

#include <array>

#include <Eigen/Core>

namespace lasercam::ws::rig_cost {

struct Point {
  Eigen::Vector3d q = Eigen::Vector3d::Zero();  // T_arm_laser_nominal * p_laser (arm frame)
  double reported = 0.0;                        // the tilt as the encoder reported it (rad)
  double direction = 0.0;                       // -1, 0 or +1: the way the tilt moved
};

// The parameter blocks in the order the solver passes them: rot, trans, offset, backlash,
// pose, n, d.
inline constexpr int kBlocks = 7;
inline constexpr std::array<int, kBlocks> kBlockSizes = {2, 2, 1, 1, 6, 3, 1};

// The residual and d residual / d block for every block (n's in its three ambient
// coordinates, as Ceres hands it to the sphere manifold).
struct Evaluation {
  double residual = 0.0;
  std::array<std::array<double, 6>, kBlocks> jacobian{};  // block b: kBlockSizes[b] entries
};

// `blocks[b]` points at block b's values. `axis` is the tilt axis (normalised here), u and v
// the unit directions across it that rot and trans are expressed in.
Evaluation evaluate_closed_form(const Point& p, const Eigen::Vector3d& axis,
                                const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                const std::array<const double*, kBlocks>& blocks);
Evaluation evaluate_autodiff(const Point& p, const Eigen::Vector3d& axis, const Eigen::Vector3d& u,
                             const Eigen::Vector3d& v,
                             const std::array<const double*, kBlocks>& blocks);

}  // namespace lasercam::ws::rig_cost

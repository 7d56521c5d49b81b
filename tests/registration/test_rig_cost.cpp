// The rig calibration's point-on-plane residual (workstation/src/registration/rig_cost.hpp):
// its closed-form Jacobian, which the solver uses, against Ceres's automatic differentiation
// of the templated residual, block by block, at random states. The mount's rotation starts
// at exactly zero, where the angle-axis derivative is a limit, so zero and tiny angles (in
// the mount and in the pose) are among the states.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "registration/rig_cost.hpp"

namespace lasercam::ws::rig_cost {
namespace {

struct State {
  Point point;
  Eigen::Vector3d axis, u, v;
  double rot[2], trans[2], offset[1], backlash[1], pose[6], n[3], d[1];
  [[nodiscard]] std::array<const double*, kBlocks> blocks() const {
    return {rot, trans, offset, backlash, pose, n, d};
  }
};

Eigen::Vector3d random_unit(std::mt19937& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::Vector3d x(g(rng), g(rng), g(rng));
  return x.normalized();
}

// A random state whose mount rotation has norm `mount_angle` and pose rotation `pose_angle`.
State random_state(std::mt19937& rng, double mount_angle, double pose_angle) {
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  State s{};
  s.axis = (rng() % 2 == 0) ? Eigen::Vector3d::UnitY() : random_unit(rng);
  s.axis *= 0.5 + std::abs(U(rng));  // not unit: the cost normalises it
  const Eigen::Vector3d k = s.axis.normalized();
  const Eigen::Vector3d seed = random_unit(rng);
  s.u = (seed - k * k.dot(seed)).normalized();
  s.v = k.cross(s.u);
  s.point.q = random_unit(rng) * (0.5 + 9.5 * std::abs(U(rng)));
  s.point.reported = 0.8 * U(rng);
  s.point.direction = static_cast<double>(static_cast<int>(rng() % 3) - 1);
  const double a = 2.0 * M_PI * std::abs(U(rng));
  s.rot[0] = mount_angle * std::cos(a);
  s.rot[1] = mount_angle * std::sin(a);
  s.trans[0] = 0.02 * U(rng);
  s.trans[1] = 0.02 * U(rng);
  s.offset[0] = 0.05 * U(rng);
  s.backlash[0] = 0.01 * std::abs(U(rng));
  const Eigen::Vector3d w = random_unit(rng) * pose_angle;
  for (int i = 0; i < 3; ++i) {
    s.pose[i] = w[i];
    s.pose[3 + i] = 10.0 * U(rng);
  }
  const Eigen::Vector3d n = random_unit(rng);
  for (int i = 0; i < 3; ++i) s.n[i] = n[i];
  s.d[0] = 5.0 * U(rng);
  return s;
}

// The largest difference between the two, block by block, relative to the block's largest
// entry (zero when both blocks are exactly zero, as the backlash's is for a still tilt).
std::array<double, kBlocks> relative_errors(const Evaluation& got, const Evaluation& want) {
  std::array<double, kBlocks> err{};
  for (int b = 0; b < kBlocks; ++b) {
    double diff = 0.0, scale = 0.0;
    for (int i = 0; i < kBlockSizes[static_cast<std::size_t>(b)]; ++i) {
      const double g = got.jacobian[static_cast<std::size_t>(b)][static_cast<std::size_t>(i)];
      const double w = want.jacobian[static_cast<std::size_t>(b)][static_cast<std::size_t>(i)];
      diff = std::max(diff, std::abs(g - w));
      scale = std::max(scale, std::abs(w));
    }
    err[static_cast<std::size_t>(b)] = diff == 0.0 ? 0.0 : diff / std::max(scale, 1e-300);
  }
  return err;
}

const char* const kNames[kBlocks] = {"rot", "trans", "offset", "backlash", "pose", "n", "d"};

// Angles in both the mount's and the pose's rotation: exactly zero (the mount's start), one
// in Ceres's first-order branch of the rotation (|w|^2 < 2.2e-16), the closed form's series
// (below 0.01) and its switch to the closed coefficients, and ordinary ones. Where the
// reference is itself inexact they are left out: in the first-order branch Ceres
// differentiates I + [w]_x, whose derivative is off the rotation's by about |w| (2.4e-9 of
// the block at |w| = 1e-10, over this tolerance; the closed form gives the rotation's own
// derivative there), and between 1e-8 and 1e-6 rad autodiff loses digits differentiating
// Rodrigues' formula through 1 - cos.
const double kAngles[] = {0.0, 1e-12, 1e-5, 1e-4, 1e-3, 0.0099, 0.0101, 0.02, 0.3, 1.5, 3.0};

TEST(RigCost, ClosedFormJacobianMatchesAutodiffAtRandomStates) {
  std::mt19937 rng(16);
  std::array<double, kBlocks> worst{};
  int cases = 0;
  for (double mount : kAngles) {
    for (double pose : kAngles) {
      for (int rep = 0; rep < 8; ++rep) {
        const State s = random_state(rng, mount, pose);
        const Evaluation got = evaluate_closed_form(s.point, s.axis, s.u, s.v, s.blocks());
        const Evaluation want = evaluate_autodiff(s.point, s.axis, s.u, s.v, s.blocks());
        EXPECT_NEAR(got.residual, want.residual, 1e-12 * (1.0 + std::abs(want.residual)));
        const std::array<double, kBlocks> err = relative_errors(got, want);
        for (int b = 0; b < kBlocks; ++b) {
          EXPECT_LT(err[static_cast<std::size_t>(b)], 1e-9)
              << kNames[b] << " block, mount angle " << mount << ", pose angle " << pose
              << ", case " << rep;
          worst[static_cast<std::size_t>(b)] =
              std::max(worst[static_cast<std::size_t>(b)], err[static_cast<std::size_t>(b)]);
        }
        ++cases;
      }
    }
  }
  RecordProperty("states", cases);
  for (int b = 0; b < kBlocks; ++b) {
    char text[32];
    std::snprintf(text, sizeof text, "%.1e", worst[static_cast<std::size_t>(b)]);
    RecordProperty(std::string("worst_relative_difference_") + kNames[b], text);
  }
}

// The solver's start: the mount's rotation and translation exactly zero, the offset and
// backlash at nominal values; every block is checked there with a pose of each kind.
TEST(RigCost, ClosedFormJacobianMatchesAutodiffAtTheStart) {
  std::mt19937 rng(7);
  for (double pose : {0.0, 1e-12, 0.5}) {
    for (int rep = 0; rep < 20; ++rep) {
      State s = random_state(rng, 0.0, pose);
      s.trans[0] = s.trans[1] = 0.0;
      const Evaluation got = evaluate_closed_form(s.point, s.axis, s.u, s.v, s.blocks());
      const Evaluation want = evaluate_autodiff(s.point, s.axis, s.u, s.v, s.blocks());
      EXPECT_NEAR(got.residual, want.residual, 1e-12 * (1.0 + std::abs(want.residual)));
      const std::array<double, kBlocks> err = relative_errors(got, want);
      for (int b = 0; b < kBlocks; ++b)
        EXPECT_LT(err[static_cast<std::size_t>(b)], 1e-9) << kNames[b] << " block";
      // Not trivially zero: the mount's rotation moves the point at the start.
      EXPECT_GT(std::abs(got.jacobian[0][0]) + std::abs(got.jacobian[0][1]), 1e-6);
    }
  }
}

}  // namespace
}  // namespace lasercam::ws::rig_cost

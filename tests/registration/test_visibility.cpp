// Free space (ws/visibility.hpp) and ICP's frozen directions (IcpOptions::freeze_ratio).
// Free space on a hand-made corridor wall with a door recess, seen from
// two places 2 m apart along it: the true shift leaves no point in the other's free space,
// no shift (which matches walls just as well) puts the recess behind the other's wall.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "lasercam/ws/registration.hpp"
#include "lasercam/ws/visibility.hpp"

namespace lasercam::ws {
namespace {

// The wall y = 2 with a recess 0.4 m deep for 5 <= x <= 6.5, seen from (x0, 0, 0) over
// azimuths 5..85 degrees and elevations -10..10, within 16 m; points in the viewer's frame.
Cloud wall_seen_from(double x0) {
  Cloud c;
  for (double az = 5.0; az <= 85.0; az += 0.25)
    for (double el = -10.0; el <= 10.0; el += 0.5) {
      const double a = az * M_PI / 180, e = el * M_PI / 180;
      const Eigen::Vector3d dir(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
      double t = 2.0 / dir.y();
      const double x = x0 + t * dir.x();
      if (x >= 5.0 && x <= 6.5) t = 2.4 / dir.y();
      if (t > 16.0) continue;
      c.xyz.push_back((t * dir).cast<float>());
    }
  return c;
}

TEST(Visibility, TheTrueShiftIsConsistentAndNoShiftSeesThroughTheWall) {
  const Cloud a = wall_seen_from(0.0), b = wall_seen_from(2.0);
  const RangeImage ia(a, Eigen::Vector3d::Zero()), ib(b, Eigen::Vector3d::Zero());
  Eigen::Isometry3d truth = Eigen::Isometry3d::Identity();
  truth.translation() = Eigen::Vector3d(2.0, 0.0, 0.0);  // b's points into a's frame
  const VisibilityCheck right = check_visibility_both(b, ib, a, ia, truth, 20000);
  const VisibilityCheck none = check_visibility_both(b, ib, a, ia, Eigen::Isometry3d::Identity(), 20000);
  EXPECT_GT(right.tested, 1000u);
  EXPECT_EQ(right.violations, 0u);
  // No shift: a's wall in front of where b saw the recess (and b's wall in front of a's
  // recess), 0.4 m in front of a return.
  EXPECT_GT(none.violations, 100u);
  EXPECT_GT(none.violation_fraction(), 0.02);
}

TEST(Visibility, PointsBehindWhatWasSeenOrOutsideItAreNoEvidence) {
  const Cloud a = wall_seen_from(0.0);
  const RangeImage ia(a, Eigen::Vector3d::Zero());
  Cloud q;
  q.xyz.emplace_back(1.0f, 4.0f, 0.0f);    // behind the wall: hidden from a
  q.xyz.emplace_back(-3.0f, -1.0f, 0.0f);  // where a did not look
  q.xyz.emplace_back(1.0f, 1.0f, 0.0f);    // in front of the wall: a saw through it
  const VisibilityCheck c = check_visibility(q, ia, Eigen::Isometry3d::Identity(), 3);
  EXPECT_EQ(c.sampled, 3u);
  EXPECT_EQ(c.tested, 1u);
  EXPECT_EQ(c.violations, 1u);
}

}  // namespace
}  // namespace lasercam::ws

namespace lasercam::ws {
namespace {

// A corridor 20 m long and 2.5 m wide, floor and walls only: nothing pins x. Every 5 cm,
// with its plane's normal.
void corridor(Cloud& c, std::vector<Eigen::Vector3f>& normals) {
  for (double x = 0.0; x <= 20.0; x += 0.05)
    for (double s = -1.2; s <= 1.2; s += 0.05) {
      c.xyz.emplace_back(static_cast<float>(x), static_cast<float>(s), 0.0f);  // floor
      normals.emplace_back(0.0f, 0.0f, 1.0f);
    }
  for (double x = 0.0; x <= 20.0; x += 0.05)
    for (double z = 0.05; z <= 2.5; z += 0.05)
      for (const float y : {-1.25f, 1.25f}) {
        c.xyz.emplace_back(static_cast<float>(x), y, static_cast<float>(z));
        normals.emplace_back(0.0f, y > 0 ? -1.0f : 1.0f, 0.0f);
      }
}

TEST(IcpFreeze, AFreeDirectionKeepsItsStartAndTheOthersConverge) {
  Cloud c;
  std::vector<Eigen::Vector3f> n;
  corridor(c, n);
  const IcpTarget target(c, n, 0.3, 0.0);
  Eigen::Isometry3d start = Eigen::Isometry3d::Identity();
  start.translation() = Eigen::Vector3d(0.5, 0.08, 0.05);
  IcpOptions frozen;
  frozen.freeze_ratio = 0.05;
  frozen.max_iterations = 20;
  const RegistrationResult r = refine_icp(c, target, start, frozen);
  // Across the corridor and vertically the walls and the floor pull it back to the truth;
  // along it nothing may move it.
  EXPECT_NEAR(r.T_target_source.translation().y(), 0.0, 0.005);
  EXPECT_NEAR(r.T_target_source.translation().z(), 0.0, 0.005);
  EXPECT_NEAR(r.T_target_source.translation().x(), 0.5, 1e-6);
  // An end wall pins x: then nothing is frozen, and x converges as well.
  for (double y = -1.2; y <= 1.2; y += 0.05)
    for (double z = 0.05; z <= 2.5; z += 0.05) {
      c.xyz.emplace_back(20.0f, static_cast<float>(y), static_cast<float>(z));
      n.emplace_back(-1.0f, 0.0f, 0.0f);
    }
  const IcpTarget closed(c, n, 0.3, 0.0);
  Eigen::Isometry3d near = start;
  near.translation().x() = 0.05;  // within the shrinking correspondence gate of the end wall
  const RegistrationResult e = refine_icp(c, closed, near, frozen);
  EXPECT_NEAR(e.T_target_source.translation().x(), 0.0, 0.005);
  EXPECT_NEAR(e.T_target_source.translation().y(), 0.0, 0.005);
}

}  // namespace
}  // namespace lasercam::ws

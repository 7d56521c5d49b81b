// Free space (ws/visibility.hpp) on a hand-made corridor wall with a door recess, seen from
// two places 2 m apart along it: the true shift leaves no point in the other's free space,
// no shift (which matches walls just as well) puts the recess behind the other's wall.
#include <cmath>

#include <gtest/gtest.h>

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

// A row of docs/calibration.md's "Figures" table: what a test measured, printed as the table
// prints it, and checked against the figures the table publishes, so that a table that no
// longer matches the code fails its test.
#pragma once

#include <cstdio>

#include <gtest/gtest.h>

#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"

namespace lasercam::ws::calib::test {

struct DocRow {
  int pairs = 0;
  double transl_cm = 0.0;  // of T_camera_arm against the truth
  double rot_deg = 0.0;
  double rms_px = 0.0;
  double heldout_px = 0.0;
};

// Prints the row of `c` against the true T_camera_arm and returns it.
inline DocRow print_row(const char* data, const Calibration& c, const Isometry& T_camera_arm_true) {
  const DocRow r{c.n_correspondences, 100 * translation_between(c.T_camera_arm, T_camera_arm_true),
                 rad_to_deg(rotation_angle_between(c.T_camera_arm, T_camera_arm_true)), c.rms_px,
                 c.heldout_rms_px};
  std::printf("| %s | %s | %d | %.2f cm | %.3f deg | %.3f px | %.3f px |\n", data, calibration_method_name(c.method), r.pairs,
              r.transl_cm, r.rot_deg, r.rms_px, r.heldout_px);
  return r;
}

// The published row: the pairs exactly; centimetres and pixels within 0.01 (the table's two
// decimals), degrees within 0.002 (three decimals), both allowing for float sums in another
// order. The data are made from fixed seeds, so the figures repeat run to run.
inline void expect_published(const DocRow& got, const DocRow& doc, const char* data) {
  EXPECT_EQ(got.pairs, doc.pairs) << data << ": pairs";
  EXPECT_NEAR(got.transl_cm, doc.transl_cm, 0.01) << data << ": translation (cm)";
  EXPECT_NEAR(got.rot_deg, doc.rot_deg, 0.002) << data << ": rotation (deg)";
  EXPECT_NEAR(got.rms_px, doc.rms_px, 0.01) << data << ": RMS reprojection (px)";
  EXPECT_NEAR(got.heldout_px, doc.heldout_px, 0.01) << data << ": held-out reprojection (px)";
}

}  // namespace lasercam::ws::calib::test

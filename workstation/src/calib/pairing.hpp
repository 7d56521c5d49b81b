// The detection and pairing step both calibration methods share: every capture's targets
// found once (detect_targets), and, with intrinsics, its 3D reflectors paired with its camera
// blobs by a robust search over assignments (P3P hypotheses from triples of a seed capture,
// scored over every capture, then refinement with re-association and outlier rejection).
// calibrate_pnp keeps the pose the pairing was found with; calibrate_homography keeps the
// pairs. The held-out folds of both make the pairing again on the data they keep.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/ws/calib.hpp"
#include "matching.hpp"

namespace lasercam::ws::calib::detail {

// A pair: reflector i (CaptureFindings::reflectors) of a capture with its camera blob j
// (CaptureFindings::blobs).
struct Correspondence {
  int capture = 0;
  int i = 0;
  int j = 0;
};

// What a held-out fold leaves out: nothing (capture < 0), capture `capture` (i < 0), or one
// target of it, reflector i with blob j.
struct LeaveOut {
  int capture = -1;
  int i = -1;
  int j = -1;
};

// A capture's targets as the pairing sees them.
struct TargetView {
  std::vector<Eigen::Vector3d> P;   // reflector centroids, arm frame
  std::vector<Eigen::Vector2d> px;  // blob centroids, distorted pixels
  std::vector<Eigen::Vector2d> n;   // blob centroids, undistorted normalised
};

// Step 1 of both methods: the findings of every capture and, when `camera` has intrinsics,
// the views the pairing works on.
struct Detections {
  std::vector<CaptureFindings> findings;
  std::vector<TargetView> views;  // one per capture; empty without intrinsics
  int reflectors = 0;             // 3D reflector clusters over all captures
  int blobs = 0;                  // camera image blobs
  int laser_blobs = 0;            // virtual image blobs (with laser_blobs)
};
// `camera` may be null (the homography without a camera model); laser_blobs as in
// detect_targets.
Detections detect_all(const std::vector<Capture>& captures, const CameraModel* camera, const Options& opts,
                      bool laser_blobs);
// Whether a camera model carries the intrinsics the pairing needs.
bool has_intrinsics(const CameraModel& camera);

// Step 2: reflectors paired with blobs, and the pose T_camera_arm they were found with.
struct Pairing {
  Failure failure = Failure::kNone;
  std::string error;
  Isometry T_camera_arm = Isometry::Identity();
  std::vector<Correspondence> matches;  // indices into the findings
  Eigen::Vector3d spread = Eigen::Vector3d::Zero();  // singular values of the matched reflectors
  struct Outlier {
    Correspondence match;
    double error_px, median_px;
  };
  std::vector<Outlier> rejected;
  // With something left out: a left-out capture's reflectors matched to its blobs by the pose
  // (mutual nearest within match_tolerance_px), as a new capture's would be; a left-out
  // target as it is. Empty when the pairing failed.
  std::vector<Correspondence> held;
  [[nodiscard]] bool ok() const { return failure == Failure::kNone; }
};
// The pairing made from scratch on `views` less `out` (nothing left out: the full pairing),
// with the indices of `views`. Nothing is carried over from another pairing.
Pairing pair_targets(const std::vector<TargetView>& views, const CameraModel& camera, const Options& opts,
                     const LeaveOut& out = {});

}  // namespace lasercam::ws::calib::detail

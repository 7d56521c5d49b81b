// Laser-camera calibration from retro-reflective targets (docs/calibration.md).
//
// Two methods share the same inputs, a list of captures (a sweep's cloud in the arm frame at
// the tilt of the image, plus the image):
//  - the paper's: a virtual pinhole image of the sweep (u = f X/Z, v = f Y/Z, reflectivity as
//    grey), reflectors segmented in it and in the camera image, a projective map between the
//    two fitted by normalised DLT. Exact only when the camera and the laser share a centre
//    or the targets lie on one plane; otherwise the parallax is its error.
//  - the full one: 3D reflector centroids, 2D blob centroids, correspondences found by a
//    robust search over assignments, T_camera_arm by PnP with the intrinsics and
//    distortion, refined over all captures together, with a held-out error.
// Images are the workstation's own (lasercam/ws/image.hpp: RGB captures, a grey virtual
// image), so that the public interface needs no OpenCV.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lasercam/result.hpp"
#include "lasercam/transform.hpp"
#include "lasercam/ws/calibration.hpp"
#include "lasercam/ws/cloud.hpp"
#include "lasercam/ws/image.hpp"
#include "lasercam/ws/image_io.hpp"

namespace lasercam::ws::calib {

// ---- Segmentation (the paper: HSV thresholds, opening and closing, blobs of a minimum size,
// centroids). -------------------------------------------------------------------------------

// OpenCV HSV: hue 0..180, saturation and value 0..255. A pixel is a target when its hue is in
// any range and saturation and value are at least the minimums.
struct HueRange {
  int lo = 0;
  int hi = 0;  // inclusive
};
struct HsvThresholds {
  // Defaults: red (both ends of the hue circle), orange and yellow.
  std::vector<HueRange> hues = {{0, 35}, {165, 180}};
  int s_min = 110;
  int v_min = 90;
};

struct BlobParams {
  int open_px = 1;       // radius of the opening's structuring element (0: none)
  int close_px = 2;      // radius of the closing's (0: none)
  double min_area_px = 12.0;
  double max_area_frac = 0.05;  // blobs larger than this fraction of the image are rejected
};

struct Blob {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();  // pixels (x right, y down)
  double area_px = 0.0;
  int min_x = 0, min_y = 0, max_x = 0, max_y = 0;
};

std::vector<Blob> segment_colour(const RgbImage& rgb, const HsvThresholds& hsv, const BlobParams& p);
// Grey image: pixels >= threshold are targets.
std::vector<Blob> segment_grey(const GreyImage& grey, int threshold, const BlobParams& p);

// ---- The paper's virtual image of a sweep. ---------------------------------------------------

// The virtual camera looks along the arm's x axis (its optical frame: z = arm x, x = -arm y,
// y = -arm z), at the laser's origin in the arm frame.
Eigen::Matrix3d R_virtual_arm();

struct VirtualImageParams {
  double angular_res_rad = 0.0087266;  // one pixel per this angle at the centre (0.5 deg)
  double max_half_angle_rad = 1.05;    // points further off axis are not imaged
  double max_intensity = 3.0;          // reflectivity that maps to grey 255 (LMS 0x03: 0..3)
  Eigen::Vector3d origin_arm = Eigen::Vector3d::Zero();  // centre of projection, arm frame
};

struct VirtualImage {
  GreyImage grey;
  HomographyModel model;  // focal_px, size, centre (H left identity)
  Eigen::Matrix3d R_virtual_arm = Eigen::Matrix3d::Identity();
  Eigen::Vector3d origin_arm = Eigen::Vector3d::Zero();
  // Virtual pixel of an arm-frame point; nullopt behind the virtual camera.
  [[nodiscard]] std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_arm) const;
};

VirtualImage render_virtual_image(const Cloud& cloud_arm, const VirtualImageParams& p);

// ---- 3D reflectors. ---------------------------------------------------------------------

struct ReflectorParams {
  float intensity_min = 1.0f;   // a point is reflective at this reflectivity or more
  double cluster_radius_m = 0.08;  // neighbours closer than this join one cluster
  int min_points = 4;
  double max_extent_m = 0.6;    // clusters larger than this are not targets (a shiny wall)
};

struct Reflector {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // arm frame
  int n_points = 0;
  double extent_m = 0.0;  // largest distance of a point from the centroid
};

std::vector<Reflector> find_reflectors(const Cloud& cloud_arm, const ReflectorParams& p);

// ---- Homography (normalised DLT). ---------------------------------------------------------

// dst ~ H src from >= 4 pairs by least squares. Refuses a degenerate layout (three of four
// points collinear, all points near a line, an ill-conditioned system) with a message that
// says how to place the targets.
Result<Eigen::Matrix3d> fit_homography(const std::vector<Eigen::Vector2d>& src,
                                       const std::vector<Eigen::Vector2d>& dst);
Eigen::Vector2d apply_homography(const Eigen::Matrix3d& H, const Eigen::Vector2d& p);

// ---- The calibration itself. ------------------------------------------------------------

struct Capture {
  Cloud cloud_arm;  // the sweep, arm frame at the tilt of the image, with intensity
  RgbImage image;   // the camera image
  std::string label;  // e.g. "sweep 3"
};

struct Options {
  HsvThresholds hsv;
  BlobParams camera_blobs;
  BlobParams laser_blobs{1, 2, 3.0, 0.05};
  int laser_grey_threshold = 60;  // grey level in the virtual image (0..255)
  VirtualImageParams virtual_image;
  ReflectorParams reflectors;
  double match_tolerance_px = 12.0;   // a reprojected target this close to a blob matches it
  double max_baseline_m = 0.5;        // the camera sits this close to the arm origin at most
  int max_targets_per_capture = 12;   // for the assignment search (largest first)
  double outlier_min_px = 3.0;        // pnp: a match is an outlier above this and ...
  double outlier_factor = 5.0;        // ... this times the median residual
  // homography with intrinsics: a reflector the full method matched pairs with the laser blob
  // within this distance of its virtual projection (virtual pixels)
  double laser_pair_tolerance_px = 3.0;
  // Warnings about weak geometry (pnp): fewer matched targets than recommended_targets (both
  // methods), matched blobs spanning less than min_spread_frac of the image's width or
  // height, and targets whose second principal spread is below min_spread_ratio of the first.
  int recommended_targets = 6;
  double min_spread_frac = 0.4;
  double min_spread_ratio = 0.1;
};

enum class Failure { kNone, kNoTargets, kTooFewMatched, kDegenerate };

struct Residual {
  int capture = 0;
  int reflector = 0;  // index in CaptureFindings::reflectors (pnp) or laser_blobs (homography)
  int blob = 0;       // index in CaptureFindings::blobs
  Eigen::Vector3d point_arm = Eigen::Vector3d::Zero();
  Eigen::Vector2d observed_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d predicted_px = Eigen::Vector2d::Zero();
  double heldout_px = -1.0;  // error when this target (or its capture) was left out; < 0 unknown
  [[nodiscard]] double error_px() const { return (predicted_px - observed_px).norm(); }
};

// What was found in one capture, whether or not the calibration succeeded.
struct CaptureFindings {
  std::string label;
  std::vector<Reflector> reflectors;
  std::vector<Blob> blobs;        // camera image
  std::vector<Blob> laser_blobs;  // virtual image (homography method)
  VirtualImage virtual_image;
};

struct Solution {
  Failure failure = Failure::kNone;
  std::string error;  // when failure != kNone: what went wrong and what to do
  std::string method;
  Calibration calibration;  // valid when failure == kNone
  std::vector<CaptureFindings> captures;
  std::vector<Residual> residuals;
  // The held-out error (docs/calibration.md): every fold fitted from scratch without its
  // capture (or target); calibration.heldout_rms_px is over the held-out targets within
  // their fold's outlier rule, all_rms_px over all n of them, outliers of which lie beyond
  // (pnp; the homography has no outlier rule: all n count, outliers is 0).
  struct HeldOut {
    int n = 0;
    int outliers = 0;
    double all_rms_px = -1.0;
  } heldout;
  std::vector<std::string> warnings;
  [[nodiscard]] bool ok() const { return failure == Failure::kNone; }
};

// The detection step both methods share: a capture's 3D reflectors, its virtual image and the
// target blobs in its camera image, and with laser_blobs (the homography's) the reflector
// blobs in the virtual image, at sub-pixel centroids.
CaptureFindings detect_targets(const Capture& capture, const Options& opts, bool laser_blobs);

// The full method. The camera model must carry intrinsics and distortion.
Solution calibrate_pnp(const std::vector<Capture>& captures, const CameraModel& camera,
                       const Options& opts = {});

// The paper's method. With a camera model (K > 0), camera centroids are undistorted before
// the fit and an approximate T_camera_arm (rotation only) is derived from H; without one, the
// raw pixels are used and T_camera_arm is left identity.
Solution calibrate_homography(const std::vector<Capture>& captures,
                              const std::optional<CameraModel>& camera, const Options& opts = {});

// Projects an arm-frame point with the calibration (distortion included); nullopt behind.
std::optional<Eigen::Vector2d> project(const CameraModel& camera, const Isometry& T_camera_arm,
                                       const Eigen::Vector3d& p_arm);

// The report's files (written by write_files, lasercam/ws/image_io.hpp): per capture the
// laser's virtual image (laser_<i>.png) and the camera image (camera_<i>.png) with what was
// found drawn on them, then summary.json.
OutputFiles report_files(const Solution& s, const std::vector<Capture>& captures);
std::string summary_json(const Solution& s);

// Camera intrinsics from chessboard images.
struct IntrinsicsResult {
  CameraModel camera;
  double rms_px = 0.0;
  std::vector<std::string> used;
  std::vector<std::pair<std::string, std::string>> rejected;  // image, why
};
// A chessboard image: its name (its file, in IntrinsicsResult) and its pixels as grey; an
// empty image is one that could not be read, and is rejected as such.
struct ChessboardImage {
  std::string name;
  GreyImage grey;
};
// The camera files are lasercam/ws/calibration.hpp's (read_camera_model, write_camera_model).
Result<IntrinsicsResult> calibrate_intrinsics(const std::vector<ChessboardImage>& images,
                                              int cols, int rows, double square_m);

}  // namespace lasercam::ws::calib

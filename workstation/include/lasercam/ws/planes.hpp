// Planar patches of a sweep (Viejo and Cazorla, IROS 2007: the features of plane-based
// egomotion). Organised sweeps (Cloud::row/col with grid_rows/grid_cols) get their normals
// from grid neighbours and their patches by region growing over the grid; unorganised clouds
// get normals from a voxel neighbourhood and grow over voxels.
//
// A plane is n . x = d with n unit and oriented towards the sensor (the cloud frame's origin),
// so that the same wall seen from two nearby poses has the same normal sign.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::ws {

struct PlanePatch {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, towards the sensor
  double offset = 0.0;                                // d in n . x = d (metres)
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of the points about the centroid
  // In-plane extent: principal axes (unit, orthogonal to the normal) and the half-lengths of
  // the points' spread along them (max |projection| from the centroid), metres.
  Eigen::Vector3d axis_major = Eigen::Vector3d::UnitX();
  Eigen::Vector3d axis_minor = Eigen::Vector3d::UnitY();
  double half_major = 0.0;
  double half_minor = 0.0;
  std::size_t point_count = 0;
  double rms_m = 0.0;  // RMS distance of the points to the plane

  [[nodiscard]] double area_m2() const { return 4.0 * half_major * half_minor; }
  [[nodiscard]] double signed_distance(const Eigen::Vector3d& p) const {
    return normal.dot(p) - offset;
  }
};

struct PlaneOptions {
  // Normals.
  int grid_window = 2;             // organised: half-size of the grid window (5x5)
  int grid_stride = 2;             // organised: normals and growing on every stride-th row/col
  double voxel_m = 0.0;            // unorganised: voxel size; 0 = chosen from the density
  double max_curvature = 0.02;     // lambda_min / sum(lambda): above it a point is not planar
  double max_neighbour_jump = 0.15;  // organised: relative range jump between grid neighbours
  // Region growing.
  double max_normal_angle_deg = 12.0;  // neighbour normal vs region normal
  double max_plane_distance_m = 0.05;  // neighbour point vs region plane
  std::size_t min_points = 60;
  double min_extent_m = 0.25;          // both in-plane half-lengths summed
  double max_rms_m = 0.04;
  std::size_t max_patches = 200;       // largest first
  // The sensor in the cloud's frame, when the caller knows it (mapping sets it from the rig).
  // A patch whose plane passes within min_viewpoint_distance_m of it is then dropped, with its
  // points' normals: a surface through the sensor is seen edge-on, so such a patch is the
  // laser's own scan plane, repeated at one tilt where the arm turns at the end of a nod
  // (docs/registration.md, "Scan-plane patches"). Unset, or a distance of 0, keeps every patch.
  std::optional<Eigen::Vector3d> viewpoint;
  double min_viewpoint_distance_m = 0.15;
  int threads = 0;                     // normals: 0 = all cores
};

struct PlaneExtraction {
  std::vector<PlanePatch> patches;          // largest first
  std::vector<std::int32_t> label;          // per point: patch index or -1
  std::vector<Eigen::Vector3f> normals;     // per point (zero where unknown)
  bool organised = false;
};

// Normals and patches; the cloud is in the sensor's frame (the origin is the viewpoint).
[[nodiscard]] PlaneExtraction extract_planes(const Cloud& cloud, const PlaneOptions& opt = {});

// Per-point normals only (oriented towards the origin; zero where unknown), the same way
// extract_planes computes them. Used by the point-to-plane refinement.
[[nodiscard]] std::vector<Eigen::Vector3f> estimate_normals(const Cloud& cloud,
                                                            const PlaneOptions& opt = {});

// A patch fitted to points (PCA). Exposed for tests and for the matcher.
[[nodiscard]] PlanePatch fit_patch(const std::vector<Eigen::Vector3d>& points);

// The patch moved by T (patch frame -> new frame).
[[nodiscard]] PlanePatch transform_patch(const PlanePatch& p, const Eigen::Matrix3d& R,
                                         const Eigen::Vector3d& t);

}  // namespace lasercam::ws

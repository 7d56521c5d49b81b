// PCL's ICP and GICP as baselines for bench_registration (PCL stays in pcl_baselines.cpp).
#pragma once

#include <Eigen/Geometry>

#include "lasercam/ws/cloud.hpp"

namespace lasercam::bench {

struct BaselineResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  double seconds = 0.0;  // downsampling included
};

// Both clouds voxel-downsampled (pcl::VoxelGrid, voxel_m; voxel_m <= 0: taken as given),
// then aligned from the identity.
BaselineResult pcl_icp(const ws::Cloud& source, const ws::Cloud& target, double voxel_m,
                       double max_correspondence_m);
BaselineResult pcl_gicp(const ws::Cloud& source, const ws::Cloud& target, double voxel_m,
                        double max_correspondence_m);

// The points pcl::VoxelGrid keeps (one centroid per voxel_m voxel), as a cloud of positions:
// the input both sides get when they are compared on the same points.
ws::Cloud pcl_voxelise(const ws::Cloud& cloud, double voxel_m);

}  // namespace lasercam::bench

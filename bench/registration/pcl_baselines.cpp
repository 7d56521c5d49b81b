#include "pcl_baselines.hpp"

#include <chrono>

#include <pcl/filters/voxel_grid.h>
#include <pcl/point_types.h>
#include <pcl/registration/gicp.h>
#include <pcl/registration/icp.h>

namespace lasercam::bench {
namespace {

using PointCloud = pcl::PointCloud<pcl::PointXYZ>;

PointCloud::Ptr to_pcl(const ws::Cloud& c, double voxel_m) {
  PointCloud::Ptr full(new PointCloud);
  full->reserve(c.size());
  for (const auto& p : c.xyz) full->push_back(pcl::PointXYZ(p.x(), p.y(), p.z()));
  if (voxel_m <= 0.0) return full;
  PointCloud::Ptr out(new PointCloud);
  pcl::VoxelGrid<pcl::PointXYZ> vg;
  vg.setInputCloud(full);
  const float v = static_cast<float>(voxel_m);
  vg.setLeafSize(v, v, v);
  vg.filter(*out);
  return out;
}

template <typename Reg>
BaselineResult run(Reg& reg, const ws::Cloud& source, const ws::Cloud& target, double voxel_m,
                   double max_correspondence_m) {
  const auto t0 = std::chrono::steady_clock::now();
  const PointCloud::Ptr s = to_pcl(source, voxel_m);
  const PointCloud::Ptr t = to_pcl(target, voxel_m);
  reg.setInputSource(s);
  reg.setInputTarget(t);
  reg.setMaxCorrespondenceDistance(max_correspondence_m);
  reg.setMaximumIterations(64);
  reg.setTransformationEpsilon(1e-8);
  PointCloud aligned;
  reg.align(aligned);
  BaselineResult r;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.converged = reg.hasConverged();
  r.T_target_source.matrix() = reg.getFinalTransformation().template cast<double>();
  return r;
}

}  // namespace

BaselineResult pcl_icp(const ws::Cloud& source, const ws::Cloud& target, double voxel_m,
                       double max_correspondence_m) {
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  return run(icp, source, target, voxel_m, max_correspondence_m);
}

ws::Cloud pcl_voxelise(const ws::Cloud& cloud, double voxel_m) {
  const PointCloud::Ptr v = to_pcl(cloud, voxel_m);
  ws::Cloud out;
  out.xyz.reserve(v->size());
  for (const pcl::PointXYZ& p : *v) out.xyz.emplace_back(p.x, p.y, p.z);
  return out;
}

BaselineResult pcl_gicp(const ws::Cloud& source, const ws::Cloud& target, double voxel_m,
                        double max_correspondence_m) {
  pcl::GeneralizedIterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> gicp;
  return run(gicp, source, target, voxel_m, max_correspondence_m);
}

}  // namespace lasercam::bench

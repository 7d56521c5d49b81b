// The detection step both calibration methods share (calib.hpp, detect_targets): what a
// capture shows of the targets, found once, before any method matches or fits.
#include <cmath>

#include "lasercam/ws/calib.hpp"

namespace lasercam::ws::calib {
namespace {

// Sub-pixel laser centroids: the mean of the unrounded virtual projections of the reflective
// points that make each blob (the virtual image's pixels are a beam step wide).
void refine_laser_centroids(const Cloud& cloud, const VirtualImage& vi, float intensity_min,
                            std::vector<Blob>& blobs) {
  if (!cloud.has_intensity()) return;
  std::vector<Eigen::Vector2d> sum(blobs.size(), Eigen::Vector2d::Zero());
  std::vector<int> n(blobs.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.intensity[i] < intensity_min) continue;
    const auto uv = vi.project(cloud.xyz[i].cast<double>());
    if (!uv) continue;
    const double u = std::round(uv->x()), v = std::round(uv->y());
    for (std::size_t b = 0; b < blobs.size(); ++b) {
      if (u >= blobs[b].min_x && u <= blobs[b].max_x && v >= blobs[b].min_y && v <= blobs[b].max_y) {
        sum[b] += *uv;
        ++n[b];
        break;
      }
    }
  }
  for (std::size_t b = 0; b < blobs.size(); ++b) {
    if (n[b] > 0) blobs[b].centroid = sum[b] / n[b];
  }
}

}  // namespace

CaptureFindings detect_targets(const Capture& capture, const Options& opts, bool laser_blobs) {
  CaptureFindings f;
  f.label = capture.label;
  f.reflectors = find_reflectors(capture.cloud_arm, opts.reflectors);
  f.virtual_image = render_virtual_image(capture.cloud_arm, opts.virtual_image);
  if (laser_blobs) {
    f.laser_blobs = segment_grey(f.virtual_image.grey, opts.laser_grey_threshold, opts.laser_blobs);
    refine_laser_centroids(capture.cloud_arm, f.virtual_image, opts.reflectors.intensity_min, f.laser_blobs);
  }
  f.blobs = segment_colour(capture.image, opts.hsv, opts.camera_blobs);
  return f;
}

}  // namespace lasercam::ws::calib

// The paper's segmentation (HSV or intensity threshold, opening, closing, blobs of a minimum
// size, centroids), its virtual image of a sweep, and the 3D reflector clusters.
#include <algorithm>
#include <cmath>
#include <numeric>

#include <opencv2/imgproc.hpp>

#include "cv_util.hpp"

namespace lasercam::ws::calib {
namespace {

cv::Mat ellipse_kernel(int radius) {
  return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1));
}

std::vector<Blob> blobs_of_mask(cv::Mat mask, const BlobParams& p) {
  if (p.open_px > 0) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, ellipse_kernel(p.open_px));
  if (p.close_px > 0) cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, ellipse_kernel(p.close_px));
  cv::Mat labels;
  cv::Mat stats;
  cv::Mat centroids;
  const int n = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  const double max_area = p.max_area_frac * static_cast<double>(mask.total());
  std::vector<Blob> out;
  for (int i = 1; i < n; ++i) {
    const double area = stats.at<int>(i, cv::CC_STAT_AREA);
    if (area < p.min_area_px || area > max_area) continue;
    // A blob cut by the image border has its centroid off the target's.
    const int x0 = stats.at<int>(i, cv::CC_STAT_LEFT), y0 = stats.at<int>(i, cv::CC_STAT_TOP);
    if (x0 <= 0 || y0 <= 0 || x0 + stats.at<int>(i, cv::CC_STAT_WIDTH) >= mask.cols ||
        y0 + stats.at<int>(i, cv::CC_STAT_HEIGHT) >= mask.rows) {
      continue;
    }
    Blob b;
    b.centroid = {centroids.at<double>(i, 0), centroids.at<double>(i, 1)};
    b.area_px = area;
    b.min_x = stats.at<int>(i, cv::CC_STAT_LEFT);
    b.min_y = stats.at<int>(i, cv::CC_STAT_TOP);
    b.max_x = b.min_x + stats.at<int>(i, cv::CC_STAT_WIDTH) - 1;
    b.max_y = b.min_y + stats.at<int>(i, cv::CC_STAT_HEIGHT) - 1;
    out.push_back(b);
  }
  // Largest first: the assignment search takes the largest when it must limit itself.
  std::sort(out.begin(), out.end(), [](const Blob& a, const Blob& b) { return a.area_px > b.area_px; });
  return out;
}

}  // namespace

std::vector<Blob> segment_colour(const RgbImage& rgb, const HsvThresholds& hsv, const BlobParams& p) {
  if (rgb.empty()) return {};
  cv::Mat h;
  cv::cvtColor(detail::as_mat(rgb), h, cv::COLOR_RGB2HSV);
  cv::Mat mask = cv::Mat::zeros(h.size(), CV_8U);
  for (const HueRange& r : hsv.hues) {
    cv::Mat m;
    cv::inRange(h, cv::Scalar(r.lo, hsv.s_min, hsv.v_min), cv::Scalar(r.hi, 255, 255), m);
    mask |= m;
  }
  return blobs_of_mask(mask, p);
}

std::vector<Blob> segment_grey(const GreyImage& grey, int threshold, const BlobParams& p) {
  if (grey.empty()) return {};
  cv::Mat mask;
  cv::threshold(detail::as_mat(grey), mask, threshold - 0.5, 255, cv::THRESH_BINARY);
  return blobs_of_mask(mask, p);
}

Eigen::Matrix3d R_virtual_arm() {
  Eigen::Matrix3d R;
  R << 0, -1, 0,  //
      0, 0, -1,   //
      1, 0, 0;
  return R;
}

std::optional<Eigen::Vector2d> VirtualImage::project(const Eigen::Vector3d& p_arm) const {
  const Eigen::Vector3d v = R_virtual_arm * (p_arm - origin_arm);
  if (v.z() <= 1e-6) return std::nullopt;
  return Eigen::Vector2d(model.focal_px * v.x() / v.z() + model.cx,
                         model.focal_px * v.y() / v.z() + model.cy);
}

VirtualImage render_virtual_image(const Cloud& cloud, const VirtualImageParams& p) {
  VirtualImage vi;
  vi.R_virtual_arm = R_virtual_arm();
  vi.origin_arm = p.origin_arm;
  // One pixel per beam step at the centre of the image.
  vi.model.focal_px = 1.0 / std::tan(p.angular_res_rad);
  const double f = vi.model.focal_px;
  const double lim = std::tan(p.max_half_angle_rad);
  // A fixed frame (not the data's extent), so that every capture's virtual image shares one
  // pinhole model and one homography serves them all.
  const int half = static_cast<int>(std::ceil(f * lim));
  vi.model.cx = half;
  vi.model.cy = half;
  vi.model.width = 2 * half + 1;
  vi.model.height = 2 * half + 1;
  std::vector<Eigen::Vector2d> uv(cloud.size());
  std::vector<bool> in(cloud.size(), false);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3d v = vi.R_virtual_arm * (cloud.xyz[i].cast<double>() - p.origin_arm);
    if (v.z() <= 1e-3) continue;
    const double x = v.x() / v.z();
    const double y = v.y() / v.z();
    if (std::abs(x) > lim || std::abs(y) > lim) continue;
    uv[i] = {f * x, f * y};
    in[i] = true;
  }
  cv::Mat grey = cv::Mat::zeros(vi.model.height, vi.model.width, CV_8U);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!in[i]) continue;
    const int u = static_cast<int>(std::lround(uv[i].x() + vi.model.cx));
    const int v = static_cast<int>(std::lround(uv[i].y() + vi.model.cy));
    if (u < 0 || v < 0 || u >= grey.cols || v >= grey.rows) continue;
    const double inten = cloud.has_intensity() ? cloud.intensity[i] : 0.0;
    const int g = std::clamp(static_cast<int>(std::lround(255.0 * inten / p.max_intensity)), 0, 255);
    auto& px = grey.at<std::uint8_t>(v, u);
    px = std::max<std::uint8_t>(px, static_cast<std::uint8_t>(g));
  }
  vi.grey = detail::grey_of_mat(grey);
  return vi;
}

std::vector<Reflector> find_reflectors(const Cloud& cloud, const ReflectorParams& p) {
  std::vector<Eigen::Vector3d> pts;
  std::vector<double> wts;  // reflectivity: beams only partly on the target read lower
  if (!cloud.has_intensity()) return {};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.intensity[i] >= p.intensity_min && cloud.xyz[i].allFinite()) {
      pts.push_back(cloud.xyz[i].cast<double>());
      wts.push_back(cloud.intensity[i]);
    }
  }
  // Euclidean clustering by union-find; reflective points are few.
  std::vector<int> parent(pts.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  const double r2 = p.cluster_radius_m * p.cluster_radius_m;
  // Sort by x so that the inner loop stops early.
  std::vector<int> order(pts.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int a, int b) { return pts[a].x() < pts[b].x(); });
  for (std::size_t a = 0; a < order.size(); ++a) {
    for (std::size_t b = a + 1; b < order.size(); ++b) {
      const Eigen::Vector3d& pa = pts[order[a]];
      const Eigen::Vector3d& pb = pts[order[b]];
      if (pb.x() - pa.x() > p.cluster_radius_m) break;
      if ((pa - pb).squaredNorm() <= r2) parent[find(order[a])] = find(order[b]);
    }
  }
  std::vector<std::vector<int>> groups(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) groups[find(static_cast<int>(i))].push_back(static_cast<int>(i));
  std::vector<Reflector> out;
  for (const auto& g : groups) {
    if (static_cast<int>(g.size()) < p.min_points) continue;
    Reflector r;
    double wsum = 0;
    for (int i : g) {
      r.centroid += wts[i] * pts[i];
      wsum += wts[i];
    }
    r.centroid /= wsum;
    for (int i : g) r.extent_m = std::max(r.extent_m, (pts[i] - r.centroid).norm());
    r.n_points = static_cast<int>(g.size());
    if (r.extent_m > p.max_extent_m) continue;
    out.push_back(r);
  }
  std::sort(out.begin(), out.end(), [](const Reflector& a, const Reflector& b) { return a.n_points > b.n_points; });
  return out;
}

}  // namespace lasercam::ws::calib

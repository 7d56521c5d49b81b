// Planar patches: normals (grid or voxel neighbourhood), region growing, PCA fits.
#include "lasercam/ws/planes.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <numeric>
#include <unordered_map>

#include <Eigen/Eigenvalues>

#include "core/parallel.hpp"
#include "registration/voxel_key.hpp"

namespace lasercam::ws {
namespace {

// Running first and second moments of a point set.
struct Moments {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d outer = Eigen::Matrix3d::Zero();
  std::size_t n = 0;

  void add(const Eigen::Vector3d& p) {
    sum += p;
    // The six distinct products, mirrored (x*y == y*x exactly): p p^T without a general product.
    const double xx = p.x() * p.x(), xy = p.x() * p.y(), xz = p.x() * p.z();
    const double yy = p.y() * p.y(), yz = p.y() * p.z(), zz = p.z() * p.z();
    outer(0, 0) += xx;
    outer(0, 1) += xy;
    outer(0, 2) += xz;
    outer(1, 0) += xy;
    outer(1, 1) += yy;
    outer(1, 2) += yz;
    outer(2, 0) += xz;
    outer(2, 1) += yz;
    outer(2, 2) += zz;
    ++n;
  }
  void add(const Moments& m) {
    sum += m.sum;
    outer += m.outer;
    n += m.n;
  }
  [[nodiscard]] Eigen::Vector3d mean() const { return sum / static_cast<double>(n); }
  [[nodiscard]] Eigen::Matrix3d covariance() const {
    const Eigen::Vector3d mu = mean();
    return outer / static_cast<double>(n) - mu * mu.transpose();
  }
};

struct PlaneFit {
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  double curvature = 1.0;  // lambda_min / trace
  bool ok = false;
};

// Normal towards the origin (the viewpoint): n . (0 - c) > 0.
PlaneFit fit_moments(const Moments& m) {
  PlaneFit f;
  if (m.n < 3) return f;
  const Eigen::Vector3d mu = m.mean();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(m.covariance());
  const Eigen::Vector3d ev = es.eigenvalues().cwiseMax(0.0);
  const double tr = ev.sum();
  if (!(tr > 0.0)) return f;
  f.normal = es.eigenvectors().col(0).normalized();
  if (f.normal.dot(mu) > 0.0) f.normal = -f.normal;
  f.d = f.normal.dot(mu);
  f.curvature = ev(0) / tr;
  // Two spread directions needed: a line (ev(1) ~ 0) has no plane.
  f.ok = ev(1) > 4.0 * ev(0) + 1e-12;
  return f;
}

double angle_cos_limit(double deg) { return std::cos(deg * std::numbers::pi / 180.0); }

// Per-point normal and curvature on the grid: PCA of the window's neighbours that are not
// across a depth jump.
void grid_normals(const Cloud& cloud, const PlaneOptions& opt, std::vector<Eigen::Vector3f>& normals,
                  std::vector<float>& curvature) {
  const int rows = cloud.grid_rows;
  const int cols = cloud.grid_cols;
  std::vector<std::int32_t> grid(static_cast<std::size_t>(rows) * cols, -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int r = cloud.row[i];
    const int c = cloud.col[i];
    if (r < rows && c < cols) grid[static_cast<std::size_t>(r) * cols + c] = static_cast<int>(i);
  }
  normals.assign(cloud.size(), Eigen::Vector3f::Zero());
  curvature.assign(cloud.size(), 1.0f);
  std::vector<float> range(cloud.size());  // once per point, not once per window it is in
  for (std::size_t i = 0; i < cloud.size(); ++i) range[i] = cloud.xyz[i].norm();
  const int w = std::max(1, opt.grid_window);
  detail::parallel_chunks(cloud.size(), 4096, opt.threads, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t i = b; i < e; ++i) {
      const int r0 = cloud.row[i];
      const int c0 = cloud.col[i];
      const Eigen::Vector3f& p0 = cloud.xyz[i];
      const float range0 = range[i];
      if (!(range0 > 0.0f) || r0 >= rows || c0 >= cols) continue;
      const float jump = static_cast<float>(opt.max_neighbour_jump) * range0;
      Moments m;
      for (int r = std::max(0, r0 - w); r <= std::min(rows - 1, r0 + w); ++r) {
        for (int c = std::max(0, c0 - w); c <= std::min(cols - 1, c0 + w); ++c) {
          const int j = grid[static_cast<std::size_t>(r) * cols + c];
          if (j < 0) continue;
          const Eigen::Vector3f& p = cloud.xyz[j];
          if (std::abs(range[j] - range0) > jump) continue;
          m.add((p - p0).cast<double>());
        }
      }
      if (m.n < 6) continue;
      const PlaneFit f = fit_moments(m);
      if (!f.ok) continue;
      Eigen::Vector3f n = f.normal.cast<float>();
      if (n.dot(p0) > 0.0f) n = -n;  // the local fit was about p0: orient by the point itself
      normals[i] = n;
      curvature[i] = static_cast<float>(f.curvature);
    }
  });
}

// Voxel grid of a cloud with per-voxel moments.
struct VoxelCells {
  double size = 0.1;
  std::unordered_map<detail::VoxelKey, std::int32_t, detail::VoxelKeyHash> index;
  std::vector<detail::VoxelKey> keys;
  std::vector<Moments> moments;
  std::vector<std::int32_t> point_cell;  // per point
};

VoxelCells build_cells(const Cloud& cloud, double size) {
  VoxelCells v;
  v.size = size;
  v.point_cell.resize(cloud.size());
  v.index.reserve(cloud.size() / 4 + 16);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const detail::VoxelKey k = detail::voxel_key(cloud.xyz[i], static_cast<float>(size));
    auto [it, inserted] = v.index.try_emplace(k, static_cast<std::int32_t>(v.keys.size()));
    if (inserted) {
      v.keys.push_back(k);
      v.moments.emplace_back();
    }
    v.moments[it->second].add(cloud.xyz[i].cast<double>());
    v.point_cell[i] = it->second;
  }
  return v;
}

// Per-voxel normal from the moments of the voxel and its 26 neighbours.
void cell_normals(const VoxelCells& v, int threads, std::vector<PlaneFit>& fits) {
  fits.assign(v.keys.size(), PlaneFit{});
  detail::parallel_chunks(v.keys.size(), 2048, threads, [&](std::size_t b, std::size_t e, int) {
    for (std::size_t c = b; c < e; ++c) {
      Moments m;
      const detail::VoxelKey& k = v.keys[c];
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = v.index.find({k.x + dx, k.y + dy, k.z + dz});
            if (it != v.index.end()) m.add(v.moments[it->second]);
          }
      if (m.n < 6) continue;
      fits[c] = fit_moments(m);
    }
  });
}

double choose_voxel(const Cloud& cloud, double requested) {
  if (requested > 0.0) return requested;
  // Surface density: points per voxel grows with the square of its size. Aim for ~10 points
  // in each occupied voxel so that a 3x3x3 neighbourhood holds enough for a normal.
  double v = 0.1;
  for (int round = 0; round < 3; ++round) {
    std::unordered_map<detail::VoxelKey, int, detail::VoxelKeyHash> cells;
    cells.reserve(cloud.size() / 4 + 16);
    const std::size_t stride = std::max<std::size_t>(1, cloud.size() / 50000);
    std::size_t used = 0;
    for (std::size_t i = 0; i < cloud.size(); i += stride, ++used)
      ++cells[detail::voxel_key(cloud.xyz[i], static_cast<float>(v))];
    if (cells.empty()) return v;
    const double mean = static_cast<double>(used * stride) / static_cast<double>(cells.size());
    v *= std::clamp(std::sqrt(10.0 / mean), 0.5, 2.0);
  }
  return std::clamp(v, 0.02, 1.0);
}

// Region growing over a graph of items (grid points or voxels): each item has a position, a
// normal and a curvature; neighbours(i, out) lists its neighbours.
template <typename Neighbours>
std::vector<std::int32_t> grow_regions(std::size_t n, const std::vector<Eigen::Vector3d>& pos,
                                       const std::vector<Eigen::Vector3d>& nrm,
                                       const std::vector<float>& curv,
                                       const std::vector<std::size_t>& weight,
                                       const PlaneOptions& opt, std::size_t min_weight,
                                       Neighbours&& neighbours) {
  std::vector<std::int32_t> label(n, -1);
  // Seeds flattest first: (curvature bits, index) packed in one word, so that the sort
  // compares integers (the bits of a non-negative float order as the float does) and ties go
  // by index.
  std::vector<std::uint64_t> order;
  for (std::size_t i = 0; i < n; ++i)
    if (curv[i] < opt.max_curvature && curv[i] >= 0.0f && nrm[i].squaredNorm() > 0.5)
      order.push_back((std::uint64_t{std::bit_cast<std::uint32_t>(curv[i])} << 32) | i);
  std::sort(order.begin(), order.end());
  std::vector<std::uint32_t> seeds(order.size());
  for (std::size_t k = 0; k < order.size(); ++k) seeds[k] = static_cast<std::uint32_t>(order[k]);
  const double cos_max = angle_cos_limit(opt.max_normal_angle_deg);
  std::vector<std::uint32_t> queue, members, nb;
  std::vector<std::uint8_t> tried(n, 0);
  std::int32_t next_label = 0;
  for (std::uint32_t s : seeds) {
    if (label[s] >= 0 || tried[s]) continue;
    tried[s] = 1;
    Eigen::Vector3d rn = nrm[s];
    double rd = rn.dot(pos[s]);
    Moments m;
    m.add(pos[s]);
    std::size_t w = weight[s];
    std::size_t refit_at = 16;
    queue.assign(1, s);
    members.assign(1, s);
    label[s] = next_label;
    for (std::size_t qi = 0; qi < queue.size(); ++qi) {
      nb.clear();
      neighbours(queue[qi], nb);
      for (std::uint32_t j : nb) {
        if (label[j] >= 0 || curv[j] >= opt.max_curvature * 2.0) continue;
        if (std::abs(nrm[j].dot(rn)) < cos_max) continue;
        if (std::abs(rn.dot(pos[j]) - rd) > opt.max_plane_distance_m) continue;
        label[j] = next_label;
        queue.push_back(j);
        members.push_back(j);
        m.add(pos[j]);
        w += weight[j];
        if (members.size() >= refit_at) {
          const PlaneFit f = fit_moments(m);
          if (f.ok) {
            rn = f.normal.dot(rn) < 0.0 ? Eigen::Vector3d(-f.normal) : f.normal;
            rd = rn.dot(m.mean());
          }
          refit_at *= 2;
        }
      }
    }
    if (w < min_weight) {
      for (std::uint32_t j : members) {
        label[j] = -1;
        tried[j] = 1;  // a small region's members do not seed again
      }
      continue;
    }
    ++next_label;
  }
  return label;
}

// Patches from labelled points; relabels so that patches are largest first and only the
// accepted ones keep a label.
std::vector<PlanePatch> patches_from_labels(const Cloud& cloud, std::vector<std::int32_t>& label,
                                            const PlaneOptions& opt) {
  std::int32_t nl = 0;
  for (auto l : label) nl = std::max(nl, l + 1);
  std::vector<std::vector<Eigen::Vector3d>> pts(nl);
  for (std::size_t i = 0; i < label.size(); ++i)
    if (label[i] >= 0) pts[label[i]].push_back(cloud.xyz[i].cast<double>());
  std::vector<std::pair<PlanePatch, std::int32_t>> kept;
  for (std::int32_t l = 0; l < nl; ++l) {
    if (pts[l].size() < opt.min_points) continue;
    PlanePatch p = fit_patch(pts[l]);
    if (p.rms_m > opt.max_rms_m) continue;
    if (p.half_major + p.half_minor < opt.min_extent_m) continue;
    kept.emplace_back(std::move(p), l);
  }
  std::sort(kept.begin(), kept.end(),
            [](const auto& a, const auto& b) { return a.first.point_count > b.first.point_count; });
  if (kept.size() > opt.max_patches) kept.resize(opt.max_patches);
  std::vector<std::int32_t> remap(nl, -1);
  std::vector<PlanePatch> out;
  for (std::size_t k = 0; k < kept.size(); ++k) {
    remap[kept[k].second] = static_cast<std::int32_t>(k);
    out.push_back(kept[k].first);
  }
  for (auto& l : label)
    if (l >= 0) l = remap[l];
  return out;
}

std::vector<Eigen::Vector3d> to_double(const std::vector<Eigen::Vector3f>& v) {
  std::vector<Eigen::Vector3d> out(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out[i] = v[i].cast<double>();
  return out;
}

PlaneExtraction extract_organised_full(const Cloud& cloud, const PlaneOptions& opt) {
  PlaneExtraction ex;
  ex.organised = true;
  std::vector<float> curv;
  grid_normals(cloud, opt, ex.normals, curv);
  const int rows = cloud.grid_rows;
  const int cols = cloud.grid_cols;
  std::vector<std::int32_t> grid(static_cast<std::size_t>(rows) * cols, -1);
  for (std::size_t i = 0; i < cloud.size(); ++i)
    if (cloud.row[i] < rows && cloud.col[i] < cols)
      grid[static_cast<std::size_t>(cloud.row[i]) * cols + cloud.col[i]] = static_cast<int>(i);
  const std::vector<Eigen::Vector3d> pos = to_double(cloud.xyz);
  const std::vector<Eigen::Vector3d> nrm = to_double(ex.normals);
  const std::vector<std::size_t> weight(cloud.size(), 1);
  ex.label = grow_regions(cloud.size(), pos, nrm, curv, weight, opt, opt.min_points,
                          [&](std::uint32_t i, std::vector<std::uint32_t>& out) {
                            const int r0 = cloud.row[i];
                            const int c0 = cloud.col[i];
                            const float jump = static_cast<float>(opt.max_neighbour_jump) *
                                               cloud.xyz[i].norm();
                            for (int dr = -1; dr <= 1; ++dr)
                              for (int dc = -1; dc <= 1; ++dc) {
                                const int r = r0 + dr;
                                const int c = c0 + dc;
                                if ((dr == 0 && dc == 0) || r < 0 || c < 0 || r >= rows ||
                                    c >= cols)
                                  continue;
                                const int j = grid[static_cast<std::size_t>(r) * cols + c];
                                if (j < 0) continue;
                                if ((cloud.xyz[j] - cloud.xyz[i]).norm() > jump) continue;
                                out.push_back(static_cast<std::uint32_t>(j));
                              }
                          });
  ex.patches = patches_from_labels(cloud, ex.label, opt);
  return ex;
}

// Normals and region growing on every stride-th row and column (a quarter of the points at
// stride 2, the window keeping its span), then every point joins the patch of a neighbouring
// sub-grid point when it lies on that patch's plane, and the patches are refitted on all
// their points.
PlaneExtraction extract_organised(const Cloud& cloud, const PlaneOptions& opt) {
  const int s = std::max(1, opt.grid_stride);
  if (s == 1) return extract_organised_full(cloud, opt);
  Cloud sub;
  sub.grid_rows = (cloud.grid_rows + s - 1) / s;
  sub.grid_cols = (cloud.grid_cols + s - 1) / s;
  std::vector<std::int32_t> sub_at(static_cast<std::size_t>(sub.grid_rows) * sub.grid_cols, -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (cloud.row[i] % s != 0 || cloud.col[i] % s != 0 || cloud.row[i] >= cloud.grid_rows ||
        cloud.col[i] >= cloud.grid_cols)
      continue;
    const int r = cloud.row[i] / s, c = cloud.col[i] / s;
    sub_at[static_cast<std::size_t>(r) * sub.grid_cols + c] = static_cast<std::int32_t>(sub.size());
    sub.xyz.push_back(cloud.xyz[i]);
    sub.row.push_back(static_cast<std::uint16_t>(r));
    sub.col.push_back(static_cast<std::uint16_t>(c));
  }
  PlaneOptions so = opt;
  so.grid_window = std::max(1, opt.grid_window / s);
  so.max_neighbour_jump = opt.max_neighbour_jump * s;
  so.min_points = std::max<std::size_t>(8, opt.min_points / static_cast<std::size_t>(s * s));
  const PlaneExtraction se = extract_organised_full(sub, so);

  PlaneExtraction ex;
  ex.organised = true;
  ex.normals.assign(cloud.size(), Eigen::Vector3f::Zero());
  ex.label.assign(cloud.size(), -1);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const int r0 = cloud.row[i] / s, c0 = cloud.col[i] / s;
    const Eigen::Vector3f& p = cloud.xyz[i];
    bool have_normal = false;
    for (int dr = 0; dr <= 1 && ex.label[i] < 0; ++dr)
      for (int dc = 0; dc <= 1 && ex.label[i] < 0; ++dc) {
        const int r = r0 + dr, c = c0 + dc;
        if (r >= sub.grid_rows || c >= sub.grid_cols) continue;
        const std::int32_t j = sub_at[static_cast<std::size_t>(r) * sub.grid_cols + c];
        if (j < 0) continue;
        if (!have_normal && se.normals[j].squaredNorm() > 0.5f) {
          ex.normals[i] = se.normals[j].dot(p) > 0.0f ? Eigen::Vector3f(-se.normals[j]) : se.normals[j];
          have_normal = true;
        }
        const std::int32_t l = se.label[j];
        if (l < 0) continue;
        const PlanePatch& pp = se.patches[l];
        if (std::abs(pp.signed_distance(p.cast<double>())) <= opt.max_plane_distance_m) ex.label[i] = l;
      }
  }
  ex.patches = patches_from_labels(cloud, ex.label, opt);
  return ex;
}

PlaneExtraction extract_unorganised(const Cloud& cloud, const PlaneOptions& opt) {
  PlaneExtraction ex;
  const double vsize = choose_voxel(cloud, opt.voxel_m);
  const VoxelCells cells = build_cells(cloud, vsize);
  std::vector<PlaneFit> fits;
  cell_normals(cells, opt.threads, fits);
  const std::size_t nc = cells.keys.size();
  std::vector<Eigen::Vector3d> pos(nc), nrm(nc, Eigen::Vector3d::Zero());
  std::vector<float> curv(nc, 1.0f);
  std::vector<std::size_t> weight(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    pos[c] = cells.moments[c].mean();
    weight[c] = cells.moments[c].n;
    if (fits[c].ok) {
      nrm[c] = fits[c].normal;
      curv[c] = static_cast<float>(fits[c].curvature);
    }
  }
  // Voxel planes are coarser than grid windows: allow a voxel's worth of plane distance.
  PlaneOptions vopt = opt;
  vopt.max_plane_distance_m = std::max(opt.max_plane_distance_m, 0.5 * vsize);
  const std::vector<std::int32_t> cell_label = grow_regions(
      nc, pos, nrm, curv, weight, vopt, opt.min_points,
      [&](std::uint32_t c, std::vector<std::uint32_t>& out) {
        const detail::VoxelKey& k = cells.keys[c];
        for (int dx = -1; dx <= 1; ++dx)
          for (int dy = -1; dy <= 1; ++dy)
            for (int dz = -1; dz <= 1; ++dz) {
              if (dx == 0 && dy == 0 && dz == 0) continue;
              auto it = cells.index.find({k.x + dx, k.y + dy, k.z + dz});
              if (it != cells.index.end()) out.push_back(static_cast<std::uint32_t>(it->second));
            }
      });
  ex.normals.assign(cloud.size(), Eigen::Vector3f::Zero());
  ex.label.assign(cloud.size(), -1);
  // Region planes, then points of the region's voxels close to the region plane.
  std::int32_t nl = 0;
  for (auto l : cell_label) nl = std::max(nl, l + 1);
  std::vector<Moments> region(nl);
  for (std::size_t c = 0; c < nc; ++c)
    if (cell_label[c] >= 0) region[cell_label[c]].add(cells.moments[c]);
  std::vector<PlaneFit> rfit(nl);
  for (std::int32_t l = 0; l < nl; ++l) rfit[l] = fit_moments(region[l]);
  const double keep_m = std::max(opt.max_plane_distance_m, 0.3 * vsize);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const std::int32_t c = cells.point_cell[i];
    if (fits[c].ok) {
      Eigen::Vector3f n = fits[c].normal.cast<float>();
      if (n.dot(cloud.xyz[i]) > 0.0f) n = -n;
      ex.normals[i] = n;
    }
    const std::int32_t l = cell_label[c];
    if (l < 0 || !rfit[l].ok) continue;
    if (std::abs(rfit[l].normal.dot(cloud.xyz[i].cast<double>()) - rfit[l].d) <= keep_m)
      ex.label[i] = l;
  }
  ex.patches = patches_from_labels(cloud, ex.label, opt);
  return ex;
}

}  // namespace

PlanePatch fit_patch(const std::vector<Eigen::Vector3d>& points) {
  PlanePatch p;
  p.point_count = points.size();
  if (points.size() < 3) return p;
  Moments m;
  for (const auto& q : points) m.add(q);
  p.centroid = m.mean();
  p.covariance = m.covariance();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es;
  es.computeDirect(p.covariance);
  p.normal = es.eigenvectors().col(0).normalized();
  if (p.normal.dot(p.centroid) > 0.0) p.normal = -p.normal;
  p.offset = p.normal.dot(p.centroid);
  p.axis_major = es.eigenvectors().col(2).normalized();
  p.axis_minor = p.normal.cross(p.axis_major).normalized();
  double a = 0.0, b = 0.0;
  for (const auto& q : points) {
    const Eigen::Vector3d d = q - p.centroid;
    a = std::max(a, std::abs(d.dot(p.axis_major)));
    b = std::max(b, std::abs(d.dot(p.axis_minor)));
  }
  p.half_major = a;
  p.half_minor = b;
  p.rms_m = std::sqrt(std::max(0.0, es.eigenvalues()(0)));
  return p;
}

PlanePatch transform_patch(const PlanePatch& p, const Eigen::Matrix3d& R,
                           const Eigen::Vector3d& t) {
  PlanePatch q = p;
  q.normal = R * p.normal;
  q.centroid = R * p.centroid + t;
  q.offset = q.normal.dot(q.centroid);
  q.covariance = R * p.covariance * R.transpose();
  q.axis_major = R * p.axis_major;
  q.axis_minor = R * p.axis_minor;
  return q;
}

std::vector<Eigen::Vector3f> estimate_normals(const Cloud& cloud, const PlaneOptions& opt) {
  if (cloud.has_grid() && cloud.grid_rows > 0 && cloud.grid_cols > 0) {
    std::vector<Eigen::Vector3f> normals;
    std::vector<float> curv;
    grid_normals(cloud, opt, normals, curv);
    return normals;
  }
  // (Grid normals at every point: the ICP wants them where extract_planes' stride skips.)
  const VoxelCells cells = build_cells(cloud, choose_voxel(cloud, opt.voxel_m));
  std::vector<PlaneFit> fits;
  cell_normals(cells, opt.threads, fits);
  std::vector<Eigen::Vector3f> normals(cloud.size(), Eigen::Vector3f::Zero());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const PlaneFit& f = fits[cells.point_cell[i]];
    if (!f.ok) continue;
    Eigen::Vector3f n = f.normal.cast<float>();
    if (n.dot(cloud.xyz[i]) > 0.0f) n = -n;
    normals[i] = n;
  }
  return normals;
}

namespace {

// Drops the patches whose plane passes near the sensor (PlaneOptions::viewpoint, when set), and
// their points' normals. The laser cannot see a surface that contains it; the patches that do are
// made of scans repeated at one tilt (the arm slowing, turning and dwelling at the end of a
// nod), whose points all lie in that scan's plane: across a wall and the floor they form a
// "plane" with the tilt's normal, which matches the same artefact of the next sweep.
void drop_scan_planes(PlaneExtraction& ex, const PlaneOptions& opt) {
  const std::size_t np = ex.patches.size();
  if (np == 0 || !opt.viewpoint || !(opt.min_viewpoint_distance_m > 0.0)) return;
  std::vector<std::int32_t> remap(np, -1);
  std::vector<PlanePatch> kept;
  kept.reserve(np);
  for (std::size_t k = 0; k < np; ++k) {
    if (std::abs(ex.patches[k].signed_distance(*opt.viewpoint)) < opt.min_viewpoint_distance_m)
      continue;
    remap[k] = static_cast<std::int32_t>(kept.size());
    kept.push_back(ex.patches[k]);
  }
  if (kept.size() == np) return;
  for (std::size_t i = 0; i < ex.label.size(); ++i) {
    if (ex.label[i] < 0) continue;
    const std::int32_t l = remap[static_cast<std::size_t>(ex.label[i])];
    if (l < 0 && i < ex.normals.size()) ex.normals[i] = Eigen::Vector3f::Zero();
    ex.label[i] = l;
  }
  ex.patches = std::move(kept);
}

}  // namespace

PlaneExtraction extract_planes(const Cloud& cloud, const PlaneOptions& opt) {
  PlaneExtraction ex = cloud.has_grid() && cloud.grid_rows > 0 && cloud.grid_cols > 0
                           ? extract_organised(cloud, opt)
                           : extract_unorganised(cloud, opt);
  drop_scan_planes(ex, opt);
  return ex;
}

}  // namespace lasercam::ws

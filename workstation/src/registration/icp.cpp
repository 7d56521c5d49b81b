// Point-to-plane ICP on a voxel hash map of the target: Gauss-Newton on the 6-DoF left
// perturbation, a robust kernel, a correspondence gate that shrinks with the residuals, and
// the correspondences and normal equations spread over all cores.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "core/parallel.hpp"
#include "lasercam/ws/registration.hpp"
#include "registration/voxel_key.hpp"

namespace lasercam::ws {

// Cells in an open-addressing table (linear probing) from the packed cell key to the cell's
// run of points; points are stored cell by cell. A slot holds key, first and count together:
// one cache line per probe.
struct IcpTarget::Impl {
  struct Slot {
    std::uint64_t key;  // kEmpty or a packed cell
    std::uint32_t first, count;
  };
  float cell = 0.3f;
  std::vector<Eigen::Vector3f> pts;
  std::vector<Eigen::Vector3f> nrm;
  std::vector<Slot> slots;
  std::size_t mask = 0;

  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  static std::uint64_t pack(const detail::VoxelKey& k) { return detail::pack_key(k); }
  std::size_t slot(std::uint64_t key) const {
    return detail::table_slot(key, mask);
  }
  // The run of cell key, or count 0.
  std::pair<std::uint32_t, std::uint32_t> find(std::uint64_t key) const {
    std::size_t s = slot(key);
    while (slots[s].key != kEmpty) {
      if (slots[s].key == key) return {slots[s].first, slots[s].count};
      s = (s + 1) & mask;
    }
    return {0, 0};
  }
};

namespace {

// Thins points to one per voxel of size v: the centroid of the voxel's usable points (and
// the normalised mean of their normals, when normals is given; a voxel whose normals
// disagree, across a thin edge or a corner, is left out), voxels in order of first
// appearance. Not the first point of each voxel: which point comes first in a voxel
// depends on its noise (along a ray at grazing incidence, the first scan line to reach a
// voxel of the floor gets there with a long range, below the floor), and that bias, a
// different one in source and target, tilted the fine ICP by 0.02 degree and lowered it by
// 1.5 mm on the benchmark's 0.3 m pair (docs/registration.md, "Thinning to centroids").
template <typename Usable>
void thin_to_centroids(const std::vector<Eigen::Vector3f>& xyz,
                       const std::vector<Eigen::Vector3f>* normals, float v, const Usable& usable,
                       std::vector<Eigen::Vector3f>& out,
                       std::vector<Eigen::Vector3f>& out_normals) {
  detail::VoxelIds ids(xyz.size());
  // Sums in float: a voxel holds tens of points, each within metres of the sensor, so the
  // rounding is micrometres.
  std::vector<Eigen::Vector3f> sum, nsum;
  std::vector<std::uint32_t> count;
  sum.reserve(xyz.size() / 4);
  count.reserve(xyz.size() / 4);
  if (normals != nullptr) nsum.reserve(xyz.size() / 4);
  for (std::size_t i = 0; i < xyz.size(); ++i) {
    if (!usable(i)) continue;
    const std::uint32_t id = ids.id(detail::pack_key(detail::voxel_key(xyz[i], v)));
    if (id == sum.size()) {
      sum.push_back(xyz[i]);
      count.push_back(1);
      if (normals != nullptr) nsum.push_back((*normals)[i]);
      continue;
    }
    sum[id] += xyz[i];
    ++count[id];
    if (normals != nullptr) nsum[id] += (*normals)[i];
  }
  out.clear();
  out.reserve(sum.size());
  out_normals.clear();
  for (std::size_t k = 0; k < sum.size(); ++k) {
    const float n = static_cast<float>(count[k]);
    if (normals != nullptr) {
      const float len = nsum[k].norm();
      if (len <= 0.5f * n) continue;
      out_normals.push_back(nsum[k] / len);
    }
    out.push_back(sum[k] / n);
  }
}

}  // namespace

IcpTarget::IcpTarget(const Cloud& cloud, const std::vector<Eigen::Vector3f>& normals, double cell_m,
                     double spacing_m)
    : impl_(new Impl) {
  impl_->cell = static_cast<float>(cell_m);
  const double spacing = spacing_m < 0.0 ? cell_m / 4.0 : spacing_m;
  const bool with_normals = !normals.empty();
  const auto usable = [&](std::size_t i) {
    return cloud.xyz[i].allFinite() &&
           (!with_normals || (i < normals.size() && normals[i].squaredNorm() >= 0.5));
  };
  std::vector<Eigen::Vector3f> xyz, nrm;
  if (spacing > 0.0) {
    // The centroid of each spacing voxel's points, with their mean normal (normals within
    // a voxel point the same way: the grid's are oriented to the viewpoint).
    thin_to_centroids(cloud.xyz, with_normals ? &normals : nullptr, static_cast<float>(spacing),
                      usable, xyz, nrm);
  } else {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      if (!usable(i)) continue;
      xyz.push_back(cloud.xyz[i]);
      if (with_normals) nrm.push_back(normals[i]);
    }
  }
  // Bucket the kept points by cell without sorting: count them per cell in the slot table
  // (which doubles at half load), turn the counts into runs, then place every point in its
  // cell's run. Consecutive points mostly share a cell: the last one is remembered.
  Impl& m = *impl_;
  m.slots.assign(64, Impl::Slot{Impl::kEmpty, 0, 0});
  m.mask = 63;
  std::size_t cells = 0;
  std::vector<std::uint64_t> cell_of(xyz.size());
  auto probe = [&m](std::uint64_t key) {
    std::size_t s = m.slot(key);
    while (m.slots[s].key != Impl::kEmpty && m.slots[s].key != key) s = (s + 1) & m.mask;
    return s;
  };
  std::uint64_t last = Impl::kEmpty;
  std::size_t last_slot = 0;
  for (std::size_t k = 0; k < xyz.size(); ++k) {
    const std::uint64_t key = Impl::pack(detail::voxel_key(xyz[k], m.cell));
    cell_of[k] = key;
    if (key != last) {
      std::size_t s = probe(key);
      if (m.slots[s].key == Impl::kEmpty) {
        if (2 * (cells + 1) > m.slots.size()) {
          std::vector<Impl::Slot> old(2 * m.slots.size(), Impl::Slot{Impl::kEmpty, 0, 0});
          old.swap(m.slots);
          m.mask = m.slots.size() - 1;
          for (const Impl::Slot& o : old)
            if (o.key != Impl::kEmpty) m.slots[probe(o.key)] = o;
          s = probe(key);
        }
        m.slots[s].key = key;
        ++cells;
      }
      last = key;
      last_slot = s;
    }
    ++m.slots[last_slot].count;
  }
  // first = the end of the run for now; placing a point moves it back by one.
  std::uint32_t end = 0;
  for (Impl::Slot& sl : m.slots) {
    end += sl.count;
    sl.first = end;
  }
  m.pts.resize(xyz.size());
  m.nrm.resize(xyz.size());
  last = Impl::kEmpty;
  for (std::size_t k = 0; k < xyz.size(); ++k) {
    if (cell_of[k] != last) {
      last = cell_of[k];
      last_slot = probe(last);
    }
    const std::uint32_t at = --m.slots[last_slot].first;
    m.pts[at] = xyz[k];
    m.nrm[at] = with_normals ? nrm[k] : Eigen::Vector3f::Zero();
  }
}

IcpTarget::~IcpTarget() { delete impl_; }
IcpTarget::IcpTarget(IcpTarget&& o) noexcept : impl_(o.impl_) { o.impl_ = nullptr; }
IcpTarget& IcpTarget::operator=(IcpTarget&& o) noexcept {
  if (this != &o) {
    delete impl_;
    impl_ = o.impl_;
    o.impl_ = nullptr;
  }
  return *this;
}

const Eigen::Vector3f& IcpTarget::point(int i) const { return impl_->pts[i]; }
const Eigen::Vector3f& IcpTarget::normal(int i) const { return impl_->nrm[i]; }
double IcpTarget::cell_m() const { return impl_->cell; }
std::size_t IcpTarget::size() const { return impl_->pts.size(); }

int IcpTarget::nearest(const Eigen::Vector3f& q, float max_m, float* dist2) const {
  const Impl& m = *impl_;
  const float c = m.cell;
  max_m = std::min(max_m, c);
  const Eigen::Vector3f s = q / c;
  const detail::VoxelKey k{static_cast<std::int32_t>(std::floor(s.x())),
                           static_cast<std::int32_t>(std::floor(s.y())),
                           static_cast<std::int32_t>(std::floor(s.z()))};
  // q's own cell first, then only those neighbour cells that the ball of radius max_m reaches
  // and that are nearer to q than the best point so far (the box distance bounds every point
  // in the cell from below): the same nearest point, most queries one cell.
  const float r = max_m / c;
  const float fr[3] = {s.x() - k.x, s.y() - k.y, s.z() - k.z};
  // Squared distance from q to the slab of neighbour offset -1, 0, +1 along each axis.
  float gap[3][3];
  int lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    lo[a] = fr[a] < r ? -1 : 0;
    hi[a] = fr[a] > 1.0f - r ? 1 : 0;
    gap[a][0] = (fr[a] * c) * (fr[a] * c);
    gap[a][1] = 0.0f;
    gap[a][2] = ((1.0f - fr[a]) * c) * ((1.0f - fr[a]) * c);
  }
  float best = max_m * max_m;
  int bi = -1;
  auto scan = [&](std::uint64_t key) {
    const auto [b, n] = m.find(key);
    const std::uint32_t e = b + n;
    for (std::uint32_t i = b; i < e; ++i) {
      const float d2 = (m.pts[i] - q).squaredNorm();
      if (d2 < best) {
        best = d2;
        bi = static_cast<int>(i);
      }
    }
  };
  scan(Impl::pack(k));
  for (int dx = lo[0]; dx <= hi[0]; ++dx)
    for (int dy = lo[1]; dy <= hi[1]; ++dy)
      for (int dz = lo[2]; dz <= hi[2]; ++dz) {
        if (dx == 0 && dy == 0 && dz == 0) continue;
        if (gap[0][dx + 1] + gap[1][dy + 1] + gap[2][dz + 1] >= best) continue;
        scan(Impl::pack({k.x + dx, k.y + dy, k.z + dz}));
      }
  if (dist2 != nullptr) *dist2 = best;
  return bi;
}

namespace {

// One point per voxel (the centroid of its points), then an even stride down to max_points.
std::vector<Eigen::Vector3f> downsample(const Cloud& c, double voxel_m, std::size_t max_points) {
  std::vector<Eigen::Vector3f> out;
  const auto finite = [&c](std::size_t i) { return c.xyz[i].allFinite(); };
  if (voxel_m > 0.0) {
    std::vector<Eigen::Vector3f> unused;
    thin_to_centroids(c.xyz, nullptr, static_cast<float>(voxel_m), finite, out, unused);
  } else {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (finite(i)) out.push_back(c.xyz[i]);
  }
  if (max_points > 0 && out.size() > max_points) {
    std::vector<Eigen::Vector3f> thin;
    thin.reserve(max_points);
    const double step = static_cast<double>(out.size()) / static_cast<double>(max_points);
    for (std::size_t k = 0; k < max_points; ++k) thin.push_back(out[static_cast<std::size_t>(k * step)]);
    out.swap(thin);
  }
  return out;
}

Eigen::Matrix3d exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(a, w / a).toRotationMatrix();
}

struct Accum {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
  double sq = 0.0;       // point-to-plane squared residuals
  double sq_point = 0.0; // point-to-point squared distances
  std::size_t n = 0;
};

}  // namespace

std::vector<Eigen::Vector3f> icp_source_points(const Cloud& source, const IcpOptions& opt) {
  return downsample(source, opt.source_voxel_m, opt.max_source_points);
}

RegistrationResult refine_icp(const Cloud& source, const IcpTarget& target,
                              const Eigen::Isometry3d& T_init, const IcpOptions& opt) {
  return refine_icp(source, target, T_init, opt, nullptr);
}

RegistrationResult refine_icp(const Cloud& source, const IcpTarget& target, const Eigen::Isometry3d& T_init,
                              const IcpOptions& opt, const IcpPlaneTerms* planes) {
  const auto t0 = std::chrono::steady_clock::now();
  RegistrationResult res = refine_icp(icp_source_points(source, opt), target, T_init, opt, planes);
  res.seconds_icp = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

RegistrationResult refine_icp(const std::vector<Eigen::Vector3f>& src, const IcpTarget& target,
                              const Eigen::Isometry3d& T_init, const IcpOptions& opt,
                              const IcpPlaneTerms* planes) {
  const auto t0 = std::chrono::steady_clock::now();
  RegistrationResult res;
  res.method = "icp";
  res.T_target_source = T_init;
  res.icp_source_points = src.size();
  if (src.empty() || target.size() == 0) {
    res.message = "empty source or target";
    return res;
  }
  const int threads = detail::thread_count(opt.threads);
  Eigen::Isometry3d T = T_init;
  double gate = target.cell_m();
  const double floor_gate = std::min(opt.min_correspondence_m, gate);
  std::vector<Accum> acc(static_cast<std::size_t>(threads));
  for (int it = 0; it < opt.max_iterations; ++it) {
    res.iterations = it + 1;
    for (auto& a : acc) a = Accum{};
    const Eigen::Matrix3f R = T.linear().cast<float>();
    const Eigen::Vector3f t = T.translation().cast<float>();
    const float g = static_cast<float>(gate);
    // Robust kernel (Geman-McClure-like weight), scale a third of the gate.
    const double kappa = (gate / 3.0) * (gate / 3.0);
    detail::parallel_chunks(src.size(), 1024, threads, [&](std::size_t b, std::size_t e, int ti) {
      Accum& a = acc[static_cast<std::size_t>(ti)];
      for (std::size_t i = b; i < e; ++i) {
        const Eigen::Vector3f p = R * src[i] + t;
        float d2 = 0.0f;
        const int j = target.nearest(p, g, &d2);
        if (j < 0) continue;
        const Eigen::Vector3d n = target.normal(j).cast<double>();
        const Eigen::Vector3d pd = p.cast<double>();
        const double r = n.dot(pd - target.point(j).cast<double>());
        Eigen::Matrix<double, 6, 1> J;
        J.head<3>() = pd.cross(n);
        J.tail<3>() = n;
        const double w = (kappa / (kappa + r * r)) * (kappa / (kappa + r * r));
        a.H.noalias() += w * J * J.transpose();
        a.g.noalias() += w * r * J;
        a.sq += r * r;
        a.sq_point += d2;
        ++a.n;
      }
    });
    Accum sum;
    for (const auto& a : acc) {
      sum.H += a.H;
      sum.g += a.g;
      sum.sq += a.sq;
      sum.sq_point += a.sq_point;
      sum.n += a.n;
    }
    res.icp_inliers = sum.n;
    if (sum.n < 12) {
      res.message = "too few correspondences";
      res.converged = false;
      res.T_target_source = T;
      res.seconds_icp = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      return res;
    }
    res.icp_rmse_m = std::sqrt(sum.sq / static_cast<double>(sum.n));
    if (planes != nullptr && planes->source != nullptr && planes->target != nullptr) {
      // Each matched patch's points on the target plane, summed in closed form: with q = p - c
      // (c the moved centroid, C the moved covariance, N points), sum J J^T and sum r J of
      // J = [p x n; n], r = n . p - d, are N [(c x n)(c x n)^T + [n]x C [n]x^T, (c x n) n^T;
      // n (c x n)^T, n n^T] and N [r_c (c x n) + (C n) x n; r_c n]. Weighted sigma_icp^2 /
      // sigma_k^2 against the points' unit weights.
      const Eigen::Matrix3d Rd = T.linear();
      const Eigen::Vector3d td = T.translation();
      const double sigma_icp2 = std::pow(std::max(0.01, res.icp_rmse_m), 2.0);
      const double floor2 = planes->sigma_floor_m * planes->sigma_floor_m;
      for (const PlaneMatch& m : planes->matches) {
        const PlanePatch& ps = (*planes->source)[static_cast<std::size_t>(m.source)];
        const PlanePatch& pt = (*planes->target)[static_cast<std::size_t>(m.target)];
        const Eigen::Vector3d& n = pt.normal;
        const Eigen::Vector3d c = Rd * ps.centroid + td;
        const Eigen::Matrix3d C = Rd * ps.covariance * Rd.transpose();
        const double w = static_cast<double>(ps.point_count) * sigma_icp2 /
                         (std::max(ps.rms_m * ps.rms_m, floor2) + std::max(pt.rms_m * pt.rms_m, floor2));
        const double rc = n.dot(c) - pt.offset;
        const Eigen::Vector3d a = c.cross(n);
        Eigen::Matrix3d K;
        K << 0, -n.z(), n.y(), n.z(), 0, -n.x(), -n.y(), n.x(), 0;
        sum.H.block<3, 3>(0, 0) += w * (a * a.transpose() + K * C * K.transpose());
        sum.H.block<3, 3>(0, 3) += w * a * n.transpose();
        sum.H.block<3, 3>(3, 0) += w * n * a.transpose();
        sum.H.block<3, 3>(3, 3) += w * n * n.transpose();
        sum.g.head<3>() += w * (rc * a + (C * n).cross(n));
        sum.g.tail<3>() += w * rc * n;
      }
    }
    // Levenberg damping keeps directions the geometry leaves free (a corridor) in place.
    Eigen::Matrix<double, 6, 6> H = sum.H;
    H.diagonal().array() += 1e-6 * std::max(1.0, H.diagonal().maxCoeff());
    Eigen::Matrix<double, 6, 1> dx = -H.ldlt().solve(sum.g);
    if (opt.freeze_ratio > 0.0) {
      // The update within the directions the geometry constrains: the translation block's
      // weak eigen-directions removed from the parameters, the rest solved (rotation first
      // in dx, translation last).
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> et(H.block<3, 3>(3, 3));
      const Eigen::Vector3d lam = et.eigenvalues();
      std::vector<Eigen::Matrix<double, 6, 1>> keep;
      for (int a = 0; a < 3; ++a) {
        Eigen::Matrix<double, 6, 1> u = Eigen::Matrix<double, 6, 1>::Zero();
        u(a) = 1.0;
        keep.push_back(u);
      }
      for (int a = 0; a < 3; ++a)
        if (lam[a] >= opt.freeze_ratio * lam[2]) {
          Eigen::Matrix<double, 6, 1> u = Eigen::Matrix<double, 6, 1>::Zero();
          u.tail<3>() = et.eigenvectors().col(a);
          keep.push_back(u);
        }
      if (keep.size() < 6) {
        Eigen::MatrixXd P(6, static_cast<Eigen::Index>(keep.size()));
        for (std::size_t c = 0; c < keep.size(); ++c) P.col(static_cast<Eigen::Index>(c)) = keep[c];
        const Eigen::MatrixXd Hr = P.transpose() * H * P;
        const Eigen::VectorXd y = -Hr.ldlt().solve(P.transpose() * sum.g);
        dx = P * y;
      }
    }
    Eigen::Isometry3d D = Eigen::Isometry3d::Identity();
    D.linear() = exp_so3(dx.head<3>());
    D.translation() = dx.tail<3>();
    T = D * T;
    // Gate: shrink towards a few times the point distances, never below the floor.
    const double rms_point = std::sqrt(sum.sq_point / static_cast<double>(sum.n));
    const double next_gate = std::clamp(3.0 * rms_point, floor_gate, gate);
    const bool small = dx.head<3>().norm() < opt.converge_rotation_rad &&
                       dx.tail<3>().norm() < opt.converge_translation_m;
    if (small && next_gate >= gate * 0.95) {
      res.converged = true;
      break;
    }
    gate = next_gate;
  }
  if (!res.converged) {
    res.converged = res.icp_inliers >= 12;  // stopped at the iteration limit but aligned
    res.message = "iteration limit";
  } else {
    res.message = "ok";
  }
  res.T_target_source = T;
  res.seconds_icp = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

void measure_alignment(const Cloud& source, const IcpTarget& target, const Eigen::Isometry3d& T,
                       double inlier_distance_m, RegistrationResult& out) {
  const Eigen::Matrix3f R = T.linear().cast<float>();
  const Eigen::Vector3f t = T.translation().cast<float>();
  const float g = static_cast<float>(inlier_distance_m);
  const int threads = detail::thread_count(0);
  std::vector<double> sq(static_cast<std::size_t>(threads), 0.0);
  std::vector<std::size_t> cnt(static_cast<std::size_t>(threads), 0), all(static_cast<std::size_t>(threads), 0);
  detail::parallel_chunks(source.size(), 4096, threads, [&](std::size_t b, std::size_t e, int ti) {
    for (std::size_t i = b; i < e; ++i) {
      if (!source.xyz[i].allFinite()) continue;
      ++all[ti];
      float d2 = 0.0f;
      if (target.nearest(R * source.xyz[i] + t, g, &d2) < 0) continue;
      sq[ti] += d2;
      ++cnt[ti];
    }
  });
  double s = 0.0;
  std::size_t n = 0, a = 0;
  for (int k = 0; k < threads; ++k) {
    s += sq[k];
    n += cnt[k];
    a += all[k];
  }
  out.inlier_distance_m = inlier_distance_m;
  out.inlier_rmse_m = n > 0 ? std::sqrt(s / static_cast<double>(n)) : 0.0;
  out.overlap = a > 0 ? static_cast<double>(n) / static_cast<double>(a) : 0.0;
}

}  // namespace lasercam::ws

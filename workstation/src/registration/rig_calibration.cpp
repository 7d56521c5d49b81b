// Rig self-calibration (ws/rig_calibration.hpp): planes found in the sweeps, associated
// across sweeps, and one least-squares problem over the rig, the poses and the planes,
// solved by Ceres. The second translation unit that includes Ceres (the pose graph is the
// first).
#include "lasercam/ws/rig_calibration.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <sstream>

#include <ceres/ceres.h>
#include <ceres/manifold.h>
#include <ceres/rotation.h>
#include <ceres/sphere_manifold.h>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "lasercam/ws/planes.hpp"
#include "rig_cost.hpp"

namespace lasercam::ws {
namespace {

// Two unit vectors across the tilt axis: the observable directions of the mount's rotation
// and translation.
void across_axis(const Eigen::Vector3d& axis, Eigen::Vector3d& u, Eigen::Vector3d& v) {
  const Eigen::Vector3d k = axis.normalized();
  const Eigen::Vector3d seed = std::abs(k.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  u = (seed - k * k.dot(seed)).normalized();
  v = k.cross(u);
}

// The rig's unknowns, in the blocks Ceres sees.
struct RigState {
  double rot[2] = {0, 0};    // w = rot[0] u + rot[1] v (radians)
  double trans[2] = {0, 0};  // tau = trans[0] u + trans[1] v (metres)
  double offset[1] = {0};    // o (radians)
  double backlash[1] = {0};  // b (radians)
};

Rig apply(const Rig& nominal, const RigState& s, const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  Rig r = nominal;
  const Eigen::Vector3d w = s.rot[0] * u + s.rot[1] * v;
  const Eigen::Vector3d tau = s.trans[0] * u + s.trans[1] * v;
  Isometry E = Isometry::Identity();
  if (w.norm() > 0) E.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  E.translation() = tau;
  r.T_arm_laser = E * nominal.T_arm_laser;
  r.encoder_offset_rad = s.offset[0];
  r.backlash_rad = std::max(0.0, s.backlash[0]);
  return r;
}

struct PointSample {
  rig_cost::Point point;  // what the residual sees of it (q with the nominal mount)
  std::size_t sweep = 0;
  std::size_t plane = 0;
};

// The residual as a template, for Ceres's automatic differentiation: the reference the
// closed form below is tested against (rig_cost.hpp, tests/registration).
class PointPlaneCost {
 public:
  PointPlaneCost(const rig_cost::Point& p, const Eigen::Vector3d& axis, const Eigen::Vector3d& u,
                 const Eigen::Vector3d& v)
      : p_(p), k_(axis.normalized()), u_(u), v_(v) {}

  template <typename T>
  bool operator()(const T* rot, const T* trans, const T* offset, const T* backlash, const T* pose,
                  const T* n, const T* d, T* out) const {
    T w[3], q[3], pa[3];
    for (int i = 0; i < 3; ++i) {
      w[i] = rot[0] * T(u_[i]) + rot[1] * T(v_[i]);
      q[i] = T(p_.q[i]);
    }
    ceres::AngleAxisRotatePoint(w, q, pa);
    for (int i = 0; i < 3; ++i) pa[i] += trans[0] * T(u_[i]) + trans[1] * T(v_[i]);
    const T phi = T(p_.reported) - offset[0] - T(0.5 * p_.direction) * backlash[0];
    const T c = cos(phi), s = sin(phi);
    const T kp = T(k_[0]) * pa[0] + T(k_[1]) * pa[1] + T(k_[2]) * pa[2];
    const T kx[3] = {T(k_[1]) * pa[2] - T(k_[2]) * pa[1], T(k_[2]) * pa[0] - T(k_[0]) * pa[2],
                     T(k_[0]) * pa[1] - T(k_[1]) * pa[0]};
    T pb[3];
    for (int i = 0; i < 3; ++i) pb[i] = pa[i] * c + kx[i] * s + T(k_[i]) * kp * (T(1) - c);
    T pw[3];
    ceres::AngleAxisRotatePoint(pose, pb, pw);
    for (int i = 0; i < 3; ++i) pw[i] += pose[3 + i];
    out[0] = n[0] * pw[0] + n[1] * pw[1] + n[2] * pw[2] - d[0];
    return true;
  }

 private:
  rig_cost::Point p_;
  Eigen::Vector3d k_, u_, v_;
};

// J_r(w)^T x, J_r the right Jacobian of SO(3): R(w + dw) = R(w) Exp(J_r(w) dw) to first
// order, so d(R(w) x)/dw = -R(w) [x]_x J_r(w). With t = |w| and W = [w]_x,
// J_r = I - (1 - cos t)/t^2 W + (t - sin t)/t^3 W^2. Both coefficients lose their digits to
// cancellation as t -> 0 and are 0/0 at t = 0 (where the mount's rotation starts), so below
// t = 0.01 they come from their series (the first term left off is under 3e-17).
Eigen::Vector3d right_jacobian_transpose_times(const Eigen::Vector3d& w, const Eigen::Vector3d& x) {
  const double t2 = w.squaredNorm();
  double a = 0.0, b = 0.0;
  if (t2 < 1e-4) {
    a = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
    b = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
  } else {
    const double t = std::sqrt(t2);
    a = (1.0 - std::cos(t)) / t2;
    b = (t - std::sin(t)) / (t2 * t);
  }
  const Eigen::Vector3d wx = w.cross(x);
  return x + a * wx + b * w.cross(wx);
}

// The same residual with its Jacobian in closed form (autodiff's jets carry 16 derivatives
// through every operation; calibrate-rig takes half the time with this: docs/rig-calibration.md).
// The residual is computed as the template computes it; the chain back from the plane:
//   h = R_pose^T n        dr/dpose_rot = (J_r(pose_rot)^T (p_b x h))^T,  dr/dpose_t = n^T
//   dr/dphi = h . (k x p_b)   (d p_b / d phi = k x p_b)
//   e = R_k(phi)^T h      dr/dtrans = (e.u, e.v)
//   m = R(w)^T e          dr/dw = (J_r(w)^T (q x m))^T, dr/drot = (dr/dw . u, dr/dw . v)
//   dr/dn = p_w^T, dr/dd = -1.
class PointPlaneClosedForm final : public ceres::SizedCostFunction<1, 2, 2, 1, 1, 6, 3, 1> {
 public:
  PointPlaneClosedForm(const rig_cost::Point& p, const Eigen::Vector3d& axis,
                       const Eigen::Vector3d& u, const Eigen::Vector3d& v)
      : p_(p), k_(axis.normalized()), u_(u), v_(v) {}

  bool Evaluate(double const* const* x, double* residual, double** jacobians) const override {
    const double *rot = x[0], *trans = x[1], *offset = x[2], *backlash = x[3], *pose = x[4],
                 *n = x[5], *d = x[6];
    double w[3], pa[3];
    for (int i = 0; i < 3; ++i) w[i] = rot[0] * u_[i] + rot[1] * v_[i];
    ceres::AngleAxisRotatePoint(w, p_.q.data(), pa);
    for (int i = 0; i < 3; ++i) pa[i] += trans[0] * u_[i] + trans[1] * v_[i];
    const double phi = p_.reported - offset[0] - 0.5 * p_.direction * backlash[0];
    const double c = std::cos(phi), s = std::sin(phi);
    const double kp = k_[0] * pa[0] + k_[1] * pa[1] + k_[2] * pa[2];
    const double kx[3] = {k_[1] * pa[2] - k_[2] * pa[1], k_[2] * pa[0] - k_[0] * pa[2],
                          k_[0] * pa[1] - k_[1] * pa[0]};
    double pb[3], pw[3];
    for (int i = 0; i < 3; ++i) pb[i] = pa[i] * c + kx[i] * s + k_[i] * kp * (1.0 - c);
    ceres::AngleAxisRotatePoint(pose, pb, pw);
    for (int i = 0; i < 3; ++i) pw[i] += pose[3 + i];
    residual[0] = n[0] * pw[0] + n[1] * pw[1] + n[2] * pw[2] - d[0];
    if (jacobians == nullptr) return true;

    const Eigen::Vector3d nv(n[0], n[1], n[2]), pbv(pb[0], pb[1], pb[2]);
    const Eigen::Vector3d pose_rot(pose[0], pose[1], pose[2]), wv(w[0], w[1], w[2]);
    Eigen::Vector3d h;
    const Eigen::Vector3d minus_pose_rot = -pose_rot;
    ceres::AngleAxisRotatePoint(minus_pose_rot.data(), nv.data(), h.data());  // R(-a) = R(a)^T
    const double dphi = h.dot(k_.cross(pbv));
    const Eigen::Vector3d e = c * h - s * k_.cross(h) + (1.0 - c) * k_.dot(h) * k_;
    if (double* J = jacobians[0]) {
      Eigen::Vector3d m;
      const Eigen::Vector3d minus_w = -wv;
      ceres::AngleAxisRotatePoint(minus_w.data(), e.data(), m.data());
      const Eigen::Vector3d g = right_jacobian_transpose_times(wv, p_.q.cross(m));
      J[0] = g.dot(u_);
      J[1] = g.dot(v_);
    }
    if (double* J = jacobians[1]) {
      J[0] = e.dot(u_);
      J[1] = e.dot(v_);
    }
    if (double* J = jacobians[2]) J[0] = -dphi;
    if (double* J = jacobians[3]) J[0] = -0.5 * p_.direction * dphi;
    if (double* J = jacobians[4]) {
      const Eigen::Vector3d g = right_jacobian_transpose_times(pose_rot, pbv.cross(h));
      for (int i = 0; i < 3; ++i) {
        J[i] = g[i];
        J[3 + i] = n[i];
      }
    }
    if (double* J = jacobians[5]) {
      for (int i = 0; i < 3; ++i) J[i] = pw[i];
    }
    if (double* J = jacobians[6]) J[0] = -1.0;
    return true;
  }

 private:
  rig_cost::Point p_;
  Eigen::Vector3d k_, u_, v_;
};

Eigen::Matrix<double, 6, 1> pose_params(const Isometry& T) {
  Eigen::Matrix<double, 6, 1> x;
  const Eigen::AngleAxisd aa(T.linear());
  x.head<3>() = aa.angle() * aa.axis();
  x.tail<3>() = T.translation();
  return x;
}

Isometry pose_of(const double* x) {
  Isometry T = Isometry::Identity();
  const Eigen::Vector3d w(x[0], x[1], x[2]);
  if (w.norm() > 0) T.linear() = Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(x[3], x[4], x[5]);
  return T;
}

// A plane of the scene, seen in one or more sweeps.
struct ScenePlane {
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();
  double d = 0.0;
  double weight = 0.0;  // points
  std::vector<Eigen::Vector3d> centroids;
  std::vector<double> radii;
  std::vector<std::size_t> sweeps;
  int group = 0;
};

struct Association {
  std::vector<ScenePlane> planes;
  std::vector<PointSample> samples;
};

// Planes of every sweep under `rig` and poses, joined across sweeps, and the sampled points.
Association associate(const std::vector<RigSweepBeams>& sweeps, const std::vector<Isometry>& T_wb,
                      const Rig& rig, const RigCalibrationOptions& opt, double gate_m,
                      double gate_deg) {
  Association a;
  std::mt19937 rng(opt.seed);
  const double cos_gate = std::cos(gate_deg * M_PI / 180.0);
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    const Cloud base = rebuild_in_base(sweeps[k], rig);
    PlaneOptions po;
    po.max_plane_distance_m = 0.05;
    const PlaneExtraction ex = extract_planes(base, po);
    std::vector<std::vector<std::size_t>> members(ex.patches.size());
    for (std::size_t i = 0; i < ex.label.size(); ++i) {
      if (ex.label[i] >= 0) members[static_cast<std::size_t>(ex.label[i])].push_back(i);
    }
    const Eigen::Matrix3d R = T_wb[k].linear();
    const Eigen::Vector3d t = T_wb[k].translation();
    for (std::size_t p = 0; p < ex.patches.size(); ++p) {
      const PlanePatch& patch = ex.patches[p];
      if (patch.area_m2() < opt.min_patch_area_m2 || members[p].size() < 30) continue;
      const Eigen::Vector3d n = R * patch.normal;
      const Eigen::Vector3d c = R * patch.centroid + t;
      const double radius = std::hypot(patch.half_major, patch.half_minor);
      std::size_t best = a.planes.size();
      double best_off = gate_m;
      for (std::size_t g = 0; g < a.planes.size(); ++g) {
        ScenePlane& sp = a.planes[g];
        if (sp.group != sweeps[k].group || sp.n.dot(n) < cos_gate) continue;
        const double off = std::abs(sp.n.dot(c) - sp.d);
        if (off >= best_off) continue;
        bool near = false;
        for (std::size_t m = 0; m < sp.centroids.size() && !near; ++m) {
          const Eigen::Vector3d dc = c - sp.centroids[m];
          const double in_plane = (dc - sp.n * sp.n.dot(dc)).norm();
          near = in_plane < radius + sp.radii[m] + 0.5;
        }
        if (!near) continue;
        best = g;
        best_off = off;
      }
      if (best == a.planes.size()) {
        a.planes.push_back({});
        a.planes.back().n = n;
        a.planes.back().d = n.dot(c);
        a.planes.back().group = sweeps[k].group;
      }
      ScenePlane& sp = a.planes[best];
      const double w = static_cast<double>(members[p].size());
      const Eigen::Vector3d nn = (sp.n * sp.weight + n * w).normalized();
      sp.d = (sp.d * sp.weight + nn.dot(c) * w) / (sp.weight + w);
      sp.n = nn;
      sp.weight += w;
      sp.centroids.push_back(c);
      sp.radii.push_back(radius);
      sp.sweeps.push_back(k);
      // Sample the patch's points.
      std::vector<std::size_t> idx = members[p];
      std::shuffle(idx.begin(), idx.end(), rng);
      if (idx.size() > opt.points_per_patch) idx.resize(opt.points_per_patch);
      const RigSweepBeams& b = sweeps[k];
      for (std::size_t i : idx) {
        PointSample s;
        const double r = b.range_m[i], ang = b.angle_rad[i];
        s.point.q = rig.T_arm_laser * Eigen::Vector3d(r * std::cos(ang), r * std::sin(ang), 0.0);
        s.point.reported = b.reported_rad[i];
        s.point.direction = b.direction[i];
        s.sweep = k;
        s.plane = best;
        a.samples.push_back(s);
      }
    }
  }
  return a;
}

// The rig's covariance, robust to errors that are correlated within a patch.
//
// The textbook covariance, sigma^2 (J^T J)^-1, takes every point's residual as independent.
// Those of one plane seen in one sweep are not: a footprint effect at its edges, a surface
// that is not quite flat or a range bias by incidence moves a whole patch together, and
// with 10^5 points the textbook sigma comes out a hundred times smaller than the error such
// a patch can cause (a corridor gave 0.9 mm for a translation that was 80 mm off). So the
// covariance is the cluster-robust ("sandwich") one, H^-1 (sum_c g_c g_c^T) H^-1 * G/(G-1),
// with H = J^T J of the robust cost, g_c = J_c^T r_c the gradient of cluster c (one sweep's
// points on one plane) and G clusters. Nuisance blocks (poses, planes) are in H and
// eliminated by taking the rig's block of the result. Empty when H is singular.
Eigen::MatrixXd cluster_robust_covariance(const ceres::CRSMatrix& J, const std::vector<double>& res,
                                          const std::vector<PointSample>& samples,
                                          const std::vector<int>& rig_cols, const std::vector<int>& other_cols,
                                          const Eigen::MatrixXd& H) {
  std::vector<int> cols = rig_cols;
  cols.insert(cols.end(), other_cols.begin(), other_cols.end());
  const int n = static_cast<int>(cols.size()), nr = static_cast<int>(rig_cols.size());
  std::vector<int> index(static_cast<std::size_t>(H.cols()), -1);
  for (int i = 0; i < n; ++i) index[static_cast<std::size_t>(cols[static_cast<std::size_t>(i)])] = i;
  Eigen::MatrixXd Hr(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) Hr(i, j) = H(cols[static_cast<std::size_t>(i)], cols[static_cast<std::size_t>(j)]);
  }
  // One score per (sweep, plane) patch; residual row r is sample r (blocks in sample order).
  std::map<std::pair<std::size_t, std::size_t>, Eigen::VectorXd> score;
  const int rows = std::min<int>(J.num_rows, static_cast<int>(samples.size()));
  for (int r = 0; r < rows; ++r) {
    const PointSample& smp = samples[static_cast<std::size_t>(r)];
    auto [it, fresh] = score.try_emplace({smp.sweep, smp.plane});
    if (fresh) it->second = Eigen::VectorXd::Zero(n);
    for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
      const int i = index[static_cast<std::size_t>(J.cols[a])];
      if (i >= 0) it->second(i) += J.values[a] * res[static_cast<std::size_t>(r)];
    }
  }
  const double G = static_cast<double>(score.size());
  if (G < 2) return {};
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (const auto& [key, g] : score) M.noalias() += g * g.transpose();
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Hr + 1e-12 * Hr.diagonal().cwiseAbs().maxCoeff() * Eigen::MatrixXd::Identity(n, n));
  if (ldlt.info() != Eigen::Success) return {};
  const Eigen::MatrixXd HiM = ldlt.solve(M);
  const Eigen::MatrixXd cov = ldlt.solve(HiM.transpose()).transpose() * (G / (G - 1.0));
  return 0.5 * (cov.topLeftCorner(nr, nr) + cov.topLeftCorner(nr, nr).transpose());
}

// J^T J, dense.
Eigen::MatrixXd normal_matrix(const ceres::CRSMatrix& J) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(J.num_cols, J.num_cols);
  for (int r = 0; r < J.num_rows; ++r) {
    for (int a = J.rows[r]; a < J.rows[r + 1]; ++a) {
      for (int b = J.rows[r]; b < J.rows[r + 1]; ++b)
        H(J.cols[a], J.cols[b]) += J.values[a] * J.values[b];
    }
  }
  return H;
}

// The information of `cols` with every other column of H that carries any (the nuisance)
// eliminated: the Schur complement A - B C^-1 B^T.
Eigen::MatrixXd schur_on(const Eigen::MatrixXd& H, const std::vector<int>& cols,
                         const std::vector<int>& others) {
  const int nr = static_cast<int>(cols.size()), nn = static_cast<int>(others.size());
  Eigen::MatrixXd A(nr, nr), B(nr, nn), C(nn, nn);
  for (int i = 0; i < nr; ++i) {
    for (int j = 0; j < nr; ++j)
      A(i, j) = H(cols[static_cast<std::size_t>(i)], cols[static_cast<std::size_t>(j)]);
    for (int j = 0; j < nn; ++j)
      B(i, j) = H(cols[static_cast<std::size_t>(i)], others[static_cast<std::size_t>(j)]);
  }
  for (int i = 0; i < nn; ++i) {
    for (int j = 0; j < nn; ++j)
      C(i, j) = H(others[static_cast<std::size_t>(i)], others[static_cast<std::size_t>(j)]);
  }
  if (nn == 0) return A;
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(C + 1e-12 * Eigen::MatrixXd::Identity(nn, nn));
  return A - B * ldlt.solve(B.transpose());
}

struct Solved {
  RigState state;
  std::vector<Eigen::Matrix<double, 6, 1>> poses;
  double rms_m = 0.0;       // inliers (|r| < 3 loss scales)
  // d(estimated component i) / d(held component j): how the estimate shifts when a held
  // component is off its nominal value (linearised); zero in the other rows and columns.
  Eigen::Matrix<double, 6, 6> shift = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();  // rig blocks, in
                                                                          // the order rot, trans, offset, backlash
  bool cov_ok = false;
};

struct Holds {
  bool rot[2] = {false, false};
  bool trans[2] = {false, false};
  bool offset = false;
  bool backlash = false;
  [[nodiscard]] bool all() const { return rot[0] && rot[1] && trans[0] && trans[1] && offset && backlash; }
};

// The samples' q must be made with `nominal`'s mount: the state is a correction to it.
Solved solve(const Association& as, const std::vector<int>& first_of_group,
             const std::vector<Isometry>& T_wb, const Rig& nominal,
             const RigState& start, const Holds& hold, const RigCalibrationOptions& opt,
             bool want_covariance) {
  Eigen::Vector3d u, v;
  across_axis(nominal.tilt_axis, u, v);
  Solved out;
  out.state = start;
  const std::size_t K = T_wb.size();
  out.poses.resize(K);
  for (std::size_t k = 0; k < K; ++k) {
    out.poses[k] = pose_params(T_wb[k]);
    if (opt.planar_motion) {
      // Level, at the first pose's height: only x, y and the yaw move.
      const double yaw = std::atan2(T_wb[k].linear()(1, 0), T_wb[k].linear()(0, 0));
      out.poses[k] << 0, 0, yaw, T_wb[k].translation().x(), T_wb[k].translation().y(), 0;
    }
  }
  std::vector<double> plane_n(3 * as.planes.size()), plane_d(as.planes.size());
  for (std::size_t g = 0; g < as.planes.size(); ++g) {
    for (int i = 0; i < 3; ++i) plane_n[3 * g + i] = as.planes[g].n[i];
    plane_d[g] = as.planes[g].d;
  }
  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  po.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::CauchyLoss loss(opt.loss_scale_m);
  ceres::SphereManifold<3> sphere;
  ceres::SubsetManifold planar(6, {0, 1, 5});
  for (const PointSample& s : as.samples) {
    auto* cost = new PointPlaneClosedForm(s.point, nominal.tilt_axis, u, v);
    problem.AddResidualBlock(cost, &loss, out.state.rot, out.state.trans, out.state.offset,
                             out.state.backlash, out.poses[s.sweep].data(), &plane_n[3 * s.plane],
                             &plane_d[s.plane]);
  }
  for (std::size_t g = 0; g < as.planes.size(); ++g) problem.SetManifold(&plane_n[3 * g], &sphere);
  for (std::size_t k = 0; k < K; ++k) {
    if (!problem.HasParameterBlock(out.poses[k].data())) continue;
    if (std::find(first_of_group.begin(), first_of_group.end(), static_cast<int>(k)) != first_of_group.end()) {
      problem.SetParameterBlockConstant(out.poses[k].data());
    } else if (opt.planar_motion) {
      problem.SetManifold(out.poses[k].data(), &planar);
    }
  }
  // Held components: a subset manifold on a two-vector, or a constant block.
  ceres::SubsetManifold hold0(2, {0}), hold1(2, {1});
  auto hold_pair = [&](double* block, const bool h[2]) {
    if (!problem.HasParameterBlock(block)) return;
    if (h[0] && h[1]) problem.SetParameterBlockConstant(block);
    else if (h[0]) problem.SetManifold(block, &hold0);
    else if (h[1]) problem.SetManifold(block, &hold1);
  };
  hold_pair(out.state.rot, hold.rot);
  hold_pair(out.state.trans, hold.trans);
  if (hold.offset && problem.HasParameterBlock(out.state.offset)) problem.SetParameterBlockConstant(out.state.offset);
  if (hold.backlash && problem.HasParameterBlock(out.state.backlash)) problem.SetParameterBlockConstant(out.state.backlash);

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = 60;
  so.num_threads = 2;
  so.function_tolerance = 1e-10;
  so.parameter_tolerance = 1e-10;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);

  // Inlier RMS with the solution.
  {
    double sum = 0;
    std::size_t n = 0;
    ceres::Problem::EvaluateOptions eo;
    eo.apply_loss_function = false;
    std::vector<double> res;
    problem.Evaluate(eo, nullptr, &res, nullptr, nullptr);
    for (double r : res) {
      if (std::abs(r) < 3 * opt.loss_scale_m) {
        sum += r * r;
        ++n;
      }
    }
    out.rms_m = n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
  }
  if (!want_covariance) return out;

  // The rig's marginal covariance: J^T J over every free block (tangent space), the nuisance
  // blocks eliminated (Schur complement), scaled by the residuals' variance.
  std::vector<double*> blocks = {out.state.rot, out.state.trans, out.state.offset, out.state.backlash};
  const int rig_blocks = 4;
  for (auto& p : out.poses) {
    if (problem.HasParameterBlock(p.data())) blocks.push_back(p.data());
  }
  for (std::size_t g = 0; g < as.planes.size(); ++g) {
    blocks.push_back(&plane_n[3 * g]);
    blocks.push_back(&plane_d[g]);
  }
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = blocks;
  eo.apply_loss_function = true;
  double cost = 0;
  std::vector<double> res;
  ceres::CRSMatrix J;
  problem.Evaluate(eo, &cost, &res, nullptr, &J);
  const int P = J.num_cols;
  const Eigen::MatrixXd H = normal_matrix(J);
  // Columns: each block's tangent size in order (a constant block's columns are zero). The
  // rig's components: a held one has no column.
  // Whether Evaluate gives constant blocks columns (zero) or none.
  int with_constant = 0, without_constant = 0;
  for (double* b : blocks) {
    const int sz = problem.ParameterBlockTangentSize(b);
    with_constant += sz;
    without_constant += problem.IsParameterBlockConstant(b) ? 0 : sz;
  }
  const bool constant_has_columns = P == with_constant && P != without_constant;
  auto width = [&](double* b) {
    return problem.IsParameterBlockConstant(b) && !constant_has_columns ? 0 : problem.ParameterBlockTangentSize(b);
  };
  int col = 0;
  std::vector<int> comp_col(6, -1);
  for (int bi = 0; bi < 2; ++bi) {
    double* b = blocks[static_cast<std::size_t>(bi)];
    const bool* h = bi == 0 ? hold.rot : hold.trans;
    const int size = width(b);
    if (!problem.IsParameterBlockConstant(b)) {
      if (size == 2) {
        comp_col[static_cast<std::size_t>(2 * bi)] = col;
        comp_col[static_cast<std::size_t>(2 * bi + 1)] = col + 1;
      } else if (size == 1) {
        comp_col[static_cast<std::size_t>(2 * bi + (h[0] ? 1 : 0))] = col;
      }
    }
    col += size;
  }
  for (int bi = 2; bi < rig_blocks; ++bi) {
    double* b = blocks[static_cast<std::size_t>(bi)];
    if (!problem.IsParameterBlockConstant(b)) comp_col[static_cast<std::size_t>(2 + bi)] = col;
    col += width(b);
  }
  std::vector<int> rig_cols, other_cols;
  std::vector<int> comp_index(6, -1);
  for (int i = 0; i < 6; ++i) {
    if (comp_col[static_cast<std::size_t>(i)] >= 0) {
      comp_index[static_cast<std::size_t>(i)] = static_cast<int>(rig_cols.size());
      rig_cols.push_back(comp_col[static_cast<std::size_t>(i)]);
    }
  }
  for (int c = col; c < P; ++c) {
    if (H(c, c) > 0) other_cols.push_back(c);
  }
  if (rig_cols.empty()) return out;
  const Eigen::MatrixXd S = schur_on(H, rig_cols, other_cols);
  {
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(0.5 * (S + S.transpose()));
    const Eigen::VectorXd ev = es.eigenvalues();
    if (ev.minCoeff() <= 1e-9 * std::max(1.0, ev.maxCoeff())) return out;
  }
  const Eigen::MatrixXd cov_t = cluster_robust_covariance(J, res, as.samples, rig_cols, other_cols, H);
  if (cov_t.size() == 0) return out;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      const int a = comp_index[static_cast<std::size_t>(i)], b = comp_index[static_cast<std::size_t>(j)];
      out.cov(i, j) = a >= 0 && b >= 0 ? cov_t(a, b) : 0.0;
    }
  }
  out.cov_ok = true;

  // How the estimate shifts when a held component is off (a consider analysis): the held
  // components freed for one more Jacobian, the rig's information with the nuisance
  // eliminated (S), and shift = -S_ee^-1 S_eh for the estimated (e) and held (h) ones.
  const bool held[6] = {hold.rot[0],   hold.rot[1], hold.trans[0],
                        hold.trans[1], hold.offset, hold.backlash};
  std::vector<int> est, hel;
  for (int i = 0; i < 6; ++i) (held[i] ? hel : est).push_back(i);
  if (hel.empty() || est.empty()) return out;
  for (double* b : {out.state.rot, out.state.trans, out.state.offset, out.state.backlash}) {
    problem.SetManifold(b, nullptr);
    problem.SetParameterBlockVariable(b);
  }
  ceres::CRSMatrix J2;
  problem.Evaluate(eo, nullptr, nullptr, nullptr, &J2);
  const Eigen::MatrixXd H2 = normal_matrix(J2);
  // Columns: rot (2), trans (2), offset, backlash, in the components' order; then the nuisance.
  std::vector<int> rig6 = {0, 1, 2, 3, 4, 5}, nuisance;
  for (int c = 6; c < J2.num_cols; ++c) {
    if (H2(c, c) > 0) nuisance.push_back(c);
  }
  const Eigen::MatrixXd S6 = schur_on(H2, rig6, nuisance);
  Eigen::MatrixXd See(est.size(), est.size()), Seh(est.size(), hel.size());
  for (std::size_t i = 0; i < est.size(); ++i) {
    for (std::size_t j = 0; j < est.size(); ++j)
      See(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = S6(est[i], est[j]);
    for (std::size_t j = 0; j < hel.size(); ++j)
      Seh(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = S6(est[i], hel[j]);
  }
  const Eigen::LDLT<Eigen::MatrixXd> see(See);
  if (see.info() != Eigen::Success) return out;
  const Eigen::MatrixXd shift = -see.solve(Seh);
  for (std::size_t i = 0; i < est.size(); ++i) {
    for (std::size_t j = 0; j < hel.size(); ++j)
      out.shift(est[i], hel[j]) = shift(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  }
  return out;
}

// The first sweep of each group (its pose is held: the group's world is its base frame).
std::vector<int> first_of_groups(const std::vector<RigSweepBeams>& sweeps) {
  std::vector<int> groups, firsts;
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    if (std::find(groups.begin(), groups.end(), sweeps[k].group) == groups.end()) {
      groups.push_back(sweeps[k].group);
      firsts.push_back(static_cast<int>(k));
    }
  }
  return firsts;
}

}  // namespace

namespace rig_cost {
namespace {

Evaluation evaluate(const ceres::CostFunction& cost,
                    const std::array<const double*, kBlocks>& blocks) {
  Evaluation out;
  std::array<double*, kBlocks> rows{};
  for (int b = 0; b < kBlocks; ++b)
    rows[static_cast<std::size_t>(b)] = out.jacobian[static_cast<std::size_t>(b)].data();
  cost.Evaluate(blocks.data(), &out.residual, rows.data());
  return out;
}

}  // namespace

Evaluation evaluate_closed_form(const Point& p, const Eigen::Vector3d& axis,
                                const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                                const std::array<const double*, kBlocks>& blocks) {
  return evaluate(PointPlaneClosedForm(p, axis, u, v), blocks);
}

Evaluation evaluate_autodiff(const Point& p, const Eigen::Vector3d& axis, const Eigen::Vector3d& u,
                             const Eigen::Vector3d& v,
                             const std::array<const double*, kBlocks>& blocks) {
  const ceres::AutoDiffCostFunction<PointPlaneCost, 1, 2, 2, 1, 1, 6, 3, 1> cost(
      new PointPlaneCost(p, axis, u, v));
  return evaluate(cost, blocks);
}

}  // namespace rig_cost

RigSweepBeams sweep_beams(const Sweep& sweep, const TiltTrack& tilt) {
  RigSweepBeams b;
  b.id = sweep.id;
  const Cloud& c = sweep.cloud;
  const std::size_t n = c.size();
  b.range_m.resize(n);
  b.angle_rad.resize(n);
  b.reported_rad.resize(n);
  b.direction.resize(n);
  b.row = c.row;
  b.col = c.col;
  b.grid_rows = c.grid_rows;
  b.grid_cols = c.grid_cols;
  const Rig& rig = sweep.rig;
  const Isometry T_la = rig.T_arm_laser.inverse();
  const double t0 = static_cast<double>(sweep.time_origin_utime);
  for (std::size_t i = 0; i < n; ++i) {
    const double t = t0 + 1e6 * (c.has_time() ? c.time_s[i] : 0.0);
    const double rep = tilt.at(t);
    const int dir = tilt.direction(t);
    const double phi = rig.arm_angle(rep, dir);
    // p_arm at the reference tilt -> base -> the arm at the beam's tilt -> laser.
    const Eigen::Vector3d p_base = rig.T_base_arm(sweep.reference_tilt_rad) * c.xyz[i].cast<double>();
    const Eigen::Vector3d p_l = T_la * (rig.T_base_arm(phi).inverse() * p_base);
    b.range_m[i] = static_cast<float>(std::hypot(p_l.x(), p_l.y()));
    b.angle_rad[i] = static_cast<float>(std::atan2(p_l.y(), p_l.x()));
    b.reported_rad[i] = static_cast<float>(rep);
    b.direction[i] = static_cast<std::int8_t>(dir);
  }
  return b;
}

Cloud rebuild_in_base(const RigSweepBeams& b, const Rig& rig) {
  Cloud c;
  const std::size_t n = b.range_m.size();
  c.xyz.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const double r = b.range_m[i], a = b.angle_rad[i];
    const double phi = rig.arm_angle(b.reported_rad[i], b.direction[i]);
    c.xyz[i] = (rig.T_base_arm(phi) * (rig.T_arm_laser * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.0))).cast<float>();
  }
  c.row = b.row;
  c.col = b.col;
  c.grid_rows = b.grid_rows;
  c.grid_cols = b.grid_cols;
  return c;
}

Result<RigCalibration> calibrate_rig(const std::vector<RigSweepBeams>& sweeps,
                                     const std::vector<Isometry>& T_world_base, const Rig& nominal,
                                     const RigCalibrationOptions& opt) {
  if (sweeps.size() != T_world_base.size()) return fail("calibrate_rig: one pose per sweep");
  if (sweeps.empty()) return fail("no sweeps to calibrate from");
  RigCalibration out;
  out.nominal = nominal;
  out.sweeps = sweeps.size();
  const std::vector<int> firsts = first_of_groups(sweeps);

  // Tilt motion and its directions.
  double lo = 1e9, hi = -1e9;
  for (const auto& s : sweeps) {
    int up = 0, down = 0;
    for (std::size_t i = 0; i < s.reported_rad.size(); ++i) {
      lo = std::min<double>(lo, s.reported_rad[i]);
      hi = std::max<double>(hi, s.reported_rad[i]);
      (s.direction[i] > 0 ? up : down) += s.direction[i] != 0 ? 1 : 0;
    }
    if (up + down == 0) continue;
    (up >= down ? out.up_sweeps : out.down_sweeps) += 1;
  }
  if (!(hi - lo >= deg_to_rad(opt.min_tilt_range_deg))) {
    return fail("the tilt moved through only ", std::to_string(rad_to_deg(std::max(0.0, hi - lo))),
                " degrees in these sweeps; at least ", std::to_string(opt.min_tilt_range_deg),
                " are needed (no motion of the tilt, nothing to calibrate)");
  }

  Holds hold;
  if (out.up_sweeps == 0 || out.down_sweeps == 0) {
    hold.backlash = true;
    out.held.push_back("backlash: every sweep nods the same way, so the play between the directions is not seen");
  }
  // The robot's motion: the encoder offset needs a level floor and a move.
  double travel = 0.0, turn = 0.0;
  for (std::size_t k = 0; k < sweeps.size(); ++k) {
    std::size_t k0 = k;
    for (int f : firsts) {
      if (sweeps[static_cast<std::size_t>(f)].group == sweeps[k].group) k0 = static_cast<std::size_t>(f);
    }
    const Isometry& T0 = T_world_base[k0];
    travel = std::max(travel, (T_world_base[k].translation() - T0.translation()).norm());
    turn = std::max(turn, rotation_angle_between(T_world_base[k], T0));
  }
  if (!opt.planar_motion) {
    hold.offset = true;
    out.held.push_back("encoder offset: with free 6-DoF poses (no level floor assumed) it is a rotation of every sweep");
  } else if (travel < 0.3 && turn < deg_to_rad(5.0)) {
    hold.offset = true;
    out.held.push_back("encoder offset: the robot did not move between sweeps (it is then a rotation of every sweep)");
  }
  out.held.push_back("mount translation along the tilt axis: moves every sweep rigidly (the pose absorbs it)");
  out.held.push_back("mount rotation about the tilt axis: the same as the encoder offset; it is reported in encoder_offset");

  RigState start;
  start.offset[0] = nominal.encoder_offset_rad;
  start.backlash[0] = nominal.backlash_rad;
  Eigen::Vector3d u, v;
  across_axis(nominal.tilt_axis, u, v);

  // Pass 1: planes under the nominal rig, wide gates.
  Association as = associate(sweeps, T_world_base, nominal, opt, opt.max_plane_gate_m, opt.max_plane_angle_deg);
  auto check_planes = [&](const Association& a) -> Result<void> {
    std::size_t shared = 0;
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    for (const auto& p : a.planes) {
      std::vector<std::size_t> s = p.sweeps;
      std::sort(s.begin(), s.end());
      if (std::unique(s.begin(), s.end()) - s.begin() >= 2) ++shared;
      N += p.weight * p.n * p.n.transpose();
    }
    if (shared < opt.min_planes) {
      return fail("too few planes: ", std::to_string(shared), " large planes are seen by two sweeps or more (",
                  std::to_string(a.planes.size()), " in all); at least ", std::to_string(opt.min_planes),
                  " are needed");
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(N);
    const double ratio = es.eigenvalues()(0) / std::max(1e-12, es.eigenvalues()(2));
    if (ratio < opt.min_direction_ratio) {
      return fail("planes in too few directions: their normals leave one direction nearly unseen "
                  "(smallest/largest spread ", std::to_string(ratio), " < ", std::to_string(opt.min_direction_ratio),
                  "); walls of two directions and a floor are needed");
    }
    return ok();
  };
  if (auto r = check_planes(as); !r) return tl::unexpected(r.error());

  Holds all;
  all.rot[0] = all.rot[1] = all.trans[0] = all.trans[1] = all.offset = all.backlash = true;
  Solved s1 = solve(as, firsts, T_world_base, nominal, start, hold, opt, false);

  // Pass 2: planes found again under the first estimate, narrower gates; then the
  // parameters the data cannot pin down are held and the problem solved once more.
  const Rig rig1 = apply(nominal, s1.state, u, v);
  std::vector<Isometry> T1(sweeps.size());
  for (std::size_t k = 0; k < sweeps.size(); ++k) T1[k] = pose_of(s1.poses[k].data());
  // Samples are made with `nominal` mount (q = T_nominal p_laser): associate with rig1's
  // geometry, then rebuild q with the nominal mount.
  Association as2 = associate(sweeps, T1, rig1, opt, 0.5 * opt.max_plane_gate_m, 0.5 * opt.max_plane_angle_deg);
  for (auto& smp : as2.samples) smp.point.q = nominal.T_arm_laser * (rig1.T_arm_laser.inverse() * smp.point.q);
  if (auto r = check_planes(as2); !r) return tl::unexpected(r.error());
  Solved s2 = solve(as2, firsts, T1, nominal, s1.state, hold, opt, true);
  // Hold what the data cannot pin down, one parameter at a time: the worst determined
  // (largest sigma against its limit) is held at nominal and the problem solved again, since
  // holding one can leave another weak (or make it well determined), until every free one is
  // within its limit.
  const double lim[6] = {deg_to_rad(opt.max_sigma_deg), deg_to_rad(opt.max_sigma_deg), opt.max_sigma_m,
                         opt.max_sigma_m, deg_to_rad(opt.max_sigma_deg), deg_to_rad(opt.max_sigma_deg)};
  bool* flags[6] = {&hold.rot[0], &hold.rot[1], &hold.trans[0], &hold.trans[1], &hold.offset, &hold.backlash};
  const char* names[6] = {"mount rotation (first axis across the tilt axis)", "mount rotation (second axis across the tilt axis)",
                          "mount translation (first axis across the tilt axis)", "mount translation (second axis across the tilt axis)",
                          "encoder offset", "backlash"};
  for (int round = 0; round < 6 && s2.cov_ok; ++round) {
    int worst = -1;
    double worst_ratio = 1.0;
    for (int i = 0; i < 6; ++i) {
      if (*flags[i]) continue;
      const double ratio = std::sqrt(std::max(0.0, s2.cov(i, i))) / lim[i];
      if (ratio > worst_ratio) {
        worst = i;
        worst_ratio = ratio;
      }
    }
    if (worst < 0) break;
    const bool metres = worst == 2 || worst == 3;
    const double sd = worst_ratio * lim[worst];
    char buf[220];
    std::snprintf(buf, sizeof buf, "%s: weakly observed in these sweeps (sigma %.3g %s > %.3g %s), held at nominal",
                  names[worst], metres ? sd * 1e3 : rad_to_deg(sd), metres ? "mm" : "deg",
                  metres ? lim[worst] * 1e3 : rad_to_deg(lim[worst]), metres ? "mm" : "deg");
    out.held.push_back(buf);
    *flags[worst] = true;
    RigState restart = s2.state;
    if (hold.rot[0]) restart.rot[0] = 0;
    if (hold.rot[1]) restart.rot[1] = 0;
    if (hold.trans[0]) restart.trans[0] = 0;
    if (hold.trans[1]) restart.trans[1] = 0;
    if (hold.offset) restart.offset[0] = start.offset[0];
    if (hold.backlash) restart.backlash[0] = start.backlash[0];
    s2 = solve(as2, firsts, T1, nominal, restart, hold, opt, true);
  }
  if (!s2.cov_ok && !hold.all()) {
    out.warnings.push_back("the rig's covariance could not be computed (some parameter is left free by the data); "
                           "treat the result with care");
  }
  // The nominal rig's flatness on the same planes (poses and planes optimised, rig held).
  const Solved s0 = solve(as2, firsts, T1, nominal, start, all, opt, false);

  out.rig = apply(nominal, s2.state, u, v);
  out.axis_u = u;
  out.axis_v = v;
  out.rotation_arm = s2.state.rot[0] * u + s2.state.rot[1] * v;
  out.translation_arm = s2.state.trans[0] * u + s2.state.trans[1] * v;
  out.T_world_base.resize(sweeps.size());
  for (std::size_t k = 0; k < sweeps.size(); ++k) out.T_world_base[k] = pose_of(s2.poses[k].data());
  out.planes = as2.planes.size();
  out.points = as2.samples.size();
  out.rms_before_m = s0.rms_m;
  out.rms_after_m = s2.rms_m;
  auto sd = [&](int i) { return s2.cov_ok ? std::sqrt(std::max(0.0, s2.cov(i, i))) : 0.0; };
  // With the held components' plausible errors carried through their shift of this one.
  const double plausible[6] = {deg_to_rad(opt.held_rotation_sigma_deg),
                               deg_to_rad(opt.held_rotation_sigma_deg),
                               opt.held_translation_sigma_m,
                               opt.held_translation_sigma_m,
                               deg_to_rad(opt.held_offset_sigma_deg),
                               deg_to_rad(opt.held_backlash_sigma_deg)};
  auto sd_held = [&](int i) {
    double var = sd(i) * sd(i);
    for (int j = 0; j < 6; ++j) var += std::pow(s2.shift(i, j) * plausible[j], 2);
    return s2.cov_ok ? std::sqrt(var) : 0.0;
  };
  // Component i of the state (the order of cov and shift), its value in `scale` units.
  auto add = [&](const char* name, int i, double value, double scale, const char* unit, bool held) {
    out.parameters.push_back({name, value * scale, held ? 0.0 : sd(i) * scale,
                              held ? 0.0 : sd_held(i) * scale, unit, !held, held ? "held" : ""});
  };
  const double deg = rad_to_deg(1.0);
  add("mount_rotation_u", 0, s2.state.rot[0], deg, "deg", hold.rot[0]);
  add("mount_rotation_v", 1, s2.state.rot[1], deg, "deg", hold.rot[1]);
  add("mount_translation_u", 2, s2.state.trans[0], 1.0, "m", hold.trans[0]);
  add("mount_translation_v", 3, s2.state.trans[1], 1.0, "m", hold.trans[1]);
  add("encoder_offset", 4, s2.state.offset[0], deg, "deg", hold.offset);
  add("backlash", 5, out.rig.backlash_rad, deg, "deg", hold.backlash);
  if (s2.state.backlash[0] < 0) out.warnings.push_back("the backlash came out negative and was clamped to 0");
  // A mount measured by hand is off by millimetres and tenths of a degree; a correction far
  // beyond that is a wrong minimum (or a wrong nominal rig), not a calibration.
  if (out.translation_arm.norm() > 0.02 || out.rotation_arm.norm() > deg_to_rad(2.0) ||
      std::abs(s2.state.offset[0] - nominal.encoder_offset_rad) > deg_to_rad(3.0)) {
    char buf[300];
    std::snprintf(buf, sizeof buf,
                  "IMPLAUSIBLE: the correction (%.1f mm, %.2f deg mount, %.2f deg encoder offset) is far larger than a "
                  "mounting error; the result is likely a wrong minimum or the nominal rig is wrong: do not use it",
                  out.translation_arm.norm() * 1e3, rad_to_deg(out.rotation_arm.norm()),
                  rad_to_deg(s2.state.offset[0] - nominal.encoder_offset_rad));
    out.warnings.push_back(buf);
  }
  return out;
}

double planarity_rms(const std::vector<RigSweepBeams>& sweeps, const std::vector<Isometry>& T_world_base,
                     const Rig& rig, const RigCalibrationOptions& opt) {
  Association as = associate(sweeps, T_world_base, rig, opt, 0.5 * opt.max_plane_gate_m, 0.5 * opt.max_plane_angle_deg);
  Holds all;
  all.rot[0] = all.rot[1] = all.trans[0] = all.trans[1] = all.offset = all.backlash = true;
  // Samples hold q under `rig`'s mount; solve with `rig` as the nominal (state zero).
  RigState start;
  start.offset[0] = rig.encoder_offset_rad;
  start.backlash[0] = rig.backlash_rad;
  return solve(as, first_of_groups(sweeps), T_world_base, rig, start, all, opt, false).rms_m;
}

RigDifference observable_difference(const Rig& a, const Rig& b) {
  const Eigen::Vector3d k = b.tilt_axis.normalized();
  const Isometry Ca = a.T_base_arm(-a.encoder_offset_rad) * a.T_arm_laser;
  const Isometry Cb = b.T_base_arm(-b.encoder_offset_rad) * b.T_arm_laser;
  const Isometry D = Ca * Cb.inverse();
  const Eigen::AngleAxisd aa(D.linear());
  const Eigen::Vector3d w = aa.angle() * aa.axis();
  RigDifference out;
  out.about_axis_deg = rad_to_deg(w.dot(k));
  out.across_axis_deg = rad_to_deg((w - k * w.dot(k)).norm());
  const Eigen::Vector3d dt = Ca.translation() - Cb.translation();
  out.translation = dt - k * dt.dot(k);
  out.translation_m = out.translation.norm();
  out.backlash_deg = rad_to_deg(a.backlash_rad - b.backlash_rad);
  return out;
}


}  // namespace lasercam::ws

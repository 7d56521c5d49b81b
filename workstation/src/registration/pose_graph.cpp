// The pose graph: one pose per sweep (translation and unit quaternion), one residual per
// relative-pose edge, whitened by the edge's information, under a Cauchy loss; the first
// pose fixed. Solved by Ceres (sparse normal Cholesky), covariance by ceres::Covariance.
// The only translation unit that includes Ceres.
#include <cmath>
#include <memory>

#include <ceres/ceres.h>
#include <ceres/manifold.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "lasercam/ws/mapping.hpp"

namespace lasercam::ws {
namespace {

// The pose b relative to a (T_a^-1 T_b) from the parameter blocks.
template <typename T>
void relative(const T* ta, const T* qa, const T* tb, const T* qb, Eigen::Quaternion<T>& q_ab,
              Eigen::Matrix<T, 3, 1>& t_ab) {
  const Eigen::Map<const Eigen::Matrix<T, 3, 1>> p_a(ta), p_b(tb);
  const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
  q_ab = q_a.conjugate() * q_b;
  t_ab = q_a.conjugate() * (p_b - p_a);
}

// An error pose as [t_E, 2 vec(q_E)] (small-angle rotation vector), whitened: r = L^T e.
template <typename T>
void whitened(const Eigen::Quaternion<T>& q_e, const Eigen::Matrix<T, 3, 1>& t_e, const Matrix6d& L_t, T* out) {
  Eigen::Matrix<T, 6, 1> e;
  e.template head<3>() = t_e;
  // The quaternion's sign is free: keep the error on the short side.
  const T s = q_e.w() < T(0) ? T(-2) : T(2);
  e.template tail<3>() = s * q_e.vec();
  Eigen::Map<Eigen::Matrix<T, 6, 1>> r(out);
  r = L_t.template cast<T>() * e;
}

// Residual of edge (a -> b) measured as Z = T_a_b: E = (T_a^-1 T_b) Z^-1, whitened with
// info = L L^T.
class RelativePoseCost {
 public:
  RelativePoseCost(const Eigen::Isometry3d& Z, const Matrix6d& sqrt_info_t)
      : q_z_(Eigen::Quaterniond(Z.linear()).normalized()), t_z_(Z.translation()), L_t_(sqrt_info_t) {}

  template <typename T>
  bool operator()(const T* ta, const T* qa, const T* tb, const T* qb, T* out) const {
    Eigen::Quaternion<T> q_ab;
    Eigen::Matrix<T, 3, 1> t_ab;
    relative(ta, qa, tb, qb, q_ab, t_ab);
    const Eigen::Quaternion<T> q_e = q_ab * q_z_.conjugate().template cast<T>();
    whitened(q_e, Eigen::Matrix<T, 3, 1>(t_ab - (q_e * t_z_.template cast<T>())), L_t_, out);
    return true;
  }

 private:
  Eigen::Quaterniond q_z_;
  Eigen::Vector3d t_z_;
  Matrix6d L_t_;  // L^T
};

// Smooth motion over three consecutive poses: the step b -> c against the step a -> b,
// E = (T_a^-1 T_b)^-1 (T_b^-1 T_c), whitened.
class SmoothMotionCost {
 public:
  explicit SmoothMotionCost(const Matrix6d& sqrt_info_t) : L_t_(sqrt_info_t) {}

  template <typename T>
  bool operator()(const T* ta, const T* qa, const T* tb, const T* qb, const T* tc, const T* qc, T* out) const {
    Eigen::Quaternion<T> q_ab, q_bc;
    Eigen::Matrix<T, 3, 1> t_ab, t_bc;
    relative(ta, qa, tb, qb, q_ab, t_ab);
    relative(tb, qb, tc, qc, q_bc, t_bc);
    // E = D1^-1 D2: rotation q_ab^-1 q_bc, translation q_ab^-1 (t_bc - t_ab).
    whitened(Eigen::Quaternion<T>(q_ab.conjugate() * q_bc), Eigen::Matrix<T, 3, 1>(q_ab.conjugate() * (t_bc - t_ab)),
             L_t_, out);
    return true;
  }

 private:
  Matrix6d L_t_;  // L^T
};

Matrix6d sqrt_information_t(const Matrix6d& info) {
  // info = L L^T; the residual is L^T e. Symmetrise and clamp tiny negative eigenvalues.
  const Matrix6d S = 0.5 * (info + info.transpose());
  Eigen::LLT<Matrix6d> llt(S);
  if (llt.info() == Eigen::Success) return llt.matrixL().transpose();
  Eigen::SelfAdjointEigenSolver<Matrix6d> es(S);
  const Vector6d ev = es.eigenvalues().cwiseMax(1e-12);
  return (es.eigenvectors() * ev.cwiseSqrt().asDiagonal() * es.eigenvectors().transpose());
}

}  // namespace

Vector6d edge_error(const Eigen::Isometry3d& T_from, const Eigen::Isometry3d& T_to,
                    const Eigen::Isometry3d& T_from_to) {
  const Eigen::Isometry3d E = (T_from.inverse() * T_to) * T_from_to.inverse();
  Eigen::Quaterniond q(E.linear());
  q.normalize();
  Vector6d e;
  e.head<3>() = E.translation();
  e.tail<3>() = (q.w() < 0 ? -2.0 : 2.0) * q.vec();
  return e;
}

PoseGraphResult optimise_pose_graph(const std::vector<Eigen::Isometry3d>& T_init,
                                    std::vector<GraphEdge>& edges, double robust_scale,
                                    bool covariance, const Matrix6d* smooth_information) {
  PoseGraphResult out;
  const std::size_t n = T_init.size();
  out.T = T_init;
  if (n == 0) return out;
  std::vector<Eigen::Vector3d> t(n);
  std::vector<Eigen::Quaterniond> q(n);
  for (std::size_t k = 0; k < n; ++k) {
    t[k] = T_init[k].translation();
    q[k] = Eigen::Quaterniond(T_init[k].linear()).normalized();
  }

  ceres::Problem::Options po;
  po.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  ceres::EigenQuaternionManifold quaternion_manifold;
  std::vector<bool> used(n, false);
  for (auto& e : edges) {
    if (!e.in_graph) continue;
    const auto a = static_cast<std::size_t>(e.from), b = static_cast<std::size_t>(e.to);
    if (a >= n || b >= n || a == b) continue;
    auto* cost = new ceres::AutoDiffCostFunction<RelativePoseCost, 6, 3, 4, 3, 4>(
        new RelativePoseCost(e.T_from_to, sqrt_information_t(e.information)));
    // Odometry is the measurement a registration is judged against, with its own honest
    // covariance: under a robust loss a wrong registration could outvote it at no cost (the
    // Cauchy loss flattens a 2.5 m odometry residual) and never be rejected as the worst edge.
    ceres::LossFunction* loss =
        e.kind == EdgeKind::kOdometry ? nullptr : new ceres::CauchyLoss(robust_scale);
    problem.AddResidualBlock(cost, loss, t[a].data(), q[a].coeffs().data(), t[b].data(),
                             q[b].coeffs().data());
    used[a] = used[b] = true;
  }
  if (smooth_information) {
    const Matrix6d L = sqrt_information_t(*smooth_information);
    for (std::size_t k = 2; k < n; ++k) {
      if (!used[k] || !used[k - 1] || !used[k - 2]) continue;
      auto* cost = new ceres::AutoDiffCostFunction<SmoothMotionCost, 6, 3, 4, 3, 4, 3, 4>(new SmoothMotionCost(L));
      problem.AddResidualBlock(cost, new ceres::CauchyLoss(robust_scale), t[k - 2].data(), q[k - 2].coeffs().data(),
                               t[k - 1].data(), q[k - 1].coeffs().data(), t[k].data(), q[k].coeffs().data());
    }
  }
  for (std::size_t k = 0; k < n; ++k) {
    if (!used[k]) continue;
    problem.SetManifold(q[k].coeffs().data(), &quaternion_manifold);
  }
  if (!used[0]) {
    out.summary = "no edge touches the first pose";
    return out;
  }
  problem.SetParameterBlockConstant(t[0].data());
  problem.SetParameterBlockConstant(q[0].coeffs().data());

  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  so.max_num_iterations = 100;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  out.converged = summary.IsSolutionUsable();
  out.iterations = static_cast<int>(summary.iterations.size());
  out.cost_initial = summary.initial_cost;
  out.cost_final = summary.final_cost;
  out.summary = summary.BriefReport();
  for (std::size_t k = 0; k < n; ++k) {
    if (!used[k]) continue;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = q[k].normalized().toRotationMatrix();
    T.translation() = t[k];
    out.T[k] = T;
  }
  for (auto& e : edges) {
    const auto a = static_cast<std::size_t>(e.from), b = static_cast<std::size_t>(e.to);
    if (a >= n || b >= n) continue;
    const Vector6d err = edge_error(out.T[a], out.T[b], e.T_from_to);
    e.residual_m = err.head<3>().norm();
    e.residual_deg = err.tail<3>().norm() * 180.0 / M_PI;
    e.chi2 = err.dot(e.information * err);
  }

  if (covariance && out.converged) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;  // pseudo-inverse: a pose left free by the edges gets a huge sigma
    ceres::Covariance cov(co);
    std::vector<std::pair<const double*, const double*>> blocks;
    for (std::size_t k = 1; k < n; ++k) {
      if (!used[k]) continue;
      blocks.emplace_back(t[k].data(), t[k].data());
      blocks.emplace_back(q[k].coeffs().data(), q[k].coeffs().data());
    }
    if (cov.Compute(blocks, &problem)) {
      out.sigma.assign(n, Vector6d::Zero());
      for (std::size_t k = 1; k < n; ++k) {
        if (!used[k]) {
          out.sigma[k].setConstant(std::numeric_limits<double>::infinity());
          continue;
        }
        Eigen::Matrix3d Ct, Cq;
        cov.GetCovarianceBlock(t[k].data(), t[k].data(), Ct.data());
        cov.GetCovarianceBlockInTangentSpace(q[k].coeffs().data(), q[k].coeffs().data(), Cq.data());
        // Ceres' quaternion tangent is half the rotation vector.
        out.sigma[k].head<3>() = Ct.diagonal().cwiseMax(0.0).cwiseSqrt();
        out.sigma[k].tail<3>() = 2.0 * Cq.diagonal().cwiseMax(0.0).cwiseSqrt();
      }
    }
  }
  return out;
}

}  // namespace lasercam::ws

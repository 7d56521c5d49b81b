#include "lasercam/ws/trajectory.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include <Eigen/SVD>

namespace lasercam::ws {

Result<Trajectory> read_tum(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail(path, ": cannot open trajectory");
  Trajectory out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::istringstream fields(line);
    double v[8];
    for (double& x : v) {
      if (!(fields >> x)) {
        return fail(path, ":", std::to_string(line_no),
                    ": expected 8 numbers 't tx ty tz qx qy qz qw'");
      }
    }
    Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-3) {
      return fail(path, ":", std::to_string(line_no), ": quaternion is not of unit length");
    }
    StampedPose p;
    p.t_s = v[0];
    p.T = make_transform(q.normalized().toRotationMatrix(), Eigen::Vector3d(v[1], v[2], v[3]));
    out.push_back(p);
  }
  return out;
}

std::string tum_line(const StampedPose& pose) {
  const Eigen::Quaterniond q(pose.T.linear());
  const Eigen::Vector3d& t = pose.T.translation();
  char buf[256];
  std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f %.9f %.9f %.9f %.9f", pose.t_s, t.x(), t.y(),
                t.z(), q.x(), q.y(), q.z(), q.w());
  return buf;
}

Result<void> write_tum(const std::string& path, const Trajectory& trajectory) {
  std::ofstream out(path);
  if (!out) return fail(path, ": cannot write trajectory");
  out << "# timestamp tx ty tz qx qy qz qw (T_map_base, metres, Hamilton quaternion)\n";
  for (const auto& p : trajectory) out << tum_line(p) << "\n";
  if (!out) return fail(path, ": write failed");
  return ok();
}

Result<TrajectoryError> compare_trajectories(const Trajectory& estimate,
                                             const Trajectory& reference, double max_dt_s) {
  std::vector<std::pair<Isometry, Isometry>> pairs;  // (estimate, reference)
  std::vector<double> times;
  for (const auto& e : estimate) {
    const StampedPose* best = nullptr;
    for (const auto& r : reference) {
      if (best == nullptr || std::abs(r.t_s - e.t_s) < std::abs(best->t_s - e.t_s)) best = &r;
    }
    if (best != nullptr && std::abs(best->t_s - e.t_s) <= max_dt_s) {
      pairs.emplace_back(e.T, best->T);
      times.push_back(e.t_s);
    }
  }
  if (pairs.size() < 2) {
    return fail("only ", std::to_string(pairs.size()),
                " poses of the estimate match the reference in time (within ",
                std::to_string(max_dt_s), " s)");
  }
  const Isometry E0inv = pairs.front().first.inverse();
  const Isometry R0inv = pairs.front().second.inverse();
  for (auto& [e, r] : pairs) {
    e = E0inv * e;
    r = R0inv * r;
  }

  TrajectoryError err;
  err.matched = static_cast<int>(pairs.size());
  double sum2 = 0.0;
  for (const auto& [e, r] : pairs) {
    const double d = (e.translation() - r.translation()).norm();
    sum2 += d * d;
    err.ate_max_m = std::max(err.ate_max_m, d);
  }
  err.ate_rmse_m = std::sqrt(sum2 / static_cast<double>(pairs.size()));

  // Best rigid alignment of the estimated positions onto the reference (Horn's method).
  const auto n = static_cast<Eigen::Index>(pairs.size());
  Eigen::Matrix3Xd P(3, n), Q(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    P.col(i) = pairs[static_cast<std::size_t>(i)].first.translation();
    Q.col(i) = pairs[static_cast<std::size_t>(i)].second.translation();
  }
  const Eigen::Vector3d pm = P.rowwise().mean();
  const Eigen::Vector3d qm = Q.rowwise().mean();
  const Eigen::Matrix3d S = (Q.colwise() - qm) * (P.colwise() - pm).transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(S, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) D(2, 2) = -1;
  const Eigen::Matrix3d Ra = svd.matrixU() * D * svd.matrixV().transpose();
  const Eigen::Vector3d ta = qm - Ra * pm;
  double sum2a = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    sum2a += (Ra * P.col(i) + ta - Q.col(i)).squaredNorm();
  }
  err.ate_aligned_rmse_m = std::sqrt(sum2a / static_cast<double>(n));
  err.alignment_yaw_deg = rad_to_deg(std::atan2(Ra(1, 0), Ra(0, 0)));

  double st2 = 0.0, sr2 = 0.0;
  for (std::size_t i = 0; i + 1 < pairs.size(); ++i) {
    const Isometry de = pairs[i].first.inverse() * pairs[i + 1].first;
    const Isometry dr = pairs[i].second.inverse() * pairs[i + 1].second;
    const Isometry delta = dr.inverse() * de;
    PairError pe;
    pe.t_s = times[i];
    pe.translation_m = delta.translation().norm();
    pe.rotation_deg = rad_to_deg(Eigen::AngleAxisd(delta.linear()).angle());
    st2 += pe.translation_m * pe.translation_m;
    sr2 += pe.rotation_deg * pe.rotation_deg;
    err.rpe_trans_max_m = std::max(err.rpe_trans_max_m, pe.translation_m);
    err.rpe_rot_max_deg = std::max(err.rpe_rot_max_deg, pe.rotation_deg);
    err.rpe.push_back(pe);
  }
  const auto np = static_cast<double>(err.rpe.size());
  err.rpe_trans_rmse_m = std::sqrt(st2 / np);
  err.rpe_rot_rmse_deg = std::sqrt(sr2 / np);
  return err;
}

}  // namespace lasercam::ws

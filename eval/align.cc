#include "eval/align.h"

#include <Eigen/SVD>
#include <cmath>
#include <map>
#include <stdexcept>

namespace pt {

TrajectoryScore AlignAndScore(const std::vector<CameraRow>& estimate,
                              const std::vector<CameraRow>& truth, AlignMode mode,
                              double min_spread_m) {
  std::map<long long, const CameraRow*> by_frame;
  for (const auto& r : truth) by_frame[r.frame] = &r;
  std::vector<const CameraRow*> a, b;
  for (const auto& e : estimate) {
    const auto it = by_frame.find(e.frame);
    if (it == by_frame.end()) continue;
    a.push_back(&e);
    b.push_back(it->second);
  }
  const int n = int(a.size());
  if (n < (mode == AlignMode::kSimilarity ? 3 : 2)) {
    throw std::invalid_argument("AlignAndScore: too few matching frames");
  }
  TrajectoryScore s;
  s.matched = n;
  Eigen::Vector3d ma = Eigen::Vector3d::Zero(), mb = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    ma += a[i]->t;
    mb += b[i]->t;
    if (i > 0) s.path_length_m += (b[i]->t - b[i - 1]->t).norm();
  }
  ma /= n;
  mb /= n;
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  double var_a = 0, spread2 = 0;
  for (int i = 0; i < n; ++i) {
    N += (b[i]->t - mb) * (a[i]->t - ma).transpose();
    var_a += (a[i]->t - ma).squaredNorm();
    spread2 += (b[i]->t - mb).squaredNorm();
  }
  var_a /= n;
  const double spread = std::sqrt(spread2 / n);
  if (mode == AlignMode::kYawTranslation) {
    if (spread < min_spread_m) {
      N.setZero();
      for (int i = 0; i < n; ++i) {
        N += b[i]->q.toRotationMatrix() * a[i]->q.toRotationMatrix().transpose();
      }
      s.yaw_from_rotations = true;
    }
    const double psi = std::atan2(N(1, 0) - N(0, 1), N(0, 0) + N(1, 1));
    s.yaw_deg = psi * 180.0 / M_PI;
    s.R = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    s.scale = 1.0;
  } else if (mode == AlignMode::kRigidFromRotations) {
    Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
    for (int i = 0; i < n; ++i) {
      M += b[i]->q.toRotationMatrix() * a[i]->q.toRotationMatrix().transpose();
    }
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) D(2, 2) = -1;
    s.R = svd.matrixU() * D * svd.matrixV().transpose();
    s.yaw_from_rotations = true;
  } else {
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(N / n, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0) D(2, 2) = -1;
    s.R = svd.matrixU() * D * svd.matrixV().transpose();
    s.scale = var_a > 0 ? (svd.singularValues().asDiagonal() * D).trace() / var_a : 1.0;
  }
  s.t = mb - s.scale * s.R * ma;
  double r2 = 0, p2 = 0, t2 = 0;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d Re = s.R * a[i]->q.toRotationMatrix();
    const Eigen::AngleAxisd err(b[i]->q.toRotationMatrix().transpose() * Re);
    r2 += err.angle() * err.angle();
    const Eigen::Vector3d ze = Re.transpose().col(2),
                          zt = b[i]->q.toRotationMatrix().transpose().col(2);
    const double tilt = std::atan2(ze.cross(zt).norm(), ze.dot(zt));
    t2 += tilt * tilt;
    const double pe = (s.scale * s.R * a[i]->t + s.t - b[i]->t).norm();
    p2 += pe * pe;
    s.position_max_m = std::max(s.position_max_m, pe);
  }
  s.rotation_rmse_deg = std::sqrt(r2 / n) * 180.0 / M_PI;
  s.position_rmse_m = std::sqrt(p2 / n);
  s.tilt_rmse_deg = std::sqrt(t2 / n) * 180.0 / M_PI;
  return s;
}

}  // namespace pt

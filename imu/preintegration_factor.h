// Ceres cost functors around the preintegration residual (imu/preintegration.h)
// for the solver. Autodiff on the templated residual.
//
// Parameter blocks (flat layouts of lie/manifold.h):
//   T_W_B (7): [qx, qy, qz, qw, tx, ty, tz]  (use pt::SE3Manifold),
//   v_W   (3): m/s,
//   bias  (6): [b_a (m/s^2); b_g (rad/s)],
//   td    (1): camera-to-lens-clock offset, s (frame time = poll time + td).
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "ceres/autodiff_cost_function.h"
#include "imu/preintegration.h"
#include "lie/se3.h"

namespace pt {

// Whitening of a covariance: L^-1 with Sigma = L L^T, so that
// |L^-1 r|^2 = r^T Sigma^-1 r. Throws std::invalid_argument if Sigma is not
// positive definite.
template <int N>
Eigen::Matrix<double, N, N> SqrtInformation(const Eigen::Matrix<double, N, N>& cov) {
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(cov);
  if (llt.info() != Eigen::Success) {
    throw std::invalid_argument("SqrtInformation: covariance not positive definite");
  }
  return llt.matrixL().solve(Eigen::Matrix<double, N, N>::Identity());
}

// Whitened preintegration residual (9), blocks (T_W_Bi, v_i, bias_i, T_W_Bj,
// v_j, td). The increments were preintegrated with bounds shifted by td_lin_s;
// the residual uses dtd = td - td_lin_s.
class ImuPreintegrationCost {
 public:
  ImuPreintegrationCost(const PreintegratedImu& pim, const Eigen::Vector3d& g_W, double td_lin_s)
      : pim_(pim), g_W_(g_W), td_lin_s_(td_lin_s), sqrt_info_(SqrtInformation<9>(pim.cov)) {}

  template <typename T>
  bool operator()(const T* T_W_Bi, const T* v_i, const T* bias_i, const T* T_W_Bj, const T* v_j,
                  const T* td, T* residual) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const SE3<T> Ti = SE3<T>::FromData(T_W_Bi);
    const SE3<T> Tj = SE3<T>::FromData(T_W_Bj);
    Eigen::Matrix<T, 9, 1> r;
    if (!PreintegrationResidual<T>(
            pim_, g_W_, Ti.so3(), Ti.translation(), Vec3(v_i[0], v_i[1], v_i[2]), Tj.so3(),
            Tj.translation(), Vec3(v_j[0], v_j[1], v_j[2]), Vec3(bias_i[0], bias_i[1], bias_i[2]),
            Vec3(bias_i[3], bias_i[4], bias_i[5]), T(td[0] - td_lin_s_), &r)) {
      return false;
    }
    Eigen::Map<Eigen::Matrix<T, 9, 1>> out(residual);
    out = sqrt_info_.cast<T>() * r;
    return true;
  }

  static ceres::CostFunction* Create(const PreintegratedImu& pim, const Eigen::Vector3d& g_W,
                                     double td_lin_s) {
    return new ceres::AutoDiffCostFunction<ImuPreintegrationCost, 9, 7, 3, 6, 7, 3, 1>(
        new ImuPreintegrationCost(pim, g_W, td_lin_s));
  }

 private:
  PreintegratedImu pim_;
  Eigen::Vector3d g_W_;
  double td_lin_s_;
  Matrix9d sqrt_info_;
};

// Whitened bias random-walk residual (6): L^-1 (bias_j - bias_i), Sigma =
// BiasRandomWalkCovariance over the window (pim.bias_rw_cov).
class ImuBiasRandomWalkCost {
 public:
  explicit ImuBiasRandomWalkCost(const Eigen::Matrix<double, 6, 6>& cov)
      : sqrt_info_(SqrtInformation<6>(cov)) {}

  template <typename T>
  bool operator()(const T* bias_i, const T* bias_j, T* residual) const {
    Eigen::Matrix<T, 6, 1> d;
    for (int k = 0; k < 6; ++k) d[k] = bias_j[k] - bias_i[k];
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(residual);
    out = sqrt_info_.cast<T>() * d;
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, 6, 6>& cov) {
    return new ceres::AutoDiffCostFunction<ImuBiasRandomWalkCost, 6, 6, 6>(
        new ImuBiasRandomWalkCost(cov));
  }

 private:
  Eigen::Matrix<double, 6, 6> sqrt_info_;
};

}  // namespace pt

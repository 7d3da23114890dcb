// ceres::Manifold adapters for pt::SO3 and pt::SE3 (Ceres 2.1 API), right
// perturbation:
//   Plus(x, delta)  = x * exp(delta),
//   Minus(y, x)     = log(x^-1 * y),
// so Minus(Plus(x, d), x) = d for |rotation part of d| < pi.
//
// SO3Manifold: ambient 4 = Eigen quaternion storage [qx, qy, qz, qw],
//              tangent 3 = omega (rad).
// SE3Manifold: ambient 7 = [qx, qy, qz, qw, tx, ty, tz],
//              tangent 6 = [upsilon; omega] (Sophus order, see se3.h).
// Plus normalises the quaternion of x before use (a slightly non-unit x from
// the solver is treated as the rotation it represents); Plus writes a unit
// quaternion. Minus picks the shorter of q and -q (|omega| <= pi). The
// Jacobians below are written for unit x; for a non-unit x they are those of
// the normalising Plus / Minus (SO3 MinusJacobian gains a factor 1/|x|).
//
// Jacobians (all row-major, as Ceres expects):
//  SO3 PlusJacobian, 4 x 3, d(q * exp(d))/dd at d = 0, with q = [v; w]:
//      rows [x y z] = 1/2 (w I + hat(v)),   row [w] = -1/2 v^T.
//  SO3 MinusJacobian, 3 x 4, d log(x^-1 y)/dy at y = x, x = [v; w]:
//      columns [x y z] = 2 (w I - hat(v)),  column [w] = -2 v.
//    (MinusJacobian * PlusJacobian = (w^2 + |v|^2) I = I for unit x.)
//  SE3 PlusJacobian, 7 x 6 (columns upsilon, omega):
//      rows q (0..3): [0_{4x3} | SO3 PlusJacobian],  rows t (4..6): [R | 0_{3x3}].
//  SE3 MinusJacobian, 6 x 7 (columns q, t):
//      rows upsilon: [0_{3x4} | R^T],  rows omega: [SO3 MinusJacobian | 0_{3x3}].
//    (translation of x * exp(d) is t + R V(omega) upsilon; at d = 0 only the
//    upsilon column survives, and V(0) = I.)
//
// SO3PlusMinus / SE3PlusMinus are the same operations as templated functors
// for ceres::AutoDiffManifold (AutoDiffSO3Manifold / AutoDiffSE3Manifold);
// they are used to check the analytic Jacobians and for Jet-typed code.
#pragma once

#include <Eigen/Core>

#include "ceres/autodiff_manifold.h"
#include "ceres/manifold.h"
#include "lie/se3.h"
#include "lie/so3.h"

namespace pt {

// Templated Plus / Minus on the SO3 ambient layout [qx, qy, qz, qw].
struct SO3PlusMinus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    const SO3<T> r =
        SO3<T>::FromData(x) * SO3<T>::exp(Eigen::Matrix<T, 3, 1>(delta[0], delta[1], delta[2]));
    for (int i = 0; i < 4; ++i) x_plus_delta[i] = r.data()[i];
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    const Eigen::Matrix<T, 3, 1> d = (SO3<T>::FromData(x).inverse() * SO3<T>::FromData(y)).log();
    for (int i = 0; i < 3; ++i) y_minus_x[i] = d[i];
    return true;
  }
};

// Templated Plus / Minus on the SE3 ambient layout [qx, qy, qz, qw, tx, ty, tz].
struct SE3PlusMinus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    const Eigen::Matrix<T, 6, 1> d = Eigen::Map<const Eigen::Matrix<T, 6, 1>>(delta);
    (SE3<T>::FromData(x) * SE3<T>::exp(d)).WriteData(x_plus_delta);
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    const Eigen::Matrix<T, 6, 1> d = (SE3<T>::FromData(x).inverse() * SE3<T>::FromData(y)).log();
    for (int i = 0; i < 6; ++i) y_minus_x[i] = d[i];
    return true;
  }
};

using AutoDiffSO3Manifold = ceres::AutoDiffManifold<SO3PlusMinus, 4, 3>;
using AutoDiffSE3Manifold = ceres::AutoDiffManifold<SE3PlusMinus, 7, 6>;

namespace lie_internal {

// SO3 PlusJacobian (4 x 3, row-major) at x = [x, y, z, w], see header comment.
// x need not be unit: Plus normalises it first, so the Jacobian is the one at
// q = x / |x| (the factor 1/|x| of the normalisation cancels in the unit output).
inline void So3PlusJacobian(const double* x, double* J) {
  const Eigen::Vector4d q = Eigen::Map<const Eigen::Vector4d>(x).normalized();
  Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> Jm(J);
  const Eigen::Vector3d v = q.head<3>();
  Jm.topRows<3>() = 0.5 * (q[3] * Eigen::Matrix3d::Identity() + SO3d::hat(v));
  Jm.row(3) = -0.5 * v.transpose();
}

// SO3 MinusJacobian (3 x 4, row-major) at x = [x, y, z, w], see header comment.
// x need not be unit: Minus normalises y, whose derivative at y = x is
// (I - q q^T) / |x| with q = x / |x|; the formula above annihilates q, so the
// Jacobian is the formula at q divided by |x|.
inline void So3MinusJacobian(const double* x, double* J) {
  const Eigen::Map<const Eigen::Vector4d> xm(x);
  const double s = xm.norm();
  const Eigen::Vector4d q = xm / s;
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Jm(J);
  const Eigen::Vector3d v = q.head<3>();
  Jm.leftCols<3>() = (2.0 / s) * (q[3] * Eigen::Matrix3d::Identity() - SO3d::hat(v));
  Jm.col(3) = (-2.0 / s) * v;
}

}  // namespace lie_internal

class SO3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    return SO3PlusMinus().Plus(x, delta, x_plus_delta);
  }
  // Row-major 4 x 3.
  bool PlusJacobian(const double* x, double* jacobian) const override {
    lie_internal::So3PlusJacobian(x, jacobian);
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    return SO3PlusMinus().Minus(y, x, y_minus_x);
  }
  // Row-major 3 x 4.
  bool MinusJacobian(const double* x, double* jacobian) const override {
    lie_internal::So3MinusJacobian(x, jacobian);
    return true;
  }
};

class SE3Manifold final : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 7; }
  int TangentSize() const override { return 6; }

  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override {
    return SE3PlusMinus().Plus(x, delta, x_plus_delta);
  }
  // Row-major 7 x 6: rows [q (4); t (3)], columns [upsilon (3); omega (3)].
  bool PlusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    double jq[12];
    lie_internal::So3PlusJacobian(x, jq);
    J.block<4, 3>(0, 3) = Eigen::Map<const Eigen::Matrix<double, 4, 3, Eigen::RowMajor>>(jq);
    J.block<3, 3>(4, 0) = SO3d::FromData(x).matrix();
    return true;
  }
  bool Minus(const double* y, const double* x, double* y_minus_x) const override {
    return SE3PlusMinus().Minus(y, x, y_minus_x);
  }
  // Row-major 6 x 7: rows [upsilon (3); omega (3)], columns [q (4); t (3)].
  bool MinusJacobian(const double* x, double* jacobian) const override {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
    J.setZero();
    double jq[12];
    lie_internal::So3MinusJacobian(x, jq);
    J.block<3, 4>(3, 0) = Eigen::Map<const Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(jq);
    J.block<3, 3>(0, 4) = SO3d::FromData(x).matrix().transpose();
    return true;
  }
};

}  // namespace pt

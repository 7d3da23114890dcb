// pt::SE3<T>: rigid transforms, own Sophus-style code (no Sophus, no GTSAM).
//
// T_A_B = (R_A_B, t_A_B) maps points of frame B into frame A:
//   p_A = T_A_B * p_B = R_A_B p_B + t_A_B,   T_A_C = T_A_B * T_B_C.
//
// Storage: an SO3<T> (unit quaternion, Eigen order [x, y, z, w]) and a
// translation Vec3. Flat parameter layout (FromData / WriteData / params(),
// also the ambient layout of pt::SE3Manifold): [qx, qy, qz, qw, tx, ty, tz].
// The two members are not guaranteed contiguous, so there is no data() pointer;
// use FromData / WriteData for flat arrays.
//
// Tangent (Sophus order): xi = [upsilon; omega], upsilon (translational part,
// units of t), omega (rotation vector, rad).
//   hat(xi) = [[hat(omega), upsilon], [0, 0]] (4x4),
//   exp(xi) = (SO3::exp(omega), V(omega) upsilon),
//   log(T)  = [V^-1(omega) t; omega], omega = log(R), |omega| in [0, pi],
// with V(omega) = SO3 left Jacobian Jl(omega) and V^-1 = Jl^-1(omega) (their
// closed forms and small-angle Taylor branches are documented in so3.h).
// Adjoint for this ordering: T exp(xi) T^-1 = exp(Adj(T) xi),
//   Adj(T) = [[R, hat(t) R], [0, R]].
#pragma once

#include <Eigen/Core>

#include "lie/so3.h"

namespace pt {

template <typename T>
class SE3 {
 public:
  using Scalar = T;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Vec6 = Eigen::Matrix<T, 6, 1>;
  using Vec7 = Eigen::Matrix<T, 7, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Mat4 = Eigen::Matrix<T, 4, 4>;
  using Mat6 = Eigen::Matrix<T, 6, 6>;
  using Quat = Eigen::Quaternion<T>;
  static constexpr int DoF = 6;
  static constexpr int num_parameters = 7;  // [qx, qy, qz, qw, tx, ty, tz]

  // Identity.
  SE3() : so3_(), t_(Vec3::Zero()) {}
  SE3(const SO3<T>& R, const Vec3& t) : so3_(R), t_(t) {}
  // Quaternion of any non-zero norm (normalised).
  SE3(const Quat& q, const Vec3& t) : so3_(q), t_(t) {}
  // Rotation matrix (re-orthonormalised, SO3::FromMatrix).
  SE3(const Mat3& R, const Vec3& t) : so3_(SO3<T>::FromMatrix(R)), t_(t) {}

  // From a 4x4 homogeneous matrix; the upper-left 3x3 block is re-orthonormalised.
  static SE3 FromMatrix(const Mat4& M) {
    return SE3(SO3<T>::FromMatrix(M.template topLeftCorner<3, 3>()),
               Vec3(M.template topRightCorner<3, 1>()));
  }

  // From 7 values [qx, qy, qz, qw, tx, ty, tz] (quaternion normalised).
  static SE3 FromData(const T* p) { return SE3(SO3<T>::FromData(p), Vec3(p[4], p[5], p[6])); }
  // Writes [qx, qy, qz, qw, tx, ty, tz] to out[0..6].
  void WriteData(T* out) const {
    for (int i = 0; i < 4; ++i) out[i] = so3_.data()[i];
    for (int i = 0; i < 3; ++i) out[4 + i] = t_[i];
  }
  Vec7 params() const {
    Vec7 p;
    WriteData(p.data());
    return p;
  }

  // exp(xi), xi = [upsilon; omega]: R = SO3::exp(omega), t = V(omega) upsilon,
  //   V(omega) = I + (1 - cos theta)/theta^2 W + (theta - sin theta)/theta^3 W^2
  // (= SO3::leftJacobian(omega), with its Taylor branch at small theta).
  static SE3 exp(const Vec6& xi) {
    const Vec3 upsilon = xi.template head<3>();
    const Vec3 omega = xi.template tail<3>();
    return SE3(SO3<T>::exp(omega), SO3<T>::leftJacobian(omega) * upsilon);
  }

  // log(T) = [V^-1(omega) t; omega], omega = so3().log(),
  //   V^-1(omega) = I - 1/2 W + (1/theta^2 - (1 + cos theta)/(2 theta sin theta)) W^2
  // (= SO3::leftJacobianInverse(omega); finite for theta in [0, pi]).
  Vec6 log() const {
    const Vec3 omega = so3_.log();
    Vec6 xi;
    xi.template head<3>() = SO3<T>::leftJacobianInverse(omega) * t_;
    xi.template tail<3>() = omega;
    return xi;
  }

  // hat(xi) = [[hat(omega), upsilon], [0, 0]].
  static Mat4 hat(const Vec6& xi) {
    Mat4 M = Mat4::Zero();
    M.template topLeftCorner<3, 3>() = SO3<T>::hat(xi.template tail<3>());
    M.template topRightCorner<3, 1>() = xi.template head<3>();
    return M;
  }
  // vee: inverse of hat (reads the skew block below its diagonal and the last column).
  static Vec6 vee(const Mat4& M) {
    Vec6 xi;
    xi.template head<3>() = M.template topRightCorner<3, 1>();
    xi.template tail<3>() = SO3<T>::vee(M.template topLeftCorner<3, 3>());
    return xi;
  }

  // T_B_A = T_A_B^-1 = (R^-1, -R^-1 t).
  SE3 inverse() const {
    const SO3<T> Rinv = so3_.inverse();
    return SE3(Rinv, -(Rinv * t_));
  }

  // T_A_C = T_A_B * T_B_C = (R_A_B R_B_C, t_A_B + R_A_B t_B_C).
  SE3 operator*(const SE3& other) const { return SE3(so3_ * other.so3_, t_ + so3_ * other.t_); }
  SE3& operator*=(const SE3& other) {
    *this = *this * other;
    return *this;
  }

  // p_A = T_A_B * p_B = R p_B + t.
  template <typename Derived>
  Vec3 operator*(const Eigen::MatrixBase<Derived>& p) const {
    static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 1,
                  "SE3 acts on 3-vectors");
    return so3_ * p + t_;
  }

  // 4x4 homogeneous matrix [[R, t], [0, 1]] and its top 3x4 block.
  Mat4 matrix() const {
    Mat4 M = Mat4::Identity();
    M.template topLeftCorner<3, 3>() = so3_.matrix();
    M.template topRightCorner<3, 1>() = t_;
    return M;
  }
  Eigen::Matrix<T, 3, 4> matrix3x4() const { return matrix().template topRows<3>(); }

  // Adj(T) = [[R, hat(t) R], [0, R]] for xi = [upsilon; omega].
  Mat6 Adj() const {
    const Mat3 R = so3_.matrix();
    Mat6 A;
    A.template topLeftCorner<3, 3>() = R;
    A.template topRightCorner<3, 3>() = SO3<T>::hat(t_) * R;
    A.template bottomLeftCorner<3, 3>() = Mat3::Zero();
    A.template bottomRightCorner<3, 3>() = R;
    return A;
  }

  template <typename U>
  SE3<U> cast() const {
    return SE3<U>(so3_.template cast<U>(), t_.template cast<U>());
  }

  const SO3<T>& so3() const { return so3_; }
  SO3<T>& so3() { return so3_; }
  const Vec3& translation() const { return t_; }
  Vec3& translation() { return t_; }
  Mat3 rotationMatrix() const { return so3_.matrix(); }
  const Quat& unit_quaternion() const { return so3_.unit_quaternion(); }

 private:
  SO3<T> so3_;
  Vec3 t_;
};

using SE3d = SE3<double>;
using SE3f = SE3<float>;

}  // namespace pt

// pt::SO3<T>: the rotation group, own Sophus-style code (no Sophus, no GTSAM).
//
// Storage: one unit Eigen::Quaternion<T>, coefficients in Eigen's memory order
// [x, y, z, w] (data() points at x). q and -q are the same rotation.
//
// Tangent: omega in R^3 (rad), rotation vector, axis * angle.
//   hat(omega) = [omega]_x (skew matrix), vee(hat(omega)) = omega.
//   exp(omega) = rotation by |omega| rad about omega / |omega|.
//   log(R) returns omega with |omega| in [0, pi] (for an angle of exactly pi
//   either of the two axes may come back; both give the same rotation).
//
// Composition and action (frames in names, Sophus style):
//   R_A_C = R_A_B * R_B_C,   p_A = R_A_B * p_B.
//
// Jacobians (right perturbation convention, used throughout pupiltrack):
//   exp(omega + d) ~= exp(omega) * exp(Jr(omega) d)        (Jr = rightJacobian)
//   exp(omega + d) ~= exp(Jl(omega) d) * exp(omega)        (Jl = leftJacobian)
//   log(exp(omega) * exp(d)) ~= omega + Jr^-1(omega) d      (rightJacobianInverse)
//   log(exp(d) * exp(omega)) ~= omega + Jl^-1(omega) d      (leftJacobianInverse)
//   Jl(omega) = Jr(-omega) = Jr(omega)^T,  Jl(omega) = R Jr(omega), R = exp(omega).
//   Adj(R) = R:  R * exp(omega) * R^-1 = exp(R omega).
//
// Every function is templated on the scalar T (double, float, ceres::Jet).
// Near the singular point angle = 0 each function branches to a Taylor
// series in theta^2 (written out next to the code) so that Jets keep exact,
// finite derivatives at 0. The branch is taken when theta^2 < sqrt(eps) of
// the underlying real type (double: theta < 1.2e-4 rad, float: theta <
// 1.9e-2 rad); the first neglected Taylor term is then below eps.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "ceres/jet.h"

namespace pt {

namespace lie_internal {

// Underlying real type of a scalar: double for double and ceres::Jet<double, N>.
template <typename T>
struct RealOf {
  using type = T;
};
template <typename T, int N>
struct RealOf<ceres::Jet<T, N>> {
  using type = typename RealOf<T>::type;
};
template <typename T>
using Real = typename RealOf<T>::type;

// Plain value of a scalar (the .a part of a Jet), for decisions and messages.
inline double ValueOf(double v) { return v; }
inline double ValueOf(float v) { return static_cast<double>(v); }
template <typename T, int N>
double ValueOf(const ceres::Jet<T, N>& v) {
  return ValueOf(v.a);
}

// theta^2 below which the small-angle Taylor branches are used (see header).
template <typename T>
Real<T> SmallAngleSq() {
  return std::sqrt(std::numeric_limits<Real<T>>::epsilon());
}

// Relative deviation of |q|^2 from 1 beyond which products are renormalised.
template <typename T>
Real<T> NormTolerance() {
  return Real<T>(16) * std::numeric_limits<Real<T>>::epsilon();
}

}  // namespace lie_internal

template <typename T>
class SO3 {
 public:
  using Scalar = T;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Quat = Eigen::Quaternion<T>;
  static constexpr int DoF = 3;             // tangent dimension
  static constexpr int num_parameters = 4;  // [x, y, z, w]

  // Identity rotation.
  SO3() : q_(Quat::Identity()) {}

  // From a quaternion of any non-zero norm; it is normalised. A zero or
  // non-finite quaternion is a broken precondition: throws std::invalid_argument.
  explicit SO3(const Quat& q) : q_(q) { NormalizeOrThrow(); }

  // From a rotation matrix (re-orthonormalised, see FromMatrix).
  explicit SO3(const Mat3& R) : SO3(FromMatrix(R)) {}

  // From four coefficients in Eigen storage order [x, y, z, w] (normalised).
  static SO3 FromData(const T* xyzw) { return SO3(Quat(xyzw[3], xyzw[0], xyzw[1], xyzw[2])); }

  // Nearest rotation (polar factor, Frobenius norm) to M, then its quaternion.
  // The polar factor is found with the scaled Newton iteration
  //   X_{k+1} = (g X_k + X_k^-T / g) / 2,  g = (|X_k^-1|_F / |X_k|_F)^(1/2),
  // which converges quadratically and works for Jets. det(M) <= 0 (a
  // reflection or a singular matrix) is a broken precondition: throws.
  static SO3 FromMatrix(const Mat3& M) {
    using std::abs;
    using std::sqrt;
    const T det = M.determinant();
    if (!(lie_internal::ValueOf(det) > 0.0)) {
      throw std::invalid_argument("SO3::FromMatrix: determinant <= 0 (or not finite): " +
                                  std::to_string(lie_internal::ValueOf(det)));
    }
    Mat3 X = M;
    const double tol = 10.0 * std::numeric_limits<lie_internal::Real<T>>::epsilon();
    for (int it = 0; it < 30; ++it) {
      const Mat3 Xinv = X.inverse();
      const T g = sqrt(sqrt(Xinv.squaredNorm() / X.squaredNorm()));
      const Mat3 Xn = T(0.5) * (g * X + Xinv.transpose() / g);
      const double change = lie_internal::ValueOf((Xn - X).norm());
      X = Xn;
      if (change < tol) break;
    }
    return SO3(Quat(X));
  }

  // exp: R^3 -> SO3. With theta = |omega|:
  //   q = [sin(theta/2) / theta * omega, cos(theta/2)].
  // Small theta (theta^2 < SmallAngleSq), series in theta^2:
  //   cos(theta/2)         = 1 - theta^2/8 + theta^4/384 - ...
  //   sin(theta/2) / theta = 1/2 - theta^2/48 + theta^4/3840 - ...
  static SO3 exp(const Vec3& omega) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta_sq = omega.squaredNorm();
    T real, imag_factor;
    if (theta_sq < T(lie_internal::SmallAngleSq<T>())) {
      const T theta_po4 = theta_sq * theta_sq;
      real = T(1) - theta_sq / T(8) + theta_po4 / T(384);
      imag_factor = T(0.5) - theta_sq / T(48) + theta_po4 / T(3840);
    } else {
      const T theta = sqrt(theta_sq);
      const T half = T(0.5) * theta;
      real = cos(half);
      imag_factor = sin(half) / theta;
    }
    SO3 out;
    out.q_ = Quat(real, imag_factor * omega.x(), imag_factor * omega.y(), imag_factor * omega.z());
    return out;
  }

  // log: SO3 -> R^3, |omega| in [0, pi]. The quaternion is first taken with
  // w >= 0 (q ~ -q), n = |q.vec|, theta = 2 atan2(n, w) in [0, pi] (atan2 is
  // well conditioned at w = 0, i.e. theta = pi), omega = theta / n * q.vec.
  // Small n (n^2 < SmallAngleSq), with r = n^2 / w^2:
  //   2 atan(n / w) / n = (2 / w) (1 - r/3 + r^2/5 - r^3/7 + ...)
  Vec3 log() const {
    T theta;
    return logAndTheta(&theta);
  }

  // As log(), also returns theta = |omega| in [0, pi].
  Vec3 logAndTheta(T* theta_out) const {
    using std::atan2;
    using std::sqrt;
    T w = q_.w();
    Vec3 v = q_.vec();
    if (w < T(0)) {
      w = -w;
      v = -v;
    }
    const T n_sq = v.squaredNorm();
    T factor;  // theta / n
    if (n_sq < T(lie_internal::SmallAngleSq<T>())) {
      const T r = n_sq / (w * w);
      factor = (T(2) / w) * (T(1) - r / T(3) + r * r / T(5));
      // |omega| = factor * n. |omega| itself has no derivative at 0, so at
      // exactly 0 it is returned as a constant 0 (sqrt would give Jets NaN).
      *theta_out = (n_sq > T(0)) ? T(factor * sqrt(n_sq)) : T(0);
    } else {
      const T n = sqrt(n_sq);
      *theta_out = T(2) * atan2(n, w);
      factor = *theta_out / n;
    }
    return factor * v;
  }

  // hat: R^3 -> so(3), hat(v) w = v x w.
  static Mat3 hat(const Vec3& v) {
    Mat3 W;
    W << T(0), -v.z(), v.y(),  //
        v.z(), T(0), -v.x(),   //
        -v.y(), v.x(), T(0);
    return W;
  }

  // vee: so(3) -> R^3, inverse of hat. Reads the entries below the diagonal
  // (M(2,1), M(0,2), M(1,0)); M is assumed skew.
  static Vec3 vee(const Mat3& M) { return Vec3(M(2, 1), M(0, 2), M(1, 0)); }

  // Right Jacobian, theta = |w|, W = hat(w):
  //   Jr(w) = I - (1 - cos theta)/theta^2 W + (theta - sin theta)/theta^3 W^2.
  // (1 - cos theta) is evaluated as 2 sin^2(theta/2) (no cancellation).
  // Small theta:
  //   (1 - cos theta)/theta^2       = 1/2 - theta^2/24 + theta^4/720 - ...
  //   (theta - sin theta)/theta^3   = 1/6 - theta^2/120 + theta^4/5040 - ...
  static Mat3 rightJacobian(const Vec3& w) { return JacobianImpl(w, T(-1)); }

  // Left Jacobian Jl(w) = Jr(-w) = I + (1 - cos)/theta^2 W + (theta - sin)/theta^3 W^2.
  // This is also the V matrix of SE3::exp.
  static Mat3 leftJacobian(const Vec3& w) { return JacobianImpl(w, T(1)); }

  // Inverse right Jacobian:
  //   Jr^-1(w) = I + 1/2 W + c(theta) W^2,
  //   c(theta) = 1/theta^2 - (1 + cos theta) / (2 theta sin theta)
  //            = 1/theta^2 - cot(theta/2) / (2 theta),
  // evaluated as 1/theta^2 - cos(theta/2) / (2 theta sin(theta/2)), which stays
  // finite up to theta = pi and beyond (singular only at theta = 2 pi).
  // Small theta:
  //   c(theta) = 1/12 + theta^2/720 + theta^4/30240 + ...
  static Mat3 rightJacobianInverse(const Vec3& w) { return JacobianInverseImpl(w, T(-1)); }

  // Inverse left Jacobian Jl^-1(w) = Jr^-1(-w) = I - 1/2 W + c(theta) W^2.
  static Mat3 leftJacobianInverse(const Vec3& w) { return JacobianInverseImpl(w, T(1)); }

  SO3 inverse() const {
    SO3 out;
    out.q_ = q_.conjugate();
    return out;
  }

  // R_A_C = R_A_B * R_B_C. The product is renormalised when |q|^2 drifts from 1
  // by more than a few eps (long chains of products, e.g. preintegration).
  SO3 operator*(const SO3& other) const {
    SO3 out;
    out.q_ = q_ * other.q_;
    const T sq = out.q_.squaredNorm();
    if (lie_internal::ValueOf(sq - T(1)) > lie_internal::NormTolerance<T>() ||
        lie_internal::ValueOf(T(1) - sq) > lie_internal::NormTolerance<T>()) {
      out.q_.normalize();
    }
    return out;
  }
  SO3& operator*=(const SO3& other) {
    *this = *this * other;
    return *this;
  }

  // p_A = R_A_B * p_B.
  template <typename Derived>
  Vec3 operator*(const Eigen::MatrixBase<Derived>& p) const {
    static_assert(Derived::RowsAtCompileTime == 3 && Derived::ColsAtCompileTime == 1,
                  "SO3 acts on 3-vectors");
    const Vec3 pt = p.template cast<T>();
    // Rodrigues in quaternion form: p + 2 w (v x p) + 2 v x (v x p).
    const Vec3 uv = T(2) * q_.vec().cross(pt);
    return pt + q_.w() * uv + q_.vec().cross(uv);
  }

  Mat3 matrix() const { return q_.toRotationMatrix(); }
  const Quat& unit_quaternion() const { return q_; }

  // Adjoint on the tangent: R exp(w) R^-1 = exp(Adj() w), Adj() = R.
  Mat3 Adj() const { return matrix(); }

  template <typename U>
  SO3<U> cast() const {
    return SO3<U>::FromData(q_.coeffs().template cast<U>().eval().data());
  }

  // Coefficients [x, y, z, w] (Eigen storage). Writing through data() must
  // keep the quaternion unit (call normalize() otherwise).
  T* data() { return q_.coeffs().data(); }
  const T* data() const { return q_.coeffs().data(); }

  void normalize() { NormalizeOrThrow(); }

 private:
  void NormalizeOrThrow() {
    const double n = lie_internal::ValueOf(q_.squaredNorm());
    if (!(n > 0.0) || !std::isfinite(n)) {
      throw std::invalid_argument("SO3: quaternion of zero or non-finite norm");
    }
    q_.normalize();
  }

  // I + sign * a W + b W^2 with a = (1 - cos)/theta^2, b = (theta - sin)/theta^3.
  static Mat3 JacobianImpl(const Vec3& w, const T& sign) {
    using std::sin;
    using std::sqrt;
    const T theta_sq = w.squaredNorm();
    T a, b;
    if (theta_sq < T(lie_internal::SmallAngleSq<T>())) {
      const T theta_po4 = theta_sq * theta_sq;
      a = T(0.5) - theta_sq / T(24) + theta_po4 / T(720);
      b = T(1) / T(6) - theta_sq / T(120) + theta_po4 / T(5040);
    } else {
      const T theta = sqrt(theta_sq);
      const T s_half = sin(T(0.5) * theta);
      a = T(2) * s_half * s_half / theta_sq;
      b = (theta - sin(theta)) / (theta_sq * theta);
    }
    const Mat3 W = hat(w);
    return Mat3::Identity() + (sign * a) * W + b * (W * W);
  }

  // I - sign * 1/2 W + c W^2, c as documented at rightJacobianInverse.
  static Mat3 JacobianInverseImpl(const Vec3& w, const T& sign) {
    using std::cos;
    using std::sin;
    using std::sqrt;
    const T theta_sq = w.squaredNorm();
    T c;
    if (theta_sq < T(lie_internal::SmallAngleSq<T>())) {
      c = T(1) / T(12) + theta_sq / T(720) + theta_sq * theta_sq / T(30240);
    } else {
      const T theta = sqrt(theta_sq);
      const T half = T(0.5) * theta;
      c = T(1) / theta_sq - cos(half) / (T(2) * theta * sin(half));
    }
    const Mat3 W = hat(w);
    return Mat3::Identity() - (sign * T(0.5)) * W + c * (W * W);
  }

  Quat q_;
};

using SO3d = SO3<double>;
using SO3f = SO3<float>;

}  // namespace pt

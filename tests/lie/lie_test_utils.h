// Shared helpers for the lie/ tests: seeded random samples, numeric
// differentiation and scalar-dependent tolerances.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <limits>
#include <random>

namespace pt {
namespace lie_test {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTrials = 1000;

// Machine epsilon of the test scalar; tolerances are written as k * Eps<T>()
// with k counting the rounding steps of the operation checked (plus margin).
template <typename T>
double Eps() {
  return static_cast<double>(std::numeric_limits<T>::epsilon());
}

inline Eigen::Vector3d RandomUnitVector(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = Eigen::Vector3d(n(rng), n(rng), n(rng));
  } while (v.norm() < 1e-6);
  return v.normalized();
}

// Rotation vector with angle uniform in [0, max_angle).
inline Eigen::Vector3d RandomRotationVector(std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(0.0, max_angle);
  return u(rng) * RandomUnitVector(rng);
}

// Uniformly distributed unit quaternion (both hemispheres, w may be < 0).
inline Eigen::Quaterniond RandomQuaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector4d c;
  do {
    c = Eigen::Vector4d(n(rng), n(rng), n(rng), n(rng));
  } while (c.norm() < 1e-6);
  c.normalize();
  return Eigen::Quaterniond(c[3], c[0], c[1], c[2]);
}

inline Eigen::Vector3d RandomPoint(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Eigen::Vector3d(u(rng), u(rng), u(rng));
}

// Central-difference Jacobian of f: R^N -> R^M at x, step h. Error is
// O(h^2 |f'''|) + O(eps |f| / h).
template <int M, int N>
Eigen::Matrix<double, M, N> NumericJacobian(
    const std::function<Eigen::Matrix<double, M, 1>(const Eigen::Matrix<double, N, 1>&)>& f,
    const Eigen::Matrix<double, N, 1>& x, double h) {
  Eigen::Matrix<double, M, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> xp = x, xm = x;
    xp[i] += h;
    xm[i] -= h;
    J.col(i) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

}  // namespace lie_test
}  // namespace pt

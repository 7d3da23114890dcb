// Inertial noise model and bias of the calibrated accel / gyro (body frame B),
// as used by the preintegration (imu/preintegration.h, docs/preintegration.md).
//
// Continuous-time model (Forster et al., T-RO 2017, sec. IV; the usual
// Allan-deviation parameters of a MEMS IMU):
//   accel_meas(t) = f_B(t) + b_a(t) + n_a(t),   n_a white, density sigma_a
//   gyro_meas(t)  = w_B(t) + b_g(t) + n_g(t),   n_g white, density sigma_g
//   d b_a / dt = n_ba (density sigma_ba),  d b_g / dt = n_bg (density sigma_bg)
// "density" = the square root of the two-sided power spectral density, so
// that the time integral of n over T seconds has variance sigma^2 T.
//
// Discretisation (how a density becomes a per-sample variance) is stated where
// it is used: preintegration.h, "Noise".
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pt {

// Per-axis noise densities. Defaults: a MEMS-class IMU (the order of the
// BMI / LSM parts of a lens body).
struct ImuNoiseParams {
  // Accelerometer white noise density, m/s^2/sqrt(Hz).
  Eigen::Vector3d accel_noise_density = Eigen::Vector3d::Constant(2e-3);
  // Gyro white noise density (angle random walk), rad/s/sqrt(Hz).
  Eigen::Vector3d gyro_noise_density = Eigen::Vector3d::Constant(2e-4);
  // Accelerometer bias random walk, m/s^3/sqrt(Hz).
  Eigen::Vector3d accel_bias_random_walk = Eigen::Vector3d::Constant(2e-4);
  // Gyro bias random walk, rad/s^2/sqrt(Hz).
  Eigen::Vector3d gyro_bias_random_walk = Eigen::Vector3d::Constant(2e-5);
  // Extra position variance per second of integration, m^2/s (GTSAM's
  // "integrationCovariance": a fudge for integration error). Default 0.
  double integration_variance = 0.0;

  // All entries finite and >= 0.
  bool Check() const {
    auto ok = [](const Eigen::Vector3d& v) { return v.allFinite() && (v.array() >= 0.0).all(); };
    return ok(accel_noise_density) && ok(gyro_noise_density) && ok(accel_bias_random_walk) &&
           ok(gyro_bias_random_walk) && std::isfinite(integration_variance) &&
           integration_variance >= 0.0;
  }
  // Throws std::invalid_argument naming the caller when Check() fails.
  void CheckOrThrow(const char* where) const {
    if (!Check()) throw std::invalid_argument(std::string(where) + ": invalid ImuNoiseParams");
  }
};

// Accelerometer and gyro biases, B frame (m/s^2, rad/s). The measurement is
// corrected as (accel - accel_bias, gyro - gyro_bias). Where the two appear in
// one 6-vector the order is [accel; gyro] (GTSAM's order too).
struct ImuBias {
  Eigen::Vector3d accel = Eigen::Vector3d::Zero();
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();

  Eigen::Matrix<double, 6, 1> Stacked() const {
    Eigen::Matrix<double, 6, 1> b;
    b << accel, gyro;
    return b;
  }
};

// Covariance of the bias change over dt_s seconds under the random walk,
// order [b_a; b_g]: diag(sigma_ba^2 dt, sigma_bg^2 dt). Units (m/s^2)^2 and
// (rad/s)^2. This is the covariance of the bias residual b_j - b_i between two
// frames (Forster eq. 48). dt_s < 0 is a broken precondition (throws).
inline Eigen::Matrix<double, 6, 6> BiasRandomWalkCovariance(const ImuNoiseParams& noise,
                                                            double dt_s) {
  if (!(dt_s >= 0.0)) throw std::invalid_argument("BiasRandomWalkCovariance: dt < 0");
  Eigen::Matrix<double, 6, 1> d;
  d << noise.accel_bias_random_walk.array().square() * dt_s,
      noise.gyro_bias_random_walk.array().square() * dt_s;
  return d.asDiagonal();
}

}  // namespace pt

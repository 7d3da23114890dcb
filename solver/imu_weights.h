// IMU noise weights from the residuals: variance component estimation (VCE)
// of two variance factors, lambda_a for the accelerometer noise and lambda_g
// for the gyro noise (issue 5 sections 2 and 4; docs/solver.md "IMU noise off
// by 3x").
//
// Model. The solve assumes the noise densities of a MEMS class
// (imu/imu_noise.h). The true densities are taken as sqrt(lambda) times the
// assumed ones, one factor per sensor, white noise and bias random walk alike:
//   sigma_a, sigma_ba -> sqrt(lambda_a) sigma_a, sqrt(lambda_a) sigma_ba
//   sigma_g, sigma_bg -> sqrt(lambda_g) sigma_g, sqrt(lambda_g) sigma_bg
// The preintegrated covariance of a window (imu/preintegration.h) and the
// bias random-walk covariance are linear in these variances, so the
// covariance of every inertial residual block is
//   Sigma = V_a + V_g,   V_a = lambda_a V_a1,  V_g = lambda_g V_g1,
// V_a1 (V_g1) the covariance propagated from the accelerometer (gyro) noise
// alone at the assumed densities (the gyro noise reaches the velocity and
// position rows through the rotation, so the two are not separate rows).
// (The position "integration_variance" fudge, default 0, is in neither.)
//
// Estimate (Foerstner 1979, "Ein Verfahren zur Schaetzung von Varianz- und
// Kovarianzkomponenten", AVN 86; Koch 1999, "Parameter Estimation and
// Hypothesis Testing in Linear Models", sec. 3.6.3, the iterated estimate
// that is the locally best invariant one, and also the REML one): at the
// least-squares solution with W = Sigma^-1, residuals r, Jacobian J and
// parameter covariance Sigma_x = (J^T W J)^-1 over every residual (vision
// included; landmarks eliminated),
//   lambda_k <- lambda_k * (r^T W V_k W r) / tr(W V_k W Q_rr),
//   Q_rr = Sigma - J Sigma_x J^T  (covariance of the residuals),
// summed over the inertial blocks. In the whitened terms of the Ceres cost,
// e = L r, J_w = L J with L^T L = W (SqrtInformation), and M_k = L V_k L^T
// (so M_a + M_g = I):
//   num_k = e^T M_k e,   den_k = tr(M_k) - tr(M_k J_w Sigma_x J_w^T).
// With a single component (M = I) this is the "redundancy number" form
// lambda <- lambda * e^T e / (n - tr(J_w Sigma_x J_w^T)) = chi2 / redundancy.
// The estimate is iterated: re-solve with the noise scaled by the new factors,
// estimate again, until the factors change by less than a tolerance.
//
// Spread: den_k is the redundancy of component k (the part of the inertial
// rows not absorbed by the velocities, biases and poses); num_k / lambda_k
// is then ~ chi2 with den_k degrees of freedom, so the relative standard
// deviation of lambda_k is ~ sqrt(2 / den_k) (reported as rel_sigma).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ceres/ceres.h"
#include "imu/imu_noise.h"

namespace pt {

// Variance factors (true variance / assumed variance) of the IMU noise.
struct ImuNoiseScale {
  double accel = 1.0, gyro = 1.0;
};

// The assumed noise with the variances scaled: accelerometer density and
// bias random walk times sqrt(accel), gyro ones times sqrt(gyro);
// integration_variance unchanged.
ImuNoiseParams ScaledImuNoise(const ImuNoiseParams& noise, const ImuNoiseScale& scale);

// The noise of one sensor only (the other's white noise and random walk
// zero): the V_a1 / V_g1 split of the covariances above.
ImuNoiseParams AccelOnlyNoise(const ImuNoiseParams& noise);
ImuNoiseParams GyroOnlyNoise(const ImuNoiseParams& noise);

// One inertial residual block for the estimate: its Ceres id, the covariance
// it was weighted with (Sigma, whitened by SqrtInformation in the cost) and
// the accelerometer part V_a of it (at the same factors; V_g = Sigma - V_a
// up to the integration variance, passed as well).
struct VceBlock {
  ceres::ResidualBlockId id = nullptr;
  Eigen::MatrixXd sigma;            // n x n
  Eigen::MatrixXd v_accel, v_gyro;  // n x n
};

// Sums of the estimate over the blocks.
struct VceSums {
  double num_accel = 0, den_accel = 0;
  double num_gyro = 0, den_gyro = 0;
  int blocks = 0, rows = 0;
};

// The terms of one block (the formula in the header comment):
//   num = e^T M e,  den = tr(M) - tr(M J Sx J^T),
// e (n) the whitened residual, J (n x m) its whitened Jacobian over the m
// tangent columns it touches, Sx (m x m) their covariance, M (n x n) the
// whitened component covariance L V L^T.
template <typename T>
void VarianceComponentTerms(const Eigen::Matrix<T, Eigen::Dynamic, 1>& e,
                            const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& J,
                            const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& Sx,
                            const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>& M, T* num,
                            T* den) {
  *num = e.dot(M * e);
  const Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic> P = J * Sx * J.transpose();
  *den = M.trace() - (M * P).trace();
}

// Evaluates the blocks at the problem's current state (whitened residuals and
// tangent Jacobians over `others`, no loss: the inertial blocks have none)
// and sums the terms; cov(a, b) is the marginal covariance of `others`
// (tangent space, landmarks eliminated; offset[b] the first index of block b),
// read only on the pairs of unknowns one block couples (the pattern of the
// selected inverse, MarginalCovarianceResult::InverseAt). Throws
// std::runtime_error when the evaluation fails or cov has no entry.
using CovarianceEntry = std::function<std::optional<double>(int, int)>;
VceSums AccumulateVarianceComponents(ceres::Problem* problem, const std::vector<double*>& others,
                                     const std::map<const double*, int>& offset,
                                     const CovarianceEntry& cov,
                                     const std::vector<VceBlock>& blocks);

struct VceUpdate {
  ImuNoiseScale scale;      // new factors (clamped)
  ImuNoiseScale rel_sigma;  // ~ sqrt(2 / redundancy) of each
  double redundancy_accel = 0, redundancy_gyro = 0;
  bool clamped = false;
  bool ok = false;  // false: a redundancy <= 1 (current factors kept)
};

// lambda_k <- lambda_k num_k / den_k, clamped to [lo, hi].
VceUpdate UpdateVarianceFactors(const ImuNoiseScale& current, const VceSums& sums, double lo,
                                double hi);

// "accel 1.02 (+-0.05), gyro 0.98 (+-0.04), redundancy 210 / 130"
std::string DescribeVceUpdate(const VceUpdate& u);

}  // namespace pt

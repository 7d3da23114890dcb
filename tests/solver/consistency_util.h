// Consistency of a solve with its reported uncertainty, for the solver tests
// (issue 12: statistical gates with a stated false-alarm rate, never one
// component at 3 sigma).
//
// The joint error of [td; first-frame b_a; b_g] against the generator's
// truth, normalised by the solve's joint covariance (SolveResult::
// td_bias_cov): NEES = e^T C^-1 e, chi-square with 7 degrees of freedom when
// the reported covariance is right. One solve passes below its 99.9 %
// quantile (false alarm 0.1 %); a set of n independent solves passes when the
// sum lies within the two-sided 99.9 % interval of chi-square(7 n).
// Scalars: |e| / sigma <= 3.29 (two-sided 0.1 %); a 2-D error magnitude
// against sqrt(trace): <= 3.29 sqrt(trace) (at most 0.1 % for any shape).
#pragma once

#include <Eigen/Cholesky>
#include <cmath>
#include <nlohmann/json.hpp>

#include "solver/solve.h"

namespace pt {

constexpr double kChi2Dof7Q999 = 24.3219;  // chi-square(7) 99.9 % quantile
constexpr double kZ999 = 3.2905;           // standard normal, two-sided 0.1 %

// Two-sided (1 - alpha) interval of chi-square(k), Wilson-Hilferty
// (relative error < 1 % for k >= 7 at these tails); z = the normal quantile.
inline std::pair<double, double> Chi2Interval(int k, double z = kZ999) {
  const double a = 2.0 / (9.0 * k);
  return {k * std::pow(1 - a - z * std::sqrt(a), 3), k * std::pow(1 - a + z * std::sqrt(a), 3)};
}

// The error vector [td; b_a; b_g] of solve r against truth/params.json.
inline Eigen::Matrix<double, 7, 1> TdBiasError(const SolveResult& r, const nlohmann::json& params) {
  Eigen::Matrix<double, 7, 1> e;
  e[0] = r.state.td_s - params["time_offset_td_s"].get<double>();
  const auto ba = params["imu"]["accel"]["bias_initial"];
  const auto bg = params["imu"]["gyro"]["bias_initial"];
  for (int i = 0; i < 3; ++i) {
    e[1 + i] = r.state.bias[0][i] - ba[i].get<double>();
    e[4 + i] = r.state.bias[0][3 + i] - bg[i].get<double>();
  }
  return e;
}

// NEES of TdBiasError; infinity when the covariance is not positive definite.
inline double TdBiasNees(const SolveResult& r, const nlohmann::json& params) {
  const Eigen::Matrix<double, 7, 1> e = TdBiasError(r, params);
  const Eigen::LLT<Eigen::Matrix<double, 7, 7>> llt(r.uncertainty.td_bias_cov);
  if (llt.info() != Eigen::Success) return INFINITY;
  return e.dot(llt.solve(e));
}

}  // namespace pt

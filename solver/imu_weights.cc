#include "solver/imu_weights.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace pt {

ImuNoiseParams ScaledImuNoise(const ImuNoiseParams& noise, const ImuNoiseScale& scale) {
  ImuNoiseParams n = noise;
  const double sa = std::sqrt(scale.accel), sg = std::sqrt(scale.gyro);
  n.accel_noise_density *= sa;
  n.accel_bias_random_walk *= sa;
  n.gyro_noise_density *= sg;
  n.gyro_bias_random_walk *= sg;
  return n;
}

// One sensor's noise: the other's variance factor zero (ScaledImuNoise), and
// no integration variance (it belongs to neither sensor).
static ImuNoiseParams OneSensorNoise(const ImuNoiseParams& noise, const ImuNoiseScale& scale) {
  ImuNoiseParams n = ScaledImuNoise(noise, scale);
  n.integration_variance = 0.0;
  return n;
}

ImuNoiseParams AccelOnlyNoise(const ImuNoiseParams& noise) {
  return OneSensorNoise(noise, {1.0, 0.0});
}

ImuNoiseParams GyroOnlyNoise(const ImuNoiseParams& noise) {
  return OneSensorNoise(noise, {0.0, 1.0});
}

VceSums AccumulateVarianceComponents(ceres::Problem* problem, const std::vector<double*>& others,
                                     const std::map<const double*, int>& offset,
                                     const CovarianceEntry& cov,
                                     const std::vector<VceBlock>& blocks) {
  VceSums s;
  if (blocks.empty()) return s;
  ceres::Problem::EvaluateOptions eo;
  eo.parameter_blocks = others;
  eo.apply_loss_function = false;
  eo.num_threads = 1;
  for (const VceBlock& b : blocks) eo.residual_blocks.push_back(b.id);
  double cost = 0;
  std::vector<double> res;
  ceres::CRSMatrix crs;
  if (!problem->Evaluate(eo, &cost, &res, nullptr, &crs)) {
    throw std::runtime_error("IMU noise estimation: residual evaluation failed");
  }
  // Column -> position in cov (cov's columns follow the offsets of `others`).
  std::vector<int> col_to_cov(crs.num_cols, -1);
  {
    int c = 0;
    for (double* b : others) {
      const int m = problem->ParameterBlockTangentSize(b);
      const auto it = offset.find(b);
      for (int i = 0; i < m; ++i, ++c) {
        if (it != offset.end()) col_to_cov[c] = it->second + i;
      }
    }
  }
  int row = 0;
  for (const VceBlock& b : blocks) {
    const int n = int(b.sigma.rows());
    // Whitening of the cost (SqrtInformation): L = C^-1, Sigma = C C^T.
    Eigen::LLT<Eigen::MatrixXd> llt(b.sigma);
    if (llt.info() != Eigen::Success) {
      throw std::runtime_error("IMU noise estimation: block covariance not positive definite");
    }
    const Eigen::MatrixXd L = llt.matrixL().solve(Eigen::MatrixXd::Identity(n, n));
    // The block's tangent columns (union over its rows).
    std::vector<int> cols;
    for (int i = 0; i < n; ++i) {
      for (int k = crs.rows[row + i]; k < crs.rows[row + i + 1]; ++k) cols.push_back(crs.cols[k]);
    }
    std::sort(cols.begin(), cols.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    const int m = int(cols.size());
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(n, m), Sx(m, m);
    Eigen::VectorXd e(n);
    for (int i = 0; i < n; ++i) {
      e[i] = res[row + i];
      for (int k = crs.rows[row + i]; k < crs.rows[row + i + 1]; ++k) {
        const int c = int(std::lower_bound(cols.begin(), cols.end(), crs.cols[k]) - cols.begin());
        J(i, c) = crs.values[k];
      }
    }
    for (int a = 0; a < m; ++a) {
      for (int c = 0; c < m; ++c) {
        const int ga = col_to_cov[cols[a]], gc = col_to_cov[cols[c]];
        const std::optional<double> v = ga < 0 || gc < 0 ? std::nullopt : cov(ga, gc);
        if (!v) throw std::runtime_error("IMU noise estimation: a parameter without covariance");
        Sx(a, c) = *v;
      }
    }
    const Eigen::MatrixXd Ma = L * b.v_accel * L.transpose();
    const Eigen::MatrixXd Mg = L * b.v_gyro * L.transpose();
    double num = 0, den = 0;
    VarianceComponentTerms<double>(e, J, Sx, Ma, &num, &den);
    s.num_accel += num;
    s.den_accel += den;
    VarianceComponentTerms<double>(e, J, Sx, Mg, &num, &den);
    s.num_gyro += num;
    s.den_gyro += den;
    ++s.blocks;
    s.rows += n;
    row += n;
  }
  return s;
}

VceUpdate UpdateVarianceFactors(const ImuNoiseScale& current, const VceSums& sums, double lo,
                                double hi) {
  VceUpdate u;
  u.scale = current;
  u.redundancy_accel = sums.den_accel;
  u.redundancy_gyro = sums.den_gyro;
  if (!(sums.den_accel > 1.0) || !(sums.den_gyro > 1.0)) return u;
  auto upd = [&](double lam, double num, double den) {
    const double x = lam * num / den;
    const double c = std::clamp(x, lo, hi);
    if (c != x) u.clamped = true;
    return c;
  };
  u.scale.accel = upd(current.accel, sums.num_accel, sums.den_accel);
  u.scale.gyro = upd(current.gyro, sums.num_gyro, sums.den_gyro);
  u.rel_sigma.accel = std::sqrt(2.0 / sums.den_accel);
  u.rel_sigma.gyro = std::sqrt(2.0 / sums.den_gyro);
  u.ok = true;
  return u;
}

std::string DescribeVceUpdate(const VceUpdate& u) {
  std::ostringstream m;
  m.precision(3);
  m << "accel " << u.scale.accel << " (+-" << u.rel_sigma.accel * u.scale.accel << "), gyro "
    << u.scale.gyro << " (+-" << u.rel_sigma.gyro * u.scale.gyro << "), redundancy "
    << u.redundancy_accel << " / " << u.redundancy_gyro;
  if (u.clamped) m << " (clamped)";
  if (!u.ok) m << " (too little redundancy: kept)";
  return m.str();
}

}  // namespace pt

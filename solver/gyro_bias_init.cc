#include "solver/gyro_bias_init.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "lie/so3.h"

namespace pt {
namespace {

double MedianOf(std::vector<double> v) {
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

// Appending window k to the composed [a, k): dR <- dR dR_k,
//   J <- dR_k^T J + dR_dbg_k,  Jt <- dR_k^T Jt + dtheta_dtd_k
// (dR Exp(J db) dR_k Exp(J_k db) = dR dR_k Exp(dR_k^T J db) Exp(J_k db), first order).
bool ComposeWindowRotations(const std::vector<PreintegratedImu>& pim,
                            const std::vector<bool>& valid, int a, int b, Eigen::Matrix3d* dR,
                            Eigen::Matrix3d* J_bg, Eigen::Vector3d* J_td, double* dt_s) {
  if (a < 0 || b <= a || b > int(pim.size()) || b > int(valid.size())) return false;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity(), J = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Jt = Eigen::Vector3d::Zero();
  double dt = 0;
  for (int k = a; k < b; ++k) {
    if (!valid[k]) return false;
    const Eigen::Matrix3d Rk = pim[k].dR.matrix();
    J = Rk.transpose() * J + pim[k].dR_dbg;
    Jt = Rk.transpose() * Jt + pim[k].dtheta_dtd;
    R = R * Rk;
    dt += pim[k].dt_s;
  }
  *dR = R;
  *J_bg = J;
  *J_td = Jt;
  *dt_s = dt;
  return true;
}

GyroBiasEstimate EstimateGyroBias(const std::vector<PreintegratedImu>& pim,
                                  const std::vector<bool>& valid,
                                  const std::vector<RelativeRotation>& rel,
                                  const Eigen::Vector3d& b_lin, const GyroBiasOptions& options) {
  GyroBiasEstimate out;
  out.b_g = b_lin;
  struct Row {
    Eigen::Matrix<double, 3, 4> A;
    Eigen::Vector3d y;
    double w;
  };
  std::vector<Row> rows;
  const double q = options.gyro_noise_density * options.gyro_noise_density;
  for (const RelativeRotation& r : rel) {
    Eigen::Matrix3d dR, J;
    Eigen::Vector3d Jt;
    double dt = 0;
    if (!ComposeWindowRotations(pim, valid, r.a, r.b, &dR, &J, &Jt, &dt)) continue;
    Row row;
    row.A.leftCols<3>() = J;
    row.A.col(3) = Jt;
    // e = Log(dR^T R_ab) - J db_g - Jt td: y = Log(dR^T R_ab).
    row.y = SO3d::FromMatrix(dR.transpose() * r.R_ab).log();
    row.w = 1.0 / (r.sigma_rad * r.sigma_rad + q * dt);
    rows.push_back(row);
  }
  const bool with_td = options.td_prior_sigma_s > 0;
  std::vector<bool> use(rows.size(), true);
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Eigen::Matrix4d H;
  for (int round = 0; round < 3; ++round) {
    H.setZero();
    Eigen::Vector4d g = Eigen::Vector4d::Zero();
    int n = 0;
    for (size_t i = 0; i < rows.size(); ++i) {
      if (!use[i]) continue;
      H += rows[i].w * rows[i].A.transpose() * rows[i].A;
      g += rows[i].w * rows[i].A.transpose() * rows[i].y;
      ++n;
    }
    if (n < options.min_pairs) {
      out.why = "only " + std::to_string(n) + " visual relative rotations with IMU windows";
      return out;
    }
    if (with_td) {
      H(3, 3) += 1.0 / (options.td_prior_sigma_s * options.td_prior_sigma_s);
    } else {
      H.row(3).setZero();
      H.col(3).setZero();
      H(3, 3) = 1.0;
      g[3] = 0;
    }
    Eigen::LDLT<Eigen::Matrix4d> ldlt(H);
    if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0)) {
      out.why = "the gyro bias is not determined by the visual rotations (degenerate motion)";
      return out;
    }
    x = ldlt.solve(g);
    if (round == 2) break;
    // Whitened residual norms; reject beyond 3.5 robust sigmas.
    std::vector<double> norms;
    std::vector<double> all(rows.size());
    for (size_t i = 0; i < rows.size(); ++i) {
      all[i] = std::sqrt(rows[i].w) * (rows[i].y - rows[i].A * x).norm();
      if (use[i]) norms.push_back(all[i]);
    }
    const double thr = 3.5 * 1.4826 * std::max(MedianOf(norms), 1e-12);
    for (size_t i = 0; i < rows.size(); ++i) use[i] = all[i] <= thr;
  }
  const Eigen::Matrix4d cov = H.inverse();
  // Scale the covariance by the fit's own residual level (the rows' assumed
  // sigmas are a datasheet guess): s2 = sum w |e|^2 / (3 n - 4).
  double chi2 = 0, sum_e2 = 0;
  int n = 0, rejected = 0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!use[i]) {
      ++rejected;
      continue;
    }
    const Eigen::Vector3d e = rows[i].y - rows[i].A * x;
    chi2 += rows[i].w * e.squaredNorm();
    sum_e2 += e.squaredNorm();
    ++n;
  }
  const double s2 = std::max(1.0, chi2 / std::max(1, 3 * n - 4));
  out.ok = x.allFinite();
  out.b_g = b_lin + x.head<3>();
  out.td_s = with_td ? x[3] : 0.0;
  out.cov = s2 * cov.topLeftCorner<3, 3>();
  out.pairs_used = n;
  out.pairs_rejected = rejected;
  out.rms_rad = n > 0 ? std::sqrt(sum_e2 / n) : 0.0;
  if (!out.ok) out.why = "non-finite solution";
  return out;
}

StaticStretch DetectStaticStretch(const std::vector<bool>& frame_still,
                                  const std::vector<int64_t>& t_ns,
                                  const std::vector<ImuSample>& gyro,
                                  const std::vector<ImuSample>& accel,
                                  const StaticOptions& options) {
  StaticStretch best;
  const int n = int(frame_still.size());
  // Mean and per-axis RMS spread of the samples in [t0, t1].
  auto stats = [](const std::vector<ImuSample>& s, int64_t t0, int64_t t1, Eigen::Vector3d* mean,
                  double* spread) {
    auto lo = std::lower_bound(s.begin(), s.end(), t0,
                               [](const ImuSample& a, int64_t t) { return a.t_ns < t; });
    Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
    int m = 0;
    for (auto it = lo; it != s.end() && it->t_ns <= t1; ++it) {
      sum += it->value;
      sum2 += it->value.cwiseProduct(it->value);
      ++m;
    }
    if (m == 0) return 0;
    *mean = sum / m;
    const Eigen::Vector3d var = (sum2 / m - mean->cwiseProduct(*mean)).cwiseMax(0.0);
    *spread = std::sqrt(var.sum() / 3.0);
    return m;
  };
  int k = 0;
  while (k < n) {
    if (!frame_still[k]) {
      ++k;
      continue;
    }
    int e = k;
    while (e < n && frame_still[e]) ++e;
    // Still intervals k .. e-1: frames k .. e.
    const int last = std::min(e, int(t_ns.size()) - 1);
    const double sec = (t_ns[last] - t_ns[k]) * 1e-9;
    if (sec >= options.min_seconds && sec > best.seconds) {
      StaticStretch s;
      s.first = k;
      s.last = last;
      s.seconds = sec;
      s.gyro_samples = stats(gyro, t_ns[k], t_ns[last], &s.mean_gyro, &s.gyro_std);
      const int na = stats(accel, t_ns[k], t_ns[last], &s.mean_accel, &s.accel_std);
      s.found = s.gyro_samples > 10 && na > 10 && s.gyro_std <= options.gyro_still_std;
      if (s.found) best = s;
    }
    k = e;
  }
  return best;
}

}  // namespace pt

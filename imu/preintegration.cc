// On-manifold IMU preintegration; see imu/preintegration.h and
// docs/preintegration.md for the equations.
#include "imu/preintegration.h"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace pt {

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using Mat93 = Eigen::Matrix<double, 9, 3>;
using Mat63 = Eigen::Matrix<double, 6, 3>;

Matrix3d Hat(const Vector3d& v) { return SO3d::hat(v); }

// Local spacing h_n = (t_{n+1} - t_{n-1}) / 2 of sample n (one-sided at the
// ends of the stream), seconds.
double SampleSpacing(const std::vector<ImuSample>& s, size_t n) {
  const size_t last = s.size() - 1;
  const int64_t lo = s[n == 0 ? 0 : n - 1].t_ns;
  const int64_t hi = s[n == last ? last : n + 1].t_ns;
  const double span = NsToSeconds(hi - lo);
  const int count = (n == 0 ? 0 : 1) + (n == last ? 0 : 1);
  return count > 0 ? span / count : 0.0;
}

// Per-sample noise variance diag(sigma^2) / h_n.
Vector3d SampleVariance(const Vector3d& density, const std::vector<ImuSample>& s, size_t n) {
  const double h = SampleSpacing(s, n);
  return h > 0.0 ? Vector3d(density.array().square() / h) : Vector3d::Zero();
}

void CheckStream(const std::vector<ImuSample>& s, const char* name, int64_t t0, int64_t t1) {
  if (s.empty()) {
    throw std::invalid_argument(std::string("PreintegrateTwoClock: no ") + name + " samples");
  }
  if (s.front().t_ns > t0 || s.back().t_ns < t1) {
    throw std::invalid_argument(std::string("PreintegrateTwoClock: ") + name + " samples [" +
                                std::to_string(s.front().t_ns) + ", " +
                                std::to_string(s.back().t_ns) + "] ns do not bracket [" +
                                std::to_string(t0) + ", " + std::to_string(t1) + "] ns");
  }
}

// Index of the last sample with t <= t (precondition: front().t_ns <= t).
size_t LastAtOrBefore(const std::vector<ImuSample>& s, int64_t t) {
  auto it = std::upper_bound(s.begin(), s.end(), t,
                             [](int64_t v, const ImuSample& x) { return v < x.t_ns; });
  return static_cast<size_t>(it - s.begin()) - 1;
}

// Advance check: samples must be strictly increasing.
void CheckIncreasing(const std::vector<ImuSample>& s, size_t n, const char* name) {
  if (s[n + 1].t_ns <= s[n].t_ns) {
    throw std::invalid_argument(std::string("PreintegrateTwoClock: ") + name +
                                " times not strictly increasing at index " + std::to_string(n + 1) +
                                " (t = " + std::to_string(s[n + 1].t_ns) + " ns)");
  }
}

// Sensitivity of the error to a live sample's noise, gyro (all 9 rows).
struct GyroSlot {
  Mat93 C = Mat93::Zero();
  Vector3d var = Vector3d::Zero();
};
// Accel noise never reaches the rotation: rows [v, p] only.
struct AccelSlot {
  Mat63 C = Mat63::Zero();
  Vector3d var = Vector3d::Zero();
};

// Time-offset derivatives from the bound inputs (file comment of the header).
void FillTimeOffsetDerivatives(PreintegratedImu* out) {
  const Matrix3d R = out->dR.matrix();
  out->dtheta_dtd = out->gyro1 - R.transpose() * out->gyro0;
  out->dv_dtd = R * out->accel1 - out->accel0 - out->gyro0.cross(out->dv);
  out->dp_dtd = out->dv - out->accel0 * out->dt_s - out->gyro0.cross(out->dp);
}

// Linear interpolation of a stream at t (front().t_ns <= t <= back().t_ns).
Vector3d InterpolateAt(const std::vector<ImuSample>& s, int64_t t) {
  const size_t n = LastAtOrBefore(s, t);
  if (n + 1 >= s.size() || s[n].t_ns == t) return s[n].value;
  const double w = double(t - s[n].t_ns) / double(s[n + 1].t_ns - s[n].t_ns);
  return (1.0 - w) * s[n].value + w * s[n + 1].value;
}

}  // namespace

ImuPreintegrator::ImuPreintegrator(const ImuBias& bias_lin, const ImuNoiseParams& noise,
                                   StepScheme scheme)
    : bias_lin_(bias_lin), noise_(noise), scheme_(scheme) {
  noise_.CheckOrThrow("ImuPreintegrator");
  if (!bias_lin.accel.allFinite() || !bias_lin.gyro.allFinite()) {
    throw std::invalid_argument("ImuPreintegrator: non-finite bias");
  }
}

void ImuPreintegrator::Step(const Vector3d& a, const Vector3d& w, double dt, StepLin* lin) {
  Matrix3d E, G1, G2, D1, D2;
  const bool exact = scheme_ == StepScheme::kExact;
  if (exact) {
    ConstantInputFlow<double>(w, a, dt, &E, &G1, &G2, &D1, &D2);
  } else {
    ConstantInputFlow<double>(w, a, dt, &E, &G1, nullptr, nullptr, nullptr);
  }
  const double dt2 = dt * dt;
  const Matrix3d RG1 = dR_ * G1;
  Matrix3d Mv, Mp;
  if (exact) {
    Mv = RG1;
    Mp = dR_ * G2;
    lin->Bv_g.noalias() = (-dt2) * (dR_ * D1);
    lin->Bp_g.noalias() = (-dt2 * dt) * (dR_ * D2);
  } else {
    Mv = dR_;
    Mp = 0.5 * dR_;
    lin->Bv_g.setZero();
    lin->Bp_g.setZero();
  }
  const Vector3d dv_inc = Mv * (a * dt);
  const Vector3d dp_inc = Mp * (a * dt2);
  lin->dt = dt;
  lin->S = -Hat(dv_inc);
  lin->S2 = -Hat(dp_inc);
  lin->Bphi_g = -dt * RG1;
  lin->Bv_a = -dt * Mv;
  lin->Bp_a = -dt2 * Mp;

  // Bias Jacobians, d(error)/d(db) propagated like an error (old values on the right).
  J_pg_ += dt * J_vg_ + lin->S2 * J_phi_g_ + lin->Bp_g;
  J_pa_ += dt * J_va_ + lin->Bp_a;
  J_vg_ += lin->S * J_phi_g_ + lin->Bv_g;
  J_va_ += lin->Bv_a;
  J_phi_g_ += lin->Bphi_g;

  dp_ += dv_ * dt + dp_inc;
  dv_ += dv_inc;
  dR_ = dR_ * E;
  dt_sum_ += dt;
  if (num_steps_ == 0) {
    accel0_ = a;
    gyro0_ = w;
  }
  accel1_ = a;
  gyro1_ = w;
  ++num_steps_;
}

void ImuPreintegrator::PropagateCov(const StepLin& lin) {
  // A = [[I, 0, 0], [S, I, 0], [S2, dt I, I]] on [phi, v, p]; P <- A P A^T.
  // Q = A P (rows), P' = Q A^T (columns); only the lower blocks are formed.
  const double dt = lin.dt;
  const Matrix3d Pff = P_.block<3, 3>(0, 0);
  const Matrix3d Pvf = P_.block<3, 3>(3, 0);
  const Matrix3d Ppf = P_.block<3, 3>(6, 0);
  const Matrix3d Pvv = P_.block<3, 3>(3, 3);
  const Matrix3d Ppv = P_.block<3, 3>(6, 3);
  const Matrix3d Ppp = P_.block<3, 3>(6, 6);
  // Pfv = Pvf^T etc. (P symmetric).
  const Matrix3d Qvf = Pvf + lin.S * Pff;
  const Matrix3d Qvv = Pvv + lin.S * Pvf.transpose();
  const Matrix3d Qpf = Ppf + dt * Pvf + lin.S2 * Pff;
  const Matrix3d Qpv = Ppv + dt * Pvv + lin.S2 * Pvf.transpose();
  const Matrix3d Qpp = Ppp + dt * Ppv.transpose() + lin.S2 * Ppf.transpose();
  const Matrix3d Nvv = Qvv + Qvf * lin.S.transpose();
  const Matrix3d Npv = Qpv + Qpf * lin.S.transpose();
  const Matrix3d Npp = Qpp + dt * Qpv + Qpf * lin.S2.transpose();
  P_.block<3, 3>(3, 0) = Qvf;
  P_.block<3, 3>(0, 3) = Qvf.transpose();
  P_.block<3, 3>(6, 0) = Qpf;
  P_.block<3, 3>(0, 6) = Qpf.transpose();
  P_.block<3, 3>(3, 3) = 0.5 * (Nvv + Nvv.transpose());
  P_.block<3, 3>(6, 3) = Npv;
  P_.block<3, 3>(3, 6) = Npv.transpose();
  P_.block<3, 3>(6, 6) = 0.5 * (Npp + Npp.transpose());
}

void ImuPreintegrator::IntegrateConstant(const Vector3d& accel, const Vector3d& gyro, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("ImuPreintegrator::IntegrateConstant: dt must be > 0");
  }
  StepLin lin;
  Step(accel - bias_lin_.accel, gyro - bias_lin_.gyro, dt_s, &lin);
  PropagateCov(lin);
  // Independent step noise, covariance sigma^2 / dt.
  const Vector3d var_g = noise_.gyro_noise_density.array().square() / dt_s;
  const Vector3d var_a = noise_.accel_noise_density.array().square() / dt_s;
  Mat93 Bg;
  Bg << lin.Bphi_g, lin.Bv_g, lin.Bp_g;
  Mat63 Ba;
  Ba << lin.Bv_a, lin.Bp_a;
  P_.noalias() += (Bg * var_g.asDiagonal()) * Bg.transpose();
  P_.bottomRightCorner<6, 6>().noalias() += (Ba * var_a.asDiagonal()) * Ba.transpose();
  P_.block<3, 3>(6, 6).diagonal().array() += noise_.integration_variance * dt_s;
}

PreintegratedImu ImuPreintegrator::Get() const {
  PreintegratedImu out;
  out.dt_s = dt_sum_;
  out.bias_lin = bias_lin_;
  out.dR = SO3d(Eigen::Quaterniond(dR_));
  out.dv = dv_;
  out.dp = dp_;
  const Matrix3d Rt = dR_.transpose();
  out.dR_dbg = Rt * J_phi_g_;
  out.dv_dba = J_va_;
  out.dv_dbg = J_vg_;
  out.dp_dba = J_pa_;
  out.dp_dbg = J_pg_;
  // theta = dR^T phi: cov = T P T^T, T = diag(dR^T, I, I).
  Matrix9d cov = P_;
  cov.block<3, 9>(0, 0) = Rt * P_.block<3, 9>(0, 0);
  cov.block<9, 3>(0, 0) = cov.block<9, 3>(0, 0) * dR_;
  out.cov = 0.5 * (cov + cov.transpose());
  out.bias_rw_cov = BiasRandomWalkCovariance(noise_, dt_sum_);
  out.accel0 = accel0_;
  out.gyro0 = gyro0_;
  out.accel1 = accel1_;
  out.gyro1 = gyro1_;
  FillTimeOffsetDerivatives(&out);
  out.num_steps = num_steps_;
  return out;
}

PreintegratedImu PreintegrateTwoClockImpl(const std::vector<ImuSample>& accel,
                                          const std::vector<ImuSample>& gyro, int64_t t0_ns,
                                          int64_t t1_ns, const ImuBias& bias_lin,
                                          const ImuNoiseParams& noise, bool compute_covariance) {
  if (t1_ns < t0_ns) {
    throw std::invalid_argument("PreintegrateTwoClock: t1 < t0 (" + std::to_string(t1_ns) + " < " +
                                std::to_string(t0_ns) + " ns)");
  }
  CheckStream(accel, "accel", t0_ns, t1_ns);
  CheckStream(gyro, "gyro", t0_ns, t1_ns);
  ImuPreintegrator pre(bias_lin, noise, StepScheme::kExact);
  size_t ia = LastAtOrBefore(accel, t0_ns);
  size_t ig = LastAtOrBefore(gyro, t0_ns);
  const Vector3d var_density_a = noise.accel_noise_density;
  const Vector3d var_density_g = noise.gyro_noise_density;
  GyroSlot gL, gR;
  AccelSlot aL, aR;
  if (compute_covariance && t1_ns > t0_ns) {
    gL.var = SampleVariance(var_density_g, gyro, ig);
    gR.var = SampleVariance(var_density_g, gyro, ig + 1);
    aL.var = SampleVariance(var_density_a, accel, ia);
    aR.var = SampleVariance(var_density_a, accel, ia + 1);
  }
  auto fold_gyro = [&pre](const GyroSlot& s) {
    const Mat93 Cs = s.C * s.var.asDiagonal();
    pre.P_.noalias() += Cs * s.C.transpose();
  };
  auto fold_accel = [&pre](const AccelSlot& s) {
    const Mat63 Cs = s.C * s.var.asDiagonal();
    pre.P_.bottomRightCorner<6, 6>().noalias() += Cs * s.C.transpose();
  };
  ImuPreintegrator::StepLin lin;
  int64_t tau = t0_ns;
  while (tau < t1_ns) {
    CheckIncreasing(accel, ia, "accel");
    CheckIncreasing(gyro, ig, "gyro");
    const int64_t a_lo = accel[ia].t_ns, a_hi = accel[ia + 1].t_ns;
    const int64_t g_lo = gyro[ig].t_ns, g_hi = gyro[ig + 1].t_ns;
    const int64_t end = std::min(std::min(a_hi, g_hi), t1_ns);
    // Weights of the right samples at the midpoint of the step [tau, end].
    const double wa = 0.5 * double((tau - a_lo) + (end - a_lo)) / double(a_hi - a_lo);
    const double wg = 0.5 * double((tau - g_lo) + (end - g_lo)) / double(g_hi - g_lo);
    const Vector3d a = (1.0 - wa) * accel[ia].value + wa * accel[ia + 1].value - bias_lin.accel;
    const Vector3d w = (1.0 - wg) * gyro[ig].value + wg * gyro[ig + 1].value - bias_lin.gyro;
    const double dt = NsToSeconds(end - tau);
    pre.Step(a, w, dt, &lin);
    if (compute_covariance) {
      pre.PropagateCov(lin);
      // Live gyro samples: C' = A C + weight * B_g.
      for (int k = 0; k < 2; ++k) {
        GyroSlot& s = k == 0 ? gL : gR;
        const double wt = k == 0 ? 1.0 - wg : wg;
        const Matrix3d Cf = s.C.block<3, 3>(0, 0);
        const Matrix3d Cv = s.C.block<3, 3>(3, 0);
        s.C.block<3, 3>(6, 0) += dt * Cv + lin.S2 * Cf + wt * lin.Bp_g;
        s.C.block<3, 3>(3, 0) += lin.S * Cf + wt * lin.Bv_g;
        s.C.block<3, 3>(0, 0) += wt * lin.Bphi_g;
      }
      for (int k = 0; k < 2; ++k) {
        AccelSlot& s = k == 0 ? aL : aR;
        const double wt = k == 0 ? 1.0 - wa : wa;
        s.C.block<3, 3>(3, 0) += dt * s.C.block<3, 3>(0, 0) + wt * lin.Bp_a;
        s.C.block<3, 3>(0, 0) += wt * lin.Bv_a;
      }
      pre.P_.block<3, 3>(6, 6).diagonal().array() += noise.integration_variance * dt;
    }
    tau = end;
    if (tau >= t1_ns) break;
    if (tau == a_hi) {
      if (compute_covariance) {
        fold_accel(aL);
        aL = aR;
        aR.C.setZero();
      }
      ++ia;
      if (compute_covariance) aR.var = SampleVariance(var_density_a, accel, ia + 1);
    }
    if (tau == g_hi) {
      if (compute_covariance) {
        fold_gyro(gL);
        gL = gR;
        gR.C.setZero();
      }
      ++ig;
      if (compute_covariance) gR.var = SampleVariance(var_density_g, gyro, ig + 1);
    }
  }
  if (compute_covariance) {
    fold_gyro(gL);
    fold_gyro(gR);
    fold_accel(aL);
    fold_accel(aR);
  }
  PreintegratedImu out = pre.Get();
  out.t0_ns = t0_ns;
  out.t1_ns = t1_ns;
  out.dt_s = NsToSeconds(t1_ns - t0_ns);
  // Time-offset derivatives from the interpolated inputs AT the bounds (point
  // values, O(h^2) from the true ones; the cell values would be only O(h)).
  out.accel0 = InterpolateAt(accel, t0_ns) - bias_lin.accel;
  out.gyro0 = InterpolateAt(gyro, t0_ns) - bias_lin.gyro;
  out.accel1 = InterpolateAt(accel, t1_ns) - bias_lin.accel;
  out.gyro1 = InterpolateAt(gyro, t1_ns) - bias_lin.gyro;
  FillTimeOffsetDerivatives(&out);
  return out;
}

PreintegratedImu PreintegrateTwoClock(const std::vector<ImuSample>& accel,
                                      const std::vector<ImuSample>& gyro, int64_t t0_ns,
                                      int64_t t1_ns, const ImuBias& bias_lin,
                                      const ImuNoiseParams& noise, bool compute_covariance) {
  return PreintegrateTwoClockImpl(accel, gyro, t0_ns, t1_ns, bias_lin, noise, compute_covariance);
}

bool CoversWindow(const std::vector<ImuSample>& accel, const std::vector<ImuSample>& gyro,
                  int64_t t0_ns, int64_t t1_ns) {
  return !accel.empty() && !gyro.empty() && t1_ns >= t0_ns && accel.front().t_ns <= t0_ns &&
         gyro.front().t_ns <= t0_ns && accel.back().t_ns >= t1_ns && gyro.back().t_ns >= t1_ns;
}

PreintegratedImu ComposePreintegrated(const PreintegratedImu& a, const PreintegratedImu& b) {
  if (a.bias_lin.accel != b.bias_lin.accel || a.bias_lin.gyro != b.bias_lin.gyro) {
    throw std::invalid_argument("ComposePreintegrated: different linearisation biases");
  }
  PreintegratedImu out;
  out.t0_ns = a.t0_ns;
  out.t1_ns = b.t1_ns;
  out.dt_s = a.dt_s + b.dt_s;
  out.bias_lin = a.bias_lin;
  const Matrix3d Ra = a.dR.matrix(), Rb = b.dR.matrix();
  out.dR = a.dR * b.dR;
  out.dv = a.dv + Ra * b.dv;
  out.dp = a.dp + a.dv * b.dt_s + Ra * b.dp;
  // Error of the composite: x = F x_a + G x_b, [theta, v, p]:
  //   F = [[Rb^T, 0, 0], [-Ra [dv_b]x, I, 0], [-Ra [dp_b]x, dt_b I, I]], G = diag(I, Ra, Ra).
  const Matrix3d Fvt = -Ra * Hat(b.dv), Fpt = -Ra * Hat(b.dp);
  out.dR_dbg = Rb.transpose() * a.dR_dbg + b.dR_dbg;
  out.dv_dba = a.dv_dba + Ra * b.dv_dba;
  out.dv_dbg = a.dv_dbg + Fvt * a.dR_dbg + Ra * b.dv_dbg;
  out.dp_dba = a.dp_dba + b.dt_s * a.dv_dba + Ra * b.dp_dba;
  out.dp_dbg = a.dp_dbg + b.dt_s * a.dv_dbg + Fpt * a.dR_dbg + Ra * b.dp_dbg;
  Matrix9d F = Matrix9d::Identity(), G = Matrix9d::Identity();
  F.block<3, 3>(0, 0) = Rb.transpose();
  F.block<3, 3>(3, 0) = Fvt;
  F.block<3, 3>(6, 0) = Fpt;
  F.block<3, 3>(6, 3) = b.dt_s * Matrix3d::Identity();
  G.block<3, 3>(3, 3) = Ra;
  G.block<3, 3>(6, 6) = Ra;
  const Matrix9d cov = F * a.cov * F.transpose() + G * b.cov * G.transpose();
  out.cov = 0.5 * (cov + cov.transpose());
  out.bias_rw_cov = a.bias_rw_cov + b.bias_rw_cov;
  out.accel0 = a.accel0;
  out.gyro0 = a.gyro0;
  out.accel1 = b.accel1;
  out.gyro1 = b.gyro1;
  FillTimeOffsetDerivatives(&out);
  out.num_steps = a.num_steps + b.num_steps;
  return out;
}

}  // namespace pt

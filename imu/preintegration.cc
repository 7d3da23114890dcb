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

// M [x]x without the zeros: row r of the product is M_r x x (as a row).
Matrix3d MulHat(const Matrix3d& M, const Vector3d& x) {
  Matrix3d out;
  for (int r = 0; r < 3; ++r) out.row(r) = M.row(r).transpose().cross(x).transpose();
  return out;
}
// [x]x M: column c is x x M_c.
Matrix3d HatMul(const Vector3d& x, const Matrix3d& M) {
  Matrix3d out;
  for (int c = 0; c < 3; ++c) out.col(c) = x.cross(M.col(c));
  return out;
}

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

// Per-sample noise variance diag(sigma^2) / h_n (sigma2 = density^2).
Vector3d SampleVariance(const Vector3d& sigma2, const std::vector<ImuSample>& s, size_t n) {
  const double h = SampleSpacing(s, n);
  return h > 0.0 ? Vector3d(sigma2 * (1.0 / h)) : Vector3d::Zero();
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

// P(off.., off..) += C diag(var) C^T on the lower triangle only (C: n x 3).
// Written out: Eigen's generic product path for these sizes is slow.
template <int N>
void FoldLower(const Eigen::Matrix<double, N, 3>& C, const Vector3d& var, int off, Matrix9d* P) {
  const Eigen::Matrix<double, N, 3> Cs = C * var.asDiagonal();
  for (int c = 0; c < N; ++c) {
    for (int r = c; r < N; ++r) (*P)(off + r, off + c) += Cs.row(r).dot(C.row(c));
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

// Linear interpolation of a stream at t, s[n].t_ns <= t <= s[n+1].t_ns
// (or n = last and t = its time).
Vector3d InterpolateAt(const std::vector<ImuSample>& s, size_t n, int64_t t) {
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
  // Flow of the step (ConstantInputFlow, written out here with dR folded in
  // so that no general 3x3 product is formed):
  //   Q1 = dR [phi]x, Q2 = Q1 [phi]x,
  //   dR E = dR + f1 Q1 + f2 Q2 (f1 = 1 - theta^2 f3),
  //   dR Gamma1 = dR + f2 Q1 + f3 Q2,  dR Gamma2 = dR/2 + f3 Q1 + f4 Q2,
  //   dR D1 = u1 phi^T + f3 (dR phi) a^T - f2 dR [a]x + f3 (phi.a) dR,
  //           u1 = 2 g2 Q1 a + 2 g3 Q2 a - 2 f3 dR a (and D2 with g3, g4, f3, f4).
  const Vector3d phi = w * dt;
  const double u = phi.squaredNorm();
  double c[6];
  FlowCoefficients(u, c);
  const double f1 = 1.0 - u * c[1];
  const Matrix3d Q1 = MulHat(dR_, phi);
  const Matrix3d Q2 = MulHat(Q1, phi);
  const double dt2 = dt * dt;
  const bool exact = scheme_ == StepScheme::kExact;
  const Matrix3d RG1 = dR_ + c[0] * Q1 + c[1] * Q2;
  Matrix3d Mv, Mp, RD1, RD2;
  if (exact) {
    Mv = RG1;
    Mp = 0.5 * dR_ + c[1] * Q1 + c[2] * Q2;
    const Vector3d q1a = Q1 * a, q2a = Q2 * a, ra = dR_ * a, rphi = dR_ * phi;
    const Matrix3d RKa = MulHat(dR_, a);
    const double pa = phi.dot(a);
    const Vector3d u1 = 2.0 * c[3] * q1a + 2.0 * c[4] * q2a - 2.0 * c[1] * ra;
    const Vector3d u2 = 2.0 * c[4] * q1a + 2.0 * c[5] * q2a - 2.0 * c[2] * ra;
    RD1.noalias() = u1 * phi.transpose() + (c[1] * rphi) * a.transpose();
    RD1 += (c[1] * pa) * dR_ - c[0] * RKa;
    RD2.noalias() = u2 * phi.transpose() + (c[2] * rphi) * a.transpose();
    RD2 += (c[2] * pa) * dR_ - c[1] * RKa;
  } else {
    Mv = dR_;
    Mp = 0.5 * dR_;
  }
  // Input-error blocks of the step (errors e of the gyro, a of the accel):
  //   phi: -dt dR Gamma1 e;  v: -dt^2 dR D1 e - dt Mv a;  p: -dt^3 dR D2 e - dt^2 Mp a.
  const Matrix3d Bphi = -dt * RG1;
  const Vector3d dv_inc = Mv * (a * dt);
  const Vector3d dp_inc = Mp * (a * dt2);
  dp_ += dv_ * dt + dp_inc;
  dv_ += dv_inc;
  dt_sum_ += dt;
  // z-coordinates: Phi_{k+1}^-1 = [[I,0,0],[[Dv]x, I, 0],[[Dp - T Dv]x, -T I, I]]
  // with the increments after this step.
  const Vector3d dpv = dp_ - dt_sum_ * dv_;
  lin->G_g.block<3, 3>(0, 0) = Bphi;
  if (exact) {
    const Matrix3d Bv = -dt2 * RD1, Bp = (-dt2 * dt) * RD2;
    lin->G_g.block<3, 3>(3, 0) = Bv + HatMul(dv_, Bphi);
    lin->G_g.block<3, 3>(6, 0) = Bp - dt_sum_ * Bv + HatMul(dpv, Bphi);
  } else {
    lin->G_g.block<3, 3>(3, 0) = HatMul(dv_, Bphi);
    lin->G_g.block<3, 3>(6, 0) = HatMul(dpv, Bphi);
  }
  const Matrix3d Bva = -dt * Mv;
  lin->G_a.block<3, 3>(0, 0) = Bva;
  lin->G_a.block<3, 3>(3, 0) = -dt2 * Mp - dt_sum_ * Bva;
  Z_g_ += lin->G_g;
  Z_a_ += lin->G_a;
  dR_ = dR_ + f1 * Q1 + c[0] * Q2;
  if (num_steps_ == 0) {
    accel0_ = a;
    gyro0_ = w;
  }
  accel1_ = a;
  gyro1_ = w;
  ++num_steps_;
}

void ImuPreintegrator::IntegrateConstant(const Vector3d& accel, const Vector3d& gyro, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("ImuPreintegrator::IntegrateConstant: dt must be > 0");
  }
  StepLin lin;
  Step(accel - bias_lin_.accel, gyro - bias_lin_.gyro, dt_s, &lin);
  // Independent step noise, covariance sigma^2 / dt.
  const Vector3d var_g = noise_.gyro_noise_density.array().square() / dt_s;
  const Vector3d var_a = noise_.accel_noise_density.array().square() / dt_s;
  FoldLower<9>(lin.G_g, var_g, 0, &Pz_);
  FoldLower<6>(lin.G_a, var_a, 3, &Pz_);
  // Position noise injected at step k has G = [0; 0; I] in z.
  Pz_.block<3, 3>(6, 6).diagonal().array() += noise_.integration_variance * dt_s;
}

PreintegratedImu ImuPreintegrator::Get() const {
  PreintegratedImu out;
  out.dt_s = dt_sum_;
  out.bias_lin = bias_lin_;
  out.dR = SO3d(Eigen::Quaterniond(dR_));
  out.dv = dv_;
  out.dp = dp_;
  // x = Phi_N z, then theta = dR^T phi: M = diag(dR^T, I, I) Phi_N.
  const Matrix3d Rt = dR_.transpose();
  const Matrix3d Kv = Hat(dv_), Kp = Hat(dp_);
  Matrix9d M = Matrix9d::Identity();
  M.block<3, 3>(0, 0) = Rt;
  M.block<3, 3>(3, 0) = -Kv;
  M.block<3, 3>(6, 0) = -Kp;
  M.block<3, 3>(6, 3) = dt_sum_ * Matrix3d::Identity();
  const Eigen::Matrix<double, 9, 3> Jg = M.lazyProduct(Z_g_);
  out.dR_dbg = Jg.block<3, 3>(0, 0);
  out.dv_dbg = Jg.block<3, 3>(3, 0);
  out.dp_dbg = Jg.block<3, 3>(6, 0);
  out.dv_dba = Z_a_.block<3, 3>(0, 0);
  out.dp_dba = Z_a_.block<3, 3>(3, 0) + dt_sum_ * Z_a_.block<3, 3>(0, 0);
  // cov = M Pz M^T with M's block structure (3x3 blocks, i, j in {0, 1, 2}):
  // rows of W = M Pz: W0 = Rt P0, W1 = P1 - Kv P0, W2 = P2 + T P1 - Kp P0.
  const Matrix9d Pz = Pz_.selfadjointView<Eigen::Lower>();
  Eigen::Matrix<double, 9, 9> W;
  W.topRows<3>() = Rt.lazyProduct(Pz.topRows<3>());
  W.middleRows<3>(3) = Pz.middleRows<3>(3);
  W.middleRows<3>(3) -= Kv.lazyProduct(Pz.topRows<3>());
  W.bottomRows<3>() = Pz.bottomRows<3>() + dt_sum_ * Pz.middleRows<3>(3);
  W.bottomRows<3>() -= Kp.lazyProduct(Pz.topRows<3>());
  // cov = W M^T: columns C0 = W0 Rt^T, C1 = W1 - W0 Kv^T, C2 = W2 + T W1 - W0 Kp^T.
  Matrix9d cov;
  cov.leftCols<3>() = W.leftCols<3>().lazyProduct(dR_);
  cov.middleCols<3>(3) = W.middleCols<3>(3);
  cov.middleCols<3>(3) += W.leftCols<3>().lazyProduct(Kv);  // -Kv^T = Kv
  cov.rightCols<3>() = W.rightCols<3>() + dt_sum_ * W.middleCols<3>(3);
  cov.rightCols<3>() += W.leftCols<3>().lazyProduct(Kp);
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
  const size_t ia0 = ia, ig0 = ig;
  const Vector3d var_density_a = noise.accel_noise_density.array().square();
  const Vector3d var_density_g = noise.gyro_noise_density.array().square();
  GyroSlot gL, gR;
  AccelSlot aL, aR;
  if (compute_covariance && t1_ns > t0_ns) {
    gL.var = SampleVariance(var_density_g, gyro, ig);
    gR.var = SampleVariance(var_density_g, gyro, ig + 1);
    aL.var = SampleVariance(var_density_a, accel, ia);
    aR.var = SampleVariance(var_density_a, accel, ia + 1);
  }
  // Folding a sample that left the bracket: Pz += C diag(var) C^T (lower
  // triangle; Get() reads it as self-adjoint).
  auto fold_gyro = [&pre](const GyroSlot& s) { FoldLower<9>(s.C, s.var, 0, &pre.Pz_); };
  auto fold_accel = [&pre](const AccelSlot& s) { FoldLower<6>(s.C, s.var, 3, &pre.Pz_); };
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
      // Live samples: C += weight * G (in z no propagation is needed).
      gL.C += (1.0 - wg) * lin.G_g;
      gR.C += wg * lin.G_g;
      aL.C += (1.0 - wa) * lin.G_a;
      aR.C += wa * lin.G_a;
      pre.Pz_.block<3, 3>(6, 6).diagonal().array() += noise.integration_variance * dt;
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
  out.accel0 = InterpolateAt(accel, ia0, t0_ns) - bias_lin.accel;
  out.gyro0 = InterpolateAt(gyro, ig0, t0_ns) - bias_lin.gyro;
  out.accel1 = InterpolateAt(accel, ia, t1_ns) - bias_lin.accel;
  out.gyro1 = InterpolateAt(gyro, ig, t1_ns) - bias_lin.gyro;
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

// On-manifold IMU preintegration; see imu/preintegration.h and
// docs/preintegration.md for the equations. The reference integrator
// (ImuPreintegrator) and PreintegrateTwoClock's wrapper around the kernel
// (imu/preintegration_kernel.h: its step loop and the choice of its build).
#include "imu/preintegration.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "imu/inverse_factorials.h"
#include "imu/preintegration_kernel.h"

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

// Index of the last sample with t <= t (precondition: front().t_ns <= t;
// times non-decreasing). The streams are near-uniform: start at the index
// the mean rate predicts, gallop to a bracket, bisect inside it (the result
// of std::upper_bound over the whole stream, in a few probes).
size_t LastAtOrBefore(const std::vector<ImuSample>& s, int64_t t) {
  const size_t n = s.size();
  const int64_t t_first = s.front().t_ns, t_last = s.back().t_ns;
  if (t >= t_last) return n - 1;
  // Here t_first <= t < t_last, n >= 2.
  size_t g = size_t(double(t - t_first) / double(t_last - t_first) * double(n - 1));
  g = std::min(g, n - 2);
  size_t lo, hi;  // s[lo] <= t < s[hi]
  if (s[g].t_ns <= t) {
    lo = g;
    hi = g + 1;
    for (size_t step = 2; s[hi].t_ns <= t; step *= 2) {
      lo = hi;
      hi = std::min(lo + step, n - 1);
    }
  } else {
    hi = g;
    lo = g > 0 ? g - 1 : 0;  // (g >= 1 as s[0] <= t)
    for (size_t step = 2; lo > 0 && s[lo].t_ns > t; step *= 2) {
      hi = lo;
      lo = lo >= step ? lo - step : 0;
    }
  }
  auto it = std::upper_bound(s.begin() + long(lo) + 1, s.begin() + long(hi), t,
                             [](int64_t v, const ImuSample& x) { return v < x.t_ns; });
  return static_cast<size_t>(it - s.begin()) - 1;
}

// Advance check: samples must be strictly increasing.
[[noreturn]] __attribute__((noinline, cold)) void ThrowNotIncreasing(
    const std::vector<ImuSample>& s, size_t n, const char* name) {
  throw std::invalid_argument(std::string("PreintegrateTwoClock: ") + name +
                              " times not strictly increasing at index " + std::to_string(n + 1) +
                              " (t = " + std::to_string(s[n + 1].t_ns) + " ns)");
}
inline void CheckIncreasing(const std::vector<ImuSample>& s, size_t n, const char* name) {
  if (s[n + 1].t_ns <= s[n].t_ns) ThrowNotIncreasing(s, n, name);
}

// FlowCoefficients for double with the small-angle branch (theta^2 < 1e-3,
// every step at IMU rates below ~7 rad/s) unrolled: the same 5-term series
// evaluated by the same Horner scheme; other arguments go to the template.
PT_PREINT_INLINE void FlowCoefficientsFast(double u, double c[6]) {
  if (!(u < 1e-3)) {
    FlowCoefficients(u, c);
    return;
  }
  using internal::kInvFact;  // 1/k! (imu/inverse_factorials.h)
  constexpr double k2 = kInvFact[2], k3 = kInvFact[3], k4 = kInvFact[4], k5 = kInvFact[5],
                   k6 = kInvFact[6], k7 = kInvFact[7], k8 = kInvFact[8], k9 = kInvFact[9],
                   k10 = kInvFact[10], k11 = kInvFact[11], k12 = kInvFact[12];
  c[0] = (((k10 * u - k8) * u + k6) * u - k4) * u + k2;
  c[1] = (((k11 * u - k9) * u + k7) * u - k5) * u + k3;
  c[2] = (((k12 * u - k10) * u + k8) * u - k6) * u + k4;
  c[3] = ((4 * k10 * u - 3 * k8) * u + 2 * k6) * u - k4;
  c[4] = ((4 * k11 * u - 3 * k9) * u + 2 * k7) * u - k5;
  c[5] = ((4 * k12 * u - 3 * k10) * u + 2 * k8) * u - k6;
}

// [x]x M (3x3), column c = x cross M_c.
template <typename Derived>
PT_PREINT_INLINE Matrix3d HatTimes(const Vector3d& x, const Eigen::MatrixBase<Derived>& M) {
  Matrix3d out;
  for (int c = 0; c < 3; ++c) {
    out(0, c) = x[1] * M(2, c) - x[2] * M(1, c);
    out(1, c) = x[2] * M(0, c) - x[0] * M(2, c);
    out(2, c) = x[0] * M(1, c) - x[1] * M(0, c);
  }
  return out;
}

// P(off.., off..) += C diag(var) C^T on the lower triangle (C: n x 3),
// column by column as axpys over contiguous rows (vectorised); each column
// starts at an even row, so one entry above the diagonal may be written too
// (the upper triangle is never read).
template <int N>
PT_PREINT_INLINE void FoldLower(const Eigen::Matrix<double, N, 3>& C, const Vector3d& var, int off,
                                Matrix9d* P) {
  for (int c = 0; c < N; ++c) {
    const double s0 = var[0] * C(c, 0), s1 = var[1] * C(c, 1), s2 = var[2] * C(c, 2);
    double* col = P->data() + 9 * (off + c) + off;
    for (int r = c & ~1; r < N; ++r) col[r] += C(r, 0) * s0 + C(r, 1) * s1 + C(r, 2) * s2;
  }
}

// Time-offset derivatives from the bound inputs (file comment of the header).
void FillTimeOffsetDerivatives(const Matrix3d& R, PreintegratedImu* out) {
  out->dtheta_dtd = out->gyro1 - R.transpose() * out->gyro0;
  out->dv_dtd = R * out->accel1 - out->accel0 - out->gyro0.cross(out->dv);
  out->dp_dtd = out->dv - out->accel0 * out->dt_s - out->gyro0.cross(out->dp);
}
void FillTimeOffsetDerivatives(PreintegratedImu* out) {
  FillTimeOffsetDerivatives(out->dR.matrix(), out);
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

template <bool Exact>
PT_PREINT_INLINE void ImuPreintegrator::Step(const Vector3d& a, const Vector3d& w, double dt,
                                             StepLin* lin) {
  // Flow of the step (ConstantInputFlow) with phi = w dt, K = [phi]x,
  // S = phi phi^T, K^2 = S - theta^2 I, c = {f2, f3, f4, g2, g3, g4}:
  //   E = I + f1 K + f2 K^2 (f1 = 1 - theta^2 f3), Gamma1 = I + f2 K + f3 K^2,
  //   Gamma2 = I/2 + f3 K + f4 K^2,
  //   D1 = v1 phi^T + f3 phi a^T + f3 (phi.a) I - f2 [a]x,
  //        v1 = 2 g2 (phi x a) + 2 g3 phi x (phi x a) - 2 f3 a,
  //   D2 = the same with (g3, g4, f4, f3).
  // The local blocks, already scaled by the factors they carry in the error
  // propagation, are laid side by side in the rows of L (row-major, padded
  // to 16 columns) so that the one product with dR is a vectorised sum of
  // scaled rows: X = dR L, X = [dR E | Bphi | A2 | Bv | Bp] with
  //   Bphi = -dt dR Gamma1 (gyro error -> phi; also accel error -> v, as
  //   Mv = dR Gamma1), A2 = -dt^2 dR Gamma2 (accel error -> p),
  //   Bv = -dt^2 dR D1, Bp = -dt^3 dR D2 (gyro error -> v, p).
  // Euler (Forster eq. 37): Mv = dR, Mp = dR / 2, no gyro -> v, p in-step.
  const Vector3d phi = w * dt;
  const double u = phi.squaredNorm();
  double c[6];
  FlowCoefficientsFast(u, c);
  const double dt2 = dt * dt;
  constexpr int kCols = Exact ? 16 : 8;
  Eigen::Matrix<double, 3, kCols, Eigen::RowMajor> L, X;
  const double s00 = phi[0] * phi[0], s11 = phi[1] * phi[1], s22 = phi[2] * phi[2];
  const double s01 = phi[0] * phi[1], s02 = phi[0] * phi[2], s12 = phi[1] * phi[2];
  // Block j: al I + be K + ga S.
  auto sym = [&](int j, double al, double be, double ga) {
    const int o = 3 * j;
    L(0, o) = al + ga * s00;
    L(1, o + 1) = al + ga * s11;
    L(2, o + 2) = al + ga * s22;
    L(0, o + 1) = ga * s01 - be * phi[2];
    L(1, o) = ga * s01 + be * phi[2];
    L(0, o + 2) = ga * s02 + be * phi[1];
    L(2, o) = ga * s02 - be * phi[1];
    L(1, o + 2) = ga * s12 - be * phi[0];
    L(2, o + 1) = ga * s12 + be * phi[0];
  };
  sym(0, 1.0 - c[0] * u, 1.0 - u * c[1], c[0]);
  sym(1, -dt * (1.0 - c[1] * u), -dt * c[0], -dt * c[1]);
  Vector3d dv_inc, dp_inc;
  if (Exact) {
    sym(2, -dt2 * (0.5 - c[2] * u), -dt2 * c[1], -dt2 * c[2]);
    const Vector3d pxa = phi.cross(a), qxa = phi.cross(pxa);
    const double pa = phi.dot(a);
    // Block j: s (v phi^T + fb phi a^T + fb (phi.a) I - fa [a]x).
    auto dblock = [&](int j, double s, double ga, double gb, double fb, double fa) {
      const int o = 3 * j;
      const Vector3d v = (2.0 * s * ga) * pxa + (2.0 * s * gb) * qxa - (2.0 * s * fb) * a;
      const Vector3d fphi = (s * fb) * phi;
      const double diag = s * fb * pa;
      const Vector3d fa_a = (s * fa) * a;
      for (int r = 0; r < 3; ++r) {
        for (int col = 0; col < 3; ++col) L(r, o + col) = v[r] * phi[col] + fphi[r] * a[col];
        L(r, o + r) += diag;
      }
      L(0, o + 1) += fa_a[2];
      L(1, o) -= fa_a[2];
      L(0, o + 2) -= fa_a[1];
      L(2, o) += fa_a[1];
      L(1, o + 2) += fa_a[0];
      L(2, o + 1) -= fa_a[0];
    };
    dblock(3, -dt2, c[3], c[4], c[1], c[0]);
    dblock(4, -dt2 * dt, c[4], c[5], c[2], c[1]);
    L.col(15).setZero();
    for (int r = 0; r < 3; ++r) {
      X.row(r) = dR_(r, 0) * L.row(0) + dR_(r, 1) * L.row(1) + dR_(r, 2) * L.row(2);
    }
    // dv_inc = dR Gamma1 a dt = -Bphi a, dp_inc = dR Gamma2 a dt^2 = -A2 a.
    dv_inc = -(X.template block<3, 3>(0, 3) * a);
    dp_inc = -(X.template block<3, 3>(0, 6) * a);
  } else {
    L.template block<3, 2>(0, 6).setZero();
    for (int r = 0; r < 3; ++r) {
      X.row(r) = dR_(r, 0) * L.row(0) + dR_(r, 1) * L.row(1) + dR_(r, 2) * L.row(2);
    }
    dv_inc = dR_ * (a * dt);
    dp_inc = 0.5 * dt * dv_inc;
  }
  dp_ += dv_ * dt + dp_inc;
  dv_ += dv_inc;
  dt_sum_ += dt;
  // z-coordinates: Phi_{k+1}^-1 = [[I,0,0],[[Dv]x, I, 0],[[Dp - T Dv]x, -T I, I]]
  // with the increments after this step.
  const Vector3d dpv = dp_ - dt_sum_ * dv_;
  const auto Bphi = X.template block<3, 3>(0, 3);
  lin->G_g.template block<3, 3>(0, 0) = Bphi;
  const Matrix3d hv = HatTimes(dv_, Bphi), hp = HatTimes(dpv, Bphi);
  if (Exact) {
    const auto Bv = X.template block<3, 3>(0, 9);
    const auto Bp = X.template block<3, 3>(0, 12);
    lin->G_g.template block<3, 3>(3, 0) = Bv + hv;
    lin->G_g.template block<3, 3>(6, 0) = Bp - dt_sum_ * Bv + hp;
    // Accel: Bva = -dt Mv = Bphi; p row -dt^2 Mp - T Bva = A2 - T Bphi.
    lin->G_a.template block<3, 3>(0, 0) = Bphi;
    lin->G_a.template block<3, 3>(3, 0) = X.template block<3, 3>(0, 6) - dt_sum_ * Bphi;
  } else {
    lin->G_g.template block<3, 3>(3, 0) = hv;
    lin->G_g.template block<3, 3>(6, 0) = hp;
    lin->G_a.template block<3, 3>(0, 0) = -dt * dR_;
    lin->G_a.template block<3, 3>(3, 0) = (dt_sum_ * dt - 0.5 * dt2) * dR_;
  }
  Z_g_ += lin->G_g;
  Z_a_ += lin->G_a;
  dR_ = X.template block<3, 3>(0, 0);
  if (num_steps_ == 0) {
    accel0_ = a;
    gyro0_ = w;
  }
  accel1_ = a;
  gyro1_ = w;
  ++num_steps_;
}

PT_PREINT_FLATTEN void ImuPreintegrator::IntegrateConstant(const Vector3d& accel, const Vector3d& gyro, double dt_s) {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) {
    throw std::invalid_argument("ImuPreintegrator::IntegrateConstant: dt must be > 0");
  }
  StepLin lin;
  if (scheme_ == StepScheme::kExact) {
    Step<true>(accel - bias_lin_.accel, gyro - bias_lin_.gyro, dt_s, &lin);
  } else {
    Step<false>(accel - bias_lin_.accel, gyro - bias_lin_.gyro, dt_s, &lin);
  }
  // Independent step noise, covariance sigma^2 / dt.
  const double inv_dt = 1.0 / dt_s;
  const Vector3d var_g = noise_.gyro_noise_density.array().square() * inv_dt;
  const Vector3d var_a = noise_.accel_noise_density.array().square() * inv_dt;
  FoldLower<9>(lin.G_g, var_g, 0, &Pz_);
  FoldLower<6>(lin.G_a, var_a, 3, &Pz_);
  // Position noise injected at step k has G = [0; 0; I] in z.
  Pz_.block<3, 3>(6, 6).diagonal().array() += noise_.integration_variance * dt_s;
}

PreintegratedImu ImuPreintegrator::Get() const {
  PreintegratedImu out;
  GetInto(true, true, &out);
  return out;
}

PT_PREINT_FLATTEN void ImuPreintegrator::GetInto(bool with_cov, bool fill_td, PreintegratedImu* out_ptr) const {
  PreintegratedImu& out = *out_ptr;
  out.dt_s = dt_sum_;
  out.bias_lin = bias_lin_;
  out.dR = SO3d(Eigen::Quaterniond(dR_));
  out.dv = dv_;
  out.dp = dp_;
  // x = Phi_N z, then theta = dR^T phi: M = diag(dR^T, I, I) Phi_N,
  // M = [[Rt, 0, 0], [-Kv, I, 0], [-Kp, T I, I]] (Kv = [dv]x, Kp = [dp]x).
  const Matrix3d Rt = dR_.transpose();
  const auto Zg0 = Z_g_.block<3, 3>(0, 0);
  out.dR_dbg.noalias() = Rt * Zg0;
  out.dv_dbg = Z_g_.block<3, 3>(3, 0) - HatTimes(dv_, Zg0);
  out.dp_dbg = Z_g_.block<3, 3>(6, 0) + dt_sum_ * Z_g_.block<3, 3>(3, 0) - HatTimes(dp_, Zg0);
  out.dv_dba = Z_a_.block<3, 3>(0, 0);
  out.dp_dba = Z_a_.block<3, 3>(3, 0) + dt_sum_ * Z_a_.block<3, 3>(0, 0);
  if (with_cov) {
    // cov = M Pz M^T block by block, P_ij the 3x3 blocks of Pz:
    //   W = M Pz:  W00 = Rt P00, W10 = P10 - Kv P00, W11 = P11 - Kv P01,
    //              W20 = P20 + T P10 - Kp P00, W21 = P21 + T P11 - Kp P01,
    //              W22 = P22 + T P12 - Kp P02;
    //   cov = W M^T (lower blocks): c00 = W00 dR, c10 = W10 dR, c20 = W20 dR,
    //              c11 = W11 + W10 Kv, c21 = W21 + W20 Kv, c22 = W22 + T W21 + W20 Kp
    // (M^T blocks: Rt^T = dR, -Kv^T = Kv, -Kp^T = Kp).
    const Matrix9d Pz = Pz_.selfadjointView<Eigen::Lower>();
    const double T = dt_sum_;
    const auto P00 = Pz.block<3, 3>(0, 0), P01 = Pz.block<3, 3>(0, 3), P02 = Pz.block<3, 3>(0, 6);
    const auto P10 = Pz.block<3, 3>(3, 0), P11 = Pz.block<3, 3>(3, 3), P12 = Pz.block<3, 3>(3, 6);
    const auto P20 = Pz.block<3, 3>(6, 0), P21 = Pz.block<3, 3>(6, 3), P22 = Pz.block<3, 3>(6, 6);
    const Matrix3d W00 = Rt * P00;
    const Matrix3d W10 = P10 - HatTimes(dv_, P00);
    const Matrix3d W11 = P11 - HatTimes(dv_, P01);
    const Matrix3d W20 = P20 + T * P10 - HatTimes(dp_, P00);
    const Matrix3d W21 = P21 + T * P11 - HatTimes(dp_, P01);
    const Matrix3d W22 = P22 + T * P12 - HatTimes(dp_, P02);
    // W K = -(K W^T)^T for K = [x]x.
    const Matrix3d W10t = W10.transpose(), W20t = W20.transpose();
    Matrix9d& cov = out.cov;
    cov.block<3, 3>(0, 0).noalias() = W00 * dR_;
    cov.block<3, 3>(3, 0).noalias() = W10 * dR_;
    cov.block<3, 3>(6, 0).noalias() = W20 * dR_;
    cov.block<3, 3>(3, 3) = W11 - HatTimes(dv_, W10t).transpose();
    cov.block<3, 3>(6, 3) = W21 - HatTimes(dv_, W20t).transpose();
    cov.block<3, 3>(6, 6) = W22 + T * W21 - HatTimes(dp_, W20t).transpose();
    // The lower blocks are the product; mirror them.
    cov.block<3, 3>(0, 3) = cov.block<3, 3>(3, 0).transpose();
    cov.block<3, 3>(0, 6) = cov.block<3, 3>(6, 0).transpose();
    cov.block<3, 3>(3, 6) = cov.block<3, 3>(6, 3).transpose();
    // Diagonal blocks: symmetric to rounding; make them exactly so.
    for (int k = 0; k < 9; k += 3) {
      const Matrix3d d = cov.block<3, 3>(k, k);
      cov.block<3, 3>(k, k) = 0.5 * (d + d.transpose());
    }
  } else {
    out.cov.setZero();
  }
  out.bias_rw_cov = BiasRandomWalkCovariance(noise_, dt_sum_);
  out.accel0 = accel0_;
  out.gyro0 = gyro0_;
  out.accel1 = accel1_;
  out.gyro1 = gyro1_;
  if (fill_td) FillTimeOffsetDerivatives(dR_, &out);
  out.num_steps = num_steps_;
}

namespace {

// The window's samples of one sensor in plain arrays for the kernel.
struct WindowSamples {
  std::vector<int64_t> t;
  std::vector<double> v;      // 4 per sample, lane 3 zero
  std::vector<double> inv_h;  // 1 / SampleSpacing, 0 where undefined
};

// Copies samples n0, n0 + 1, ... up to the first one at or after t1 (t1 >
// s[n0].t_ns; bracketing checked by the caller), checking that the times
// increase. Returns the number copied.
size_t CopyWindow(const std::vector<ImuSample>& s, size_t n0, int64_t t1, const char* name,
                  bool with_spacing, WindowSamples* w) {
  size_t m = n0;
  while (true) {
    CheckIncreasing(s, m, name);
    if (s[m + 1].t_ns >= t1) break;
    ++m;
  }
  const size_t count = m + 2 - n0;
  if (w->t.size() < count) {
    w->t.resize(count);
    w->v.resize(4 * count);
    w->inv_h.resize(count);
  }
  int64_t* t = w->t.data();
  double* v = w->v.data();
  for (size_t i = 0; i < count; ++i) {
    const ImuSample& x = s[n0 + i];
    t[i] = x.t_ns;
    v[4 * i] = x.value[0];
    v[4 * i + 1] = x.value[1];
    v[4 * i + 2] = x.value[2];
    v[4 * i + 3] = 0.0;
  }
  if (with_spacing) {
    const size_t last = s.size() - 1;
    double* inv_h = w->inv_h.data();
    for (size_t i = 0; i < count; ++i) {
      const size_t n = n0 + i;
      // SampleSpacing, its interior case written out.
      const double h = (n > 0 && n < last) ? NsToSeconds(s[n + 1].t_ns - s[n - 1].t_ns) / 2
                                           : SampleSpacing(s, n);
      inv_h[i] = h > 0.0 ? 1.0 / h : 0.0;
    }
  }
  return count;
}

void Store3(const Vector3d& x, double* out) {
  out[0] = x[0];
  out[1] = x[1];
  out[2] = x[2];
  out[3] = 0.0;
}

}  // namespace

using internal::KernelArgs;
using internal::KernelOut;
using internal::RunTwoClockKernel;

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
  // The preintegrator's preconditions (same messages).
  noise.CheckOrThrow("ImuPreintegrator");
  if (!bias_lin.accel.allFinite() || !bias_lin.gyro.allFinite()) {
    throw std::invalid_argument("ImuPreintegrator: non-finite bias");
  }
  const size_t ia0 = LastAtOrBefore(accel, t0_ns);
  const size_t ig0 = LastAtOrBefore(gyro, t0_ns);
  KernelArgs args;
  args.accel = {nullptr, nullptr, nullptr};
  args.gyro = {nullptr, nullptr, nullptr};
  if (t1_ns > t0_ns) {
    thread_local WindowSamples wa, wg;
    CopyWindow(accel, ia0, t1_ns, "accel", compute_covariance, &wa);
    CopyWindow(gyro, ig0, t1_ns, "gyro", compute_covariance, &wg);
    args.accel = {wa.t.data(), wa.v.data(), wa.inv_h.data()};
    args.gyro = {wg.t.data(), wg.v.data(), wg.inv_h.data()};
  }
  args.t0 = t0_ns;
  args.t1 = t1_ns;
  Store3(bias_lin.accel, args.bias_a);
  Store3(bias_lin.gyro, args.bias_g);
  Store3(noise.accel_noise_density.array().square(), args.var_a);
  Store3(noise.gyro_noise_density.array().square(), args.var_g);
  args.integration_variance = noise.integration_variance;
  KernelOut k;
  RunTwoClockKernel(args, compute_covariance, &k);
  const size_t ia = ia0 + size_t(k.ia), ig = ig0 + size_t(k.ig);
  auto mat3 = [](const double* m) {
    Matrix3d M;
    for (int c = 0; c < 3; ++c) M.col(c) = Vector3d(m[4 * c], m[4 * c + 1], m[4 * c + 2]);
    return M;
  };
  const Matrix3d dR = mat3(k.R);
  PreintegratedImu out;
  out.bias_lin = bias_lin;
  out.dR = SO3d(Eigen::Quaterniond(dR));
  out.dv = Vector3d(k.dv[0], k.dv[1], k.dv[2]);
  out.dp = Vector3d(k.dp[0], k.dp[1], k.dp[2]);
  out.dR_dbg = mat3(k.J[0]);
  out.dv_dba = mat3(k.J[1]);
  out.dv_dbg = mat3(k.J[2]);
  out.dp_dba = mat3(k.J[3]);
  out.dp_dbg = mat3(k.J[4]);
  if (compute_covariance) out.cov = Eigen::Map<const Matrix9d>(k.cov);
  out.bias_rw_cov = BiasRandomWalkCovariance(noise, k.T);
  out.num_steps = k.steps;
  out.t0_ns = t0_ns;
  out.t1_ns = t1_ns;
  out.dt_s = NsToSeconds(t1_ns - t0_ns);
  // Time-offset derivatives from the interpolated inputs AT the bounds (point
  // values, O(h^2) from the true ones; the cell values would be only O(h)).
  out.accel0 = InterpolateAt(accel, ia0, t0_ns) - bias_lin.accel;
  out.gyro0 = InterpolateAt(gyro, ig0, t0_ns) - bias_lin.gyro;
  out.accel1 = InterpolateAt(accel, ia, t1_ns) - bias_lin.accel;
  out.gyro1 = InterpolateAt(gyro, ig, t1_ns) - bias_lin.gyro;
  FillTimeOffsetDerivatives(dR, &out);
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

int64_t LargestSampleGapNs(const std::vector<ImuSample>& s, int64_t t0_ns, int64_t t1_ns) {
  if (s.size() < 2) return 0;
  auto by_time = [](const ImuSample& a, int64_t t) { return a.t_ns < t; };
  // The last sample at or before t0 (or the first), then on to the first at
  // or after t1.
  size_t i = size_t(std::lower_bound(s.begin(), s.end(), t0_ns, by_time) - s.begin());
  if (i > 0 && (i == s.size() || s[i].t_ns > t0_ns)) --i;
  int64_t gap = 0;
  for (; i + 1 < s.size(); ++i) {
    gap = std::max(gap, s[i + 1].t_ns - s[i].t_ns);
    if (s[i + 1].t_ns >= t1_ns) break;
  }
  return gap;
}

int64_t MedianSampleIntervalNs(const std::vector<ImuSample>& s) {
  if (s.size() < 2) return 0;
  std::vector<int64_t> d(s.size() - 1);
  for (size_t i = 0; i + 1 < s.size(); ++i) d[i] = s[i + 1].t_ns - s[i].t_ns;
  std::nth_element(d.begin(), d.begin() + long(d.size() / 2), d.end());
  return d[d.size() / 2];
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

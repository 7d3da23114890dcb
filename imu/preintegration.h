// On-manifold IMU preintegration (Forster, Carlone, Dellaert, Scaramuzza,
// "On-Manifold Preintegration for Real-Time Visual-Inertial Odometry",
// IEEE T-RO 2017; equation numbers below are that paper's). Full derivation
// and the conventions in docs/preintegration.md.
//
// Frames and units. W: world, z up, g_W = (0, 0, -9.80665) m/s^2
// (core/frames.h GravityW()); B: body (IMU) frame. accel = specific force in
// B (m/s^2), gyro = angular rate of B w.r.t. W in B (rad/s). Time: int64 ns on
// the lens clock; seconds (double) only inside the maths.
//
// Increments between times t_i < t_j (eq. 33, with biases b held at b_lin):
//   dR = R_W_Bi^T R_W_Bj
//   dv = R_W_Bi^T (v_j - v_i - g dt)
//   dp = R_W_Bi^T (p_j - p_i - v_i dt - 1/2 g dt^2),      dt = t_j - t_i (s)
// computed from the measurements alone:
//   dR(t) = prod Exp((w - b_g) d),  dv = int dR(t) (a - b_a) dt,  dp = int dv dt.
//
// Error state, Jacobians and covariance, ORDER [dtheta, dv, dp] (9):
//   true dR = dR_est Exp(dtheta) (right perturbation, as in lie/so3.h),
//   true dv = dv_est + delta_v, true dp = dp_est + delta_p.
// Bias correction (eq. 44), db = b - b_lin:
//   dR(b) ~= dR Exp(dR_dbg db_g),
//   dv(b) ~= dv + dv_dba db_a + dv_dbg db_g,  dp(b) ~= dp + dp_dba db_a + dp_dbg db_g.
// The Jacobians are the exact derivatives of the discrete scheme below (not
// of its continuous limit), so they match numerical differences to O(db^2).
//
// Integration scheme (two-clock, timestamped mode, PreintegrateTwoClock):
//   The accelerometer and the gyro have their own sample times. The window
//   [t0, t1] is cut into STEPS at the union of both sensors' sample times
//   strictly inside it, plus t0 and t1 (which in general fall between
//   samples). On a step [tau, tau'] each sensor's value is the linear
//   interpolation of its own two bracketing samples at the step midpoint
//   (tau + tau')/2 (= the step average of the interpolant), held constant,
//   and the step is integrated EXACTLY for those constant inputs
//   (ConstantInputFlow). Global error O(h^2) in the sample spacing h, also at
//   the bounds. Adjacent windows [t0,t1], [t1,t2] share no time and compose
//   (ComposePreintegrated) to [t0,t2]: to rounding if t1 is a sample time;
//   otherwise [t0,t2] integrates the step around t1 in one piece and the two
//   differ by that step's commutator, O(h^3 |w| |w'|) (~1e-9 rad at 238 Hz).
//
// Constant-sample mode (ImuPreintegrator::IntegrateConstant): the caller feeds
//   (accel, gyro, dt) steps, each held constant over dt. StepScheme::kExact
//   integrates each step exactly (as above); StepScheme::kEuler is Forster's
//   discrete eq. 37 / GTSAM's ManifoldPreintegration:
//   p += v dt + 1/2 dR a dt^2;  v += dR a dt;  dR <- dR Exp(w dt).
//
// Noise (see docs/preintegration.md, "Noise"):
//   Two-clock mode: every sample n of a sensor carries independent noise of
//   covariance diag(sigma^2) / h_n, h_n = (t_{n+1} - t_{n-1}) / 2 its local
//   spacing (sigma = the density; the time integral of the interpolated noise
//   over a long window then has variance sigma^2 T, as the continuous model).
//   Because a sample's noise enters every cell that interpolates it (up to two
//   sensor intervals), cell noises are correlated; the covariance is
//   propagated exactly (to first order) for this: each live sample's
//   sensitivity d(error)/d(n_sample) is carried along and folded into the
//   covariance when the sample leaves the interpolation bracket.
//   Consequence: two adjacent windows share the noise of the samples around
//   their common bound; their errors are slightly correlated.
//   Constant-sample mode: each step's noise is independent with covariance
//   diag(sigma^2) / dt (GTSAM's discretisation); integration_variance * dt is
//   added to the dp block per step.
//
// Time offset. The solver estimates td with frame time = poll time + td; a
// change of td shifts BOTH bounds by the same amount. d/dtd of the increments
// (right perturbation for dR), exact for the continuous-time increments, with
// the bias-corrected inputs AT the bounds (two-clock mode: each sensor
// linearly interpolated at t0 and at t1, O(h^2) from the true values;
// constant-sample mode: the first and last steps' inputs) a0, w0, a1, w1:
//   dtheta/dtd = w1 - dR^T w0
//   d dv/dtd   = dR a1 - a0 - w0 x dv
//   d dp/dtd   = dv - a0 dt - w0 x dp
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "imu/imu_noise.h"
#include "imu/imu_types.h"
#include "imu/inverse_factorials.h"
#include "lie/so3.h"

namespace pt {

using Matrix9d = Eigen::Matrix<double, 9, 9>;

// Preintegrated measurement of one window, with everything the solver needs.
struct PreintegratedImu {
  int64_t t0_ns = 0;  // window start (two-clock mode; 0 in constant-sample mode)
  int64_t t1_ns = 0;  // window end (two-clock mode; 0 in constant-sample mode)
  double dt_s = 0.0;  // dt = t1 - t0, s
  ImuBias bias_lin;   // linearisation biases (subtracted from every sample)

  SO3d dR;                                           // delta R
  Eigen::Vector3d dv = Eigen::Vector3d::Zero();      // delta v, m/s
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();      // delta p, m
  Eigen::Matrix3d dR_dbg = Eigen::Matrix3d::Zero();  // rad per rad/s
  Eigen::Matrix3d dv_dba = Eigen::Matrix3d::Zero();  // s
  Eigen::Matrix3d dv_dbg = Eigen::Matrix3d::Zero();  // m/s per rad/s
  Eigen::Matrix3d dp_dba = Eigen::Matrix3d::Zero();  // s^2
  Eigen::Matrix3d dp_dbg = Eigen::Matrix3d::Zero();  // m per rad/s
  Matrix9d cov = Matrix9d::Zero();                   // [dtheta, dv, dp]
  Eigen::Matrix<double, 6, 6> bias_rw_cov =          // [b_a, b_g], over dt
      Eigen::Matrix<double, 6, 6>::Zero();

  // Bias-corrected (at bias_lin) inputs at the bounds and the time-offset
  // derivatives built from them (see the file comment).
  Eigen::Vector3d accel0 = Eigen::Vector3d::Zero(), gyro0 = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel1 = Eigen::Vector3d::Zero(), gyro1 = Eigen::Vector3d::Zero();
  Eigen::Vector3d dtheta_dtd = Eigen::Vector3d::Zero();  // rad/s
  Eigen::Vector3d dv_dtd = Eigen::Vector3d::Zero();      // m/s^2
  Eigen::Vector3d dp_dtd = Eigen::Vector3d::Zero();      // m/s

  int num_steps = 0;  // integration steps (clipped cells) used
};

enum class StepScheme {
  kExact,  // exact flow of inputs held constant over the step
  kEuler,  // Forster eq. 37 / GTSAM ManifoldPreintegration
};

// Accumulator for the constant-sample mode (and the engine of the two-clock
// mode). Not thread-safe; cheap to copy.
class ImuPreintegrator {
 public:
  // Throws std::invalid_argument for invalid noise parameters.
  ImuPreintegrator(const ImuBias& bias_lin, const ImuNoiseParams& noise,
                   StepScheme scheme = StepScheme::kExact);

  // One step: raw accel (m/s^2) and gyro (rad/s), biases NOT removed (bias_lin
  // is subtracted here), held over dt_s > 0 seconds (throws otherwise).
  void IntegrateConstant(const Eigen::Vector3d& accel, const Eigen::Vector3d& gyro, double dt_s);

  // The window so far (right-perturbation covariance and dR_dbg; td
  // derivatives from the first and last step's inputs).
  PreintegratedImu Get() const;

 private:
  friend PreintegratedImu PreintegrateTwoClockImpl(const std::vector<ImuSample>&,
                                                   const std::vector<ImuSample>&, int64_t, int64_t,
                                                   const ImuBias&, const ImuNoiseParams&, bool);

  // One step with bias-corrected inputs. Internally the rotation error is
  // kept in frame Bi (left perturbation phi = dR dtheta), which makes the
  // error propagation over step k unit lower-triangular with skew blocks:
  //   x_{k+1} = A_k x_k + B_k u_k,  x = [phi, v, p],
  //   A_k = [[I, 0, 0], [-[dv_k]x, I, 0], [-[dp_k]x, dt_k I, I]]
  // (dv_k, dp_k: the step's own velocity / position increments; u: gyro and
  // accel input errors). Such matrices form a group: the product over steps
  // 0..k-1 is Phi_k = [[I, 0, 0], [-[Dv_k]x, I, 0], [-[Dp_k]x, T_k I, I]]
  // with the running increments. So x_N = Phi_N z, z = sum_k Phi_{k+1}^-1 B_k u_k:
  // the covariance and the bias Jacobians are plain sums in z (no per-step
  // matrix propagation), mapped once by Phi_N at the end.
  // Step fills G_g = Phi_{k+1}^-1 B_g (9x3) and G_a = Phi_{k+1}^-1 B_a (rows v, p).
  struct StepLin {
    Eigen::Matrix<double, 9, 3> G_g;
    Eigen::Matrix<double, 6, 3> G_a;
  };
  // Exact selects the scheme at compile time (kExact / kEuler); defined and
  // inlined in preintegration.cc.
  template <bool Exact>
  void Step(const Eigen::Vector3d& a, const Eigen::Vector3d& w, double dt, StepLin* lin);
  // The window so far; the covariance mapping is skipped if !with_cov (cov = 0)
  // and the time-offset derivatives are left to the caller if !fill_td.
  void GetInto(bool with_cov, bool fill_td, PreintegratedImu* out) const;

  ImuBias bias_lin_;
  ImuNoiseParams noise_;
  StepScheme scheme_;
  double dt_sum_ = 0.0;
  Eigen::Matrix3d dR_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero(), dp_ = Eigen::Vector3d::Zero();
  // Bias Jacobians in z: J = Phi_N Z.
  Eigen::Matrix<double, 9, 3> Z_g_ = Eigen::Matrix<double, 9, 3>::Zero();
  Eigen::Matrix<double, 6, 3> Z_a_ = Eigen::Matrix<double, 6, 3>::Zero();
  Matrix9d Pz_ = Matrix9d::Zero();  // covariance of z (lower triangle kept valid)
  Eigen::Vector3d accel0_ = Eigen::Vector3d::Zero(), gyro0_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel1_ = Eigen::Vector3d::Zero(), gyro1_ = Eigen::Vector3d::Zero();
  int num_steps_ = 0;
};

// Two-clock (timestamped) mode, see the file comment. accel and gyro are
// calibrated samples in B (biases not removed), each strictly increasing in
// time; each must bracket the window: front().t_ns <= t0_ns, back().t_ns >=
// t1_ns. t1_ns >= t0_ns. Violations are broken preconditions (throw
// std::invalid_argument naming the sensor, index and time). compute_covariance
// = false skips the covariance (cov stays 0), for callers that only need the
// increments and Jacobians.
PreintegratedImu PreintegrateTwoClock(const std::vector<ImuSample>& accel,
                                      const std::vector<ImuSample>& gyro, int64_t t0_ns,
                                      int64_t t1_ns, const ImuBias& bias_lin,
                                      const ImuNoiseParams& noise, bool compute_covariance = true);

namespace internal {
// Test hooks for the two-clock kernel (imu/preintegration_kernel.h): the AVX2 + FMA
// build of the kernel is used when the CPU has both unless the portable one
// is forced (process-wide). The two agree to rounding.
void ForcePortablePreintegrationKernel(bool force);
bool PreintegrationAvx2KernelAvailable();
}  // namespace internal

// True if both sensors bracket [t0_ns, t1_ns] (the precondition above).
bool CoversWindow(const std::vector<ImuSample>& accel, const std::vector<ImuSample>& gyro,
                  int64_t t0_ns, int64_t t1_ns);

// Largest interval between consecutive samples of `s` that overlaps
// [t0_ns, t1_ns] (the samples bracketing t0 and t1 included), ns; 0 when s
// has fewer than two samples there. A window over a gap in the stream (the
// bursts a dropped poll took with it) is integrated across the gap with the
// samples either side held, which on a moving camera is wrong by far more than
// the noise model says (issue 15).
int64_t LargestSampleGapNs(const std::vector<ImuSample>& s, int64_t t0_ns, int64_t t1_ns);

// Median interval between consecutive samples (ns), 0 with fewer than two.
int64_t MedianSampleIntervalNs(const std::vector<ImuSample>& s);

// Composition of consecutive windows a = [t0, t1], b = [t1, t2] (same bias_lin,
// else throws): dR = dR_a dR_b, dv = dv_a + dR_a dv_b,
// dp = dp_a + dv_a dt_b + dR_a dp_b; Jacobians chained exactly; td derivatives
// rebuilt from a's start inputs and b's end inputs. The covariance is chained
// as if a and b were independent (F cov_a F^T + G cov_b G^T), which neglects
// the noise of the samples around t1 that both windows share.
PreintegratedImu ComposePreintegrated(const PreintegratedImu& a, const PreintegratedImu& b);

// ---------------------------------------------------------------------------
// Templated model equations (double and ceres::Jet).

// Coefficient series of the exact constant-input flow, u = theta^2:
//   f_m(u) = sum_n (-1)^n u^n / (2n + m)!,  m = 2, 3, 4, and g_m = d f_m / du.
//   f_2 = (1 - cos t)/t^2, f_3 = (t - sin t)/t^3, f_4 = (t^2/2 - 1 + cos t)/t^4,
//   2 g_2 = (t sin t - 2 + 2 cos t)/t^4, 2 g_3 = (3 sin t - 2t - t cos t)/t^5,
//   2 g_4 = (4 - 4 cos t - t^2 - t sin t)/t^6.
// Below theta = 0.5 the series (7 terms, first neglected term < 1e-17 relative;
// 5 terms below theta^2 = 1e-3)
// is used, above it the closed forms. out = {f2, f3, f4, g2, g3, g4}.
template <typename T>
void FlowCoefficients(const T& theta_sq, T out[6]) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  if (theta_sq < T(0.25)) {
    using internal::kInvFact;  // 1/k! (imu/inverse_factorials.h)
    // 7 terms; 5 below u = 1e-3 (first neglected term then < 1e-19).
    const int last = theta_sq < T(1e-3) ? 4 : 6;
    for (int k = 0; k < 3; ++k) {
      const int m = k + 2;
      // Horner in u for f = sum_{n=0}^{last} (-1)^n u^n / (2n+m)!.
      T f = T((last % 2 ? -1.0 : 1.0) * kInvFact[2 * last + m]);
      for (int n = last - 1; n >= 0; --n) {
        f = f * theta_sq + T((n % 2 ? -1.0 : 1.0) * kInvFact[2 * n + m]);
      }
      // g = sum_{n=1}^{last} (-1)^n n u^(n-1) / (2n+m)!.
      T g = T((last % 2 ? -1.0 : 1.0) * last * kInvFact[2 * last + m]);
      for (int n = last - 1; n >= 1; --n) {
        g = g * theta_sq + T((n % 2 ? -1.0 : 1.0) * n * kInvFact[2 * n + m]);
      }
      out[k] = f;
      out[3 + k] = g;
    }
  } else {
    const T t = sqrt(theta_sq);
    const T s = sin(t), c = cos(t);
    const T t3 = theta_sq * t, t4 = theta_sq * theta_sq;
    out[0] = (T(1) - c) / theta_sq;
    out[1] = (t - s) / t3;
    out[2] = (T(0.5) * theta_sq - T(1) + c) / t4;
    out[3] = (t * s - T(2) + T(2) * c) / (T(2) * t4);
    out[4] = (T(3) * s - T(2) * t - t * c) / (T(2) * t4 * t);
    out[5] = (T(4) - T(4) * c - theta_sq - t * s) / (T(2) * t4 * theta_sq);
  }
}

// Exact flow of a constant corrected input (w rad/s, a m/s^2) over dt s.
// With phi = w dt, theta = |phi|, [.]x the skew matrix:
//   E      = Exp(phi) = I + (1 - theta^2 f3) [phi]x + f2 [phi]x^2
//   Gamma1 = int_0^1 Exp(s phi) ds         = I   + f2 [phi]x + f3 [phi]x^2 (= Jl(phi))
//   Gamma2 = int_0^1 (1 - s) Exp(s phi) ds = I/2 + f3 [phi]x + f4 [phi]x^2
// so that over the step: dR' = dR E, dv' = dv + dR Gamma1 a dt,
// dp' = dp + dv dt + dR Gamma2 a dt^2. Also (optional, may be null)
//   D1 = d(Gamma1(phi) a)/d phi,  D2 = d(Gamma2(phi) a)/d phi, with
//   d(f [phi]x a)/dphi = 2 f' ([phi]x a) phi^T + f (-[a]x),
//   d([phi]x^2 a)/dphi = (phi.a) I + phi a^T - 2 a phi^T.
// (Jr(phi) = Gamma1^T.) Units: Gamma dimensionless, D1, D2 in m/s^2 per rad.
template <typename T>
void ConstantInputFlow(const Eigen::Matrix<T, 3, 1>& w, const Eigen::Matrix<T, 3, 1>& a,
                       const T& dt, Eigen::Matrix<T, 3, 3>* E, Eigen::Matrix<T, 3, 3>* Gamma1,
                       Eigen::Matrix<T, 3, 3>* Gamma2, Eigen::Matrix<T, 3, 3>* D1,
                       Eigen::Matrix<T, 3, 3>* D2) {
  using Mat3 = Eigen::Matrix<T, 3, 3>;
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const Vec3 phi = w * dt;
  const T u = phi.squaredNorm();
  T c[6];
  FlowCoefficients(u, c);
  const Mat3 K = SO3<T>::hat(phi);
  const Mat3 K2 = K * K;
  const Mat3 I = Mat3::Identity();
  if (E) *E = I + (T(1) - u * c[1]) * K + c[0] * K2;
  if (Gamma1) *Gamma1 = I + c[0] * K + c[1] * K2;
  if (Gamma2) *Gamma2 = T(0.5) * I + c[1] * K + c[2] * K2;
  if (D1 || D2) {
    const Vec3 pa = phi.cross(a);
    const Vec3 ppa = phi.cross(pa);
    const Mat3 Ka = SO3<T>::hat(a);
    const Mat3 dK2a = phi.dot(a) * I + phi * a.transpose() - T(2) * a * phi.transpose();
    const Eigen::Matrix<T, 1, 3> phiT = phi.transpose();
    if (D1) *D1 = T(2) * c[3] * pa * phiT - c[0] * Ka + T(2) * c[4] * ppa * phiT + c[1] * dK2a;
    if (D2) *D2 = T(2) * c[4] * pa * phiT - c[1] * Ka + T(2) * c[5] * ppa * phiT + c[2] * dK2a;
  }
}

// Bias- and time-offset-corrected increments (Forster eq. 44, first order),
// db_a = ba - bias_lin.accel, db_g = bg - bias_lin.gyro (m/s^2, rad/s),
// dtd_s = td - td_lin (s, the shift of both bounds):
//   dR_c = dR Exp(dR_dbg db_g + dtheta_dtd dtd)
//   dv_c = dv + dv_dba db_a + dv_dbg db_g + dv_dtd dtd
//   dp_c = dp + dp_dba db_a + dp_dbg db_g + dp_dtd dtd
// (cross terms bias x td are neglected).
template <typename T>
void BiasCorrectedDelta(const PreintegratedImu& pim, const Eigen::Matrix<T, 3, 1>& ba,
                        const Eigen::Matrix<T, 3, 1>& bg, const T& dtd_s, SO3<T>* dR,
                        Eigen::Matrix<T, 3, 1>* dv, Eigen::Matrix<T, 3, 1>* dp) {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  const Vec3 dba = ba - pim.bias_lin.accel.cast<T>();
  const Vec3 dbg = bg - pim.bias_lin.gyro.cast<T>();
  *dR =
      pim.dR.cast<T>() * SO3<T>::exp(pim.dR_dbg.cast<T>() * dbg + pim.dtheta_dtd.cast<T>() * dtd_s);
  *dv = pim.dv.cast<T>() + pim.dv_dba.cast<T>() * dba + pim.dv_dbg.cast<T>() * dbg +
        pim.dv_dtd.cast<T>() * dtd_s;
  *dp = pim.dp.cast<T>() + pim.dp_dba.cast<T>() * dba + pim.dp_dbg.cast<T>() * dbg +
        pim.dp_dtd.cast<T>() * dtd_s;
}

// The 9-vector preintegration residual, Forster eq. 45, order [r_R, r_v, r_p]
// (rad, m/s, m), with the corrected increments of BiasCorrectedDelta:
//   r_R = Log(dR_c^T R_W_Bi^T R_W_Bj)
//   r_v = R_W_Bi^T (v_j - v_i - g dt) - dv_c
//   r_p = R_W_Bi^T (p_j - p_i - v_i dt - 1/2 g dt^2) - dp_c
// g_W in m/s^2 (GravityW() in pupiltrack; other conventions for the external
// test cases). Biases are those of frame i. Returns false if r is not finite.
template <typename T>
bool PreintegrationResidual(const PreintegratedImu& pim, const Eigen::Vector3d& g_W,
                            const SO3<T>& R_W_Bi, const Eigen::Matrix<T, 3, 1>& p_W_Bi,
                            const Eigen::Matrix<T, 3, 1>& v_W_i, const SO3<T>& R_W_Bj,
                            const Eigen::Matrix<T, 3, 1>& p_W_Bj,
                            const Eigen::Matrix<T, 3, 1>& v_W_j, const Eigen::Matrix<T, 3, 1>& ba,
                            const Eigen::Matrix<T, 3, 1>& bg, const T& dtd_s,
                            Eigen::Matrix<T, 9, 1>* r) {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  SO3<T> dR;
  Vec3 dv, dp;
  BiasCorrectedDelta(pim, ba, bg, dtd_s, &dR, &dv, &dp);
  const T dt(pim.dt_s);
  const Vec3 g = g_W.cast<T>();
  const SO3<T> R_Bi_W = R_W_Bi.inverse();
  r->template segment<3>(0) = (dR.inverse() * R_Bi_W * R_W_Bj).log();
  r->template segment<3>(3) = R_Bi_W * Vec3(v_W_j - v_W_i - g * dt) - dv;
  r->template segment<3>(6) =
      R_Bi_W * Vec3(p_W_Bj - p_W_Bi - v_W_i * dt - T(0.5) * g * dt * dt) - dp;
  for (int k = 0; k < 9; ++k) {
    if (!ceres::isfinite((*r)[k])) return false;
  }
  return true;
}

// Navigation state (world frame W, body B).
template <typename T>
struct NavState {
  SO3<T> R_W_B;
  Eigen::Matrix<T, 3, 1> p_W_B = Eigen::Matrix<T, 3, 1>::Zero();
  Eigen::Matrix<T, 3, 1> v_W = Eigen::Matrix<T, 3, 1>::Zero();
};

// Prediction (Forster eq. 44 solved for state j):
//   R_j = R_i dR_c,  v_j = v_i + g dt + R_i dv_c,  p_j = p_i + v_i dt + 1/2 g dt^2 + R_i dp_c.
template <typename T>
NavState<T> PredictState(const PreintegratedImu& pim, const Eigen::Vector3d& g_W,
                         const NavState<T>& xi, const Eigen::Matrix<T, 3, 1>& ba,
                         const Eigen::Matrix<T, 3, 1>& bg, const T& dtd_s) {
  using Vec3 = Eigen::Matrix<T, 3, 1>;
  SO3<T> dR;
  Vec3 dv, dp;
  BiasCorrectedDelta(pim, ba, bg, dtd_s, &dR, &dv, &dp);
  const T dt(pim.dt_s);
  const Vec3 g = g_W.cast<T>();
  NavState<T> xj;
  xj.R_W_B = xi.R_W_B * dR;
  xj.v_W = xi.v_W + g * dt + xi.R_W_B * dv;
  xj.p_W_B = xi.p_W_B + xi.v_W * dt + T(0.5) * g * dt * dt + xi.R_W_B * dp;
  return xj;
}

}  // namespace pt

// Preintegration: exact-flow building blocks, two-clock accuracy and order,
// window composition, bias Jacobians, time-offset derivatives, residual
// Jacobians (ceres autodiff vs numeric differences), preconditions.
#include "imu/preintegration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "ceres/jet.h"
#include "core/frames.h"
#include "imu/preintegration_factor.h"
#include "lie/so3.h"
#include "tests/imu/preintegration_test_util.h"

namespace pt {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;
using test::AnalyticTrajectory;
using test::MakeTwoClockStreams;
using test::RotationError;

// ---------------------------------------------------------------------------
// Flow coefficients and the constant-input flow.

// Reference: the defining series f_m = sum_n (-1)^n u^n / (2n+m)! and its
// u-derivative summed in long double to 30 terms (converges for every theta
// used, no cancellation).
void SeriesLD(long double theta, long double out[6]) {
  const long double u = theta * theta;
  for (int k = 0; k < 3; ++k) {
    const int m = k + 2;
    long double f = 0, g = 0, un = 1, fact = 1;  // fact = (2n+m)!
    for (int i = 2; i <= m; ++i) fact *= i;
    for (int n = 0; n < 30; ++n) {
      const long double sign = (n % 2) ? -1 : 1;
      f += sign * un / fact;
      if (n >= 1) g += sign * n * (un / u) / fact;
      un *= u;
      fact *= (2 * n + m + 1) * (2 * n + m + 2);
    }
    out[k] = f;
    out[3 + k] = g;
  }
}

TEST(FlowCoefficients, LimitsAtZero) {
  double c[6];
  FlowCoefficients(0.0, c);
  const double expect[6] = {1.0 / 2, 1.0 / 6, 1.0 / 24, -1.0 / 24, -1.0 / 120, -1.0 / 720};
  for (int k = 0; k < 6; ++k) EXPECT_DOUBLE_EQ(c[k], expect[k]) << k;
}

TEST(FlowCoefficients, MatchReferenceSeriesOnBothBranches) {
  // 0.499 / 0.501 straddle the branch point theta = 0.5.
  for (double t : {1e-4, 0.01, 0.1, 0.2, 0.35, 0.499, 0.501, 0.8, 1.5, 2.5, 3.1}) {
    double c[6];
    FlowCoefficients(t * t, c);
    long double r[6];
    SeriesLD(t, r);
    // Series branch: a few eps relative. Closed-form branch: the worst
    // cancellation is g_4, numerator terms ~8 over 2 theta^6, i.e. an
    // absolute error ~ 4 eps / theta^6 (= 6e-14 at theta = 0.5).
    const double eps = std::numeric_limits<double>::epsilon();
    for (int k = 0; k < 6; ++k) {
      const double ref = static_cast<double>(r[k]);
      const double tol = 1e-14 * std::abs(ref) + (t >= 0.5 ? 8 * eps / std::pow(t, 6) : 0.0);
      EXPECT_NEAR(c[k], ref, tol) << "theta " << t << " coefficient " << k;
    }
  }
}

TEST(ConstantInputFlow, MatchesExpLeftJacobianAndQuadrature) {
  const Vector3d a(0.3, -1.2, 9.6);
  for (const Vector3d& w : {Vector3d(1e-9, 0, 0), Vector3d(0.02, -0.01, 0.03),
                            Vector3d(0.3, 0.2, -0.25), Vector3d(1.1, -0.7, 2.0)}) {
    const double dt = 0.7;
    Matrix3d E, G1, G2;
    ConstantInputFlow<double>(w, a, dt, &E, &G1, &G2, nullptr, nullptr);
    const Vector3d phi = w * dt;
    EXPECT_LT((E - SO3d::exp(phi).matrix()).norm(), 1e-14);
    EXPECT_LT((G1 - SO3d::leftJacobian(phi)).norm(), 1e-14);
    // Composite Simpson, 400 intervals: error ~ |phi|^4 h^4 / 180 < 1e-12.
    Matrix3d Q1 = Matrix3d::Zero(), Q2 = Matrix3d::Zero();
    const int n = 400;
    for (int k = 0; k <= n; ++k) {
      const double s = double(k) / n;
      const double wk = (k == 0 || k == n) ? 1.0 : (k % 2 ? 4.0 : 2.0);
      const Matrix3d Es = SO3d::exp(s * phi).matrix();
      Q1 += wk * Es;
      Q2 += wk * (1.0 - s) * Es;
    }
    Q1 /= 3.0 * n;
    Q2 /= 3.0 * n;
    EXPECT_LT((G1 - Q1).norm(), 1e-11) << w.transpose();
    EXPECT_LT((G2 - Q2).norm(), 1e-11) << w.transpose();
  }
}

TEST(ConstantInputFlow, DerivativesMatchAutodiff) {
  using J3 = ceres::Jet<double, 3>;
  const Vector3d a(0.3, -1.2, 9.6);
  for (const Vector3d& phi :
       {Vector3d(0, 0, 0), Vector3d(1e-5, 2e-5, -1e-5), Vector3d(0.02, -0.01, 0.03),
        Vector3d(0.3, 0.2, -0.25), Vector3d(1.1, -0.7, 2.0)}) {
    Matrix3d D1, D2;
    ConstantInputFlow<double>(phi, a, 1.0, nullptr, nullptr, nullptr, &D1, &D2);
    Eigen::Matrix<J3, 3, 1> phij;
    for (int k = 0; k < 3; ++k) phij[k] = J3(phi[k], k);
    Eigen::Matrix<J3, 3, 3> G1, G2;
    ConstantInputFlow<J3>(phij, a.cast<J3>(), J3(1.0), nullptr, &G1, &G2, nullptr, nullptr);
    const Eigen::Matrix<J3, 3, 1> g1a = G1 * a.cast<J3>(), g2a = G2 * a.cast<J3>();
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(D1(r, c), g1a[r].v[c], 1e-12) << phi.transpose();
        EXPECT_NEAR(D2(r, c), g2a[r].v[c], 1e-12) << phi.transpose();
      }
    }
  }
}

TEST(ImuPreintegrator, ExactStepsComposeAndEulerDiffers) {
  const ImuNoiseParams noise;
  const Vector3d a(0.4, -0.2, 9.7), w(0.8, -0.5, 1.3);
  ImuPreintegrator one({}, noise), two({}, noise), euler({}, noise, StepScheme::kEuler);
  one.IntegrateConstant(a, w, 0.05);
  two.IntegrateConstant(a, w, 0.02);
  two.IntegrateConstant(a, w, 0.03);
  euler.IntegrateConstant(a, w, 0.02);
  euler.IntegrateConstant(a, w, 0.03);
  const PreintegratedImu p1 = one.Get(), p2 = two.Get(), pe = euler.Get();
  EXPECT_LT(RotationError(p1.dR.matrix(), p2.dR.matrix()), 1e-15);
  EXPECT_LT((p1.dv - p2.dv).norm(), 1e-14);
  EXPECT_LT((p1.dp - p2.dp).norm(), 1e-15);
  EXPECT_LT((p1.dR_dbg - p2.dR_dbg).norm(), 1e-15);
  EXPECT_LT((p1.dv_dbg - p2.dv_dbg).norm(), 1e-15);
  EXPECT_LT((p1.dp_dbg - p2.dp_dbg).norm(), 1e-15);
  EXPECT_LT((p1.dp_dba - p2.dp_dba).norm(), 1e-15);
  // Euler's error in dv over the second step is ~ |w| |a| dt1 dt2 ~ 1e-2.
  EXPECT_GT((pe.dv - p2.dv).norm(), 1e-3);
}

// ---------------------------------------------------------------------------
// Two-clock mode on the analytic trajectory.

struct DeltaError {
  double rot, vel, pos;
};
DeltaError ErrorAgainstTruth(const AnalyticTrajectory& traj, const PreintegratedImu& pim) {
  Matrix3d dR;
  Vector3d dv, dp;
  traj.TrueDelta(NsToSeconds(pim.t0_ns), NsToSeconds(pim.t1_ns), &dR, &dv, &dp);
  return {RotationError(dR, pim.dR.matrix()), (pim.dv - dv).norm(), (pim.dp - dp).norm()};
}

// Window bounds that fall between samples (not on either clock's grid).
constexpr int64_t kT0 = 300'000'000 + 1'234'567;
constexpr int64_t kT1 = 1'300'000'000 + 2'345'678;

TEST(TwoClock, ReproducesTrueMotionWithSecondOrderConvergence) {
  const AnalyticTrajectory traj;
  DeltaError e[3];
  double h_max[3];
  for (int k = 0; k < 3; ++k) {
    const double factor = double(1 << k);
    const auto s = MakeTwoClockStreams(traj, 0.0, 1.6, factor);
    const PreintegratedImu pim =
        PreintegrateTwoClock(s.accel, s.gyro, kT0, kT1, ImuBias(), ImuNoiseParams(), false);
    e[k] = ErrorAgainstTruth(traj, pim);
    h_max[k] = 0;
    for (size_t n = 1; n < s.gyro.size(); ++n) {
      h_max[k] = std::max(h_max[k], NsToSeconds(s.gyro[n].t_ns - s.gyro[n - 1].t_ns));
    }
    std::printf("rate x%g: rot %.3e rad, vel %.3e m/s, pos %.3e m (%d steps)\n", factor, e[k].rot,
                e[k].vel, e[k].pos, pim.num_steps);
  }
  // A priori bound at ~238 Hz: the step inputs are averages of the linear
  // interpolant, whose error is <= h^2/8 max|w''|; the piecewise-constant
  // rotation adds a commutator error <= h^2/4 max|w| max|w'| per second.
  // Over T = 1 s: rot err < T h^2 (max|w''|/8 + max|w| max|w'|/4), with the
  // maxima of the analytic rate taken numerically over the window.
  double w0 = 0, w1 = 0, w2 = 0;
  for (double t = 0.3; t <= 1.31; t += 1e-3) {
    const double d = 1e-4;
    const Vector3d wm = traj.omega_B(t - d), wc = traj.omega_B(t), wp = traj.omega_B(t + d);
    w0 = std::max(w0, wc.norm());
    w1 = std::max(w1, ((wp - wm) / (2 * d)).norm());
    w2 = std::max(w2, ((wp - 2 * wc + wm) / (d * d)).norm());
  }
  const double h = h_max[0];
  std::printf("max |w| %.2f, |w'| %.2f, |w''| %.2f; h_max %.2e s\n", w0, w1, w2, h);
  EXPECT_LT(e[0].rot, h * h * (w2 / 8 + w0 * w1 / 4));
  // Order: halving h divides every error by 4 (order 2). The ratio of
  // consecutive errors must give an order in [1.8, 2.2] (the jitter pattern
  // differs between rates, so not exactly 2).
  for (int k = 0; k < 2; ++k) {
    for (double r : {e[k].rot / e[k + 1].rot, e[k].vel / e[k + 1].vel, e[k].pos / e[k + 1].pos}) {
      const double order = std::log2(r);
      EXPECT_GT(order, 1.8) << k;
      EXPECT_LT(order, 2.2) << k;
    }
  }
}

TEST(TwoClock, SampleBiasRemovedExactlyAndFirstOrderCorrection) {
  const AnalyticTrajectory traj;
  ImuBias bias;
  bias.accel = Vector3d(0.08, -0.05, 0.12);
  bias.gyro = Vector3d(0.004, -0.006, 0.003);
  const auto clean = MakeTwoClockStreams(traj, 0.0, 1.6);
  const auto biased = MakeTwoClockStreams(traj, 0.0, 1.6, 1.0, bias);
  const PreintegratedImu p0 =
      PreintegrateTwoClock(clean.accel, clean.gyro, kT0, kT1, ImuBias(), ImuNoiseParams());
  const PreintegratedImu pb =
      PreintegrateTwoClock(biased.accel, biased.gyro, kT0, kT1, bias, ImuNoiseParams());
  // Subtracting the same bias: equal to rounding.
  EXPECT_LT(RotationError(p0.dR.matrix(), pb.dR.matrix()), 1e-13);
  EXPECT_LT((p0.dv - pb.dv).norm(), 1e-12);
  EXPECT_LT((p0.dp - pb.dp).norm(), 1e-12);
  // Linearised at zero bias, corrected to the true bias: the remaining error
  // is second order, ~ |db_g|^2 T^2 (rotation) and ~ |db_g| |db_a| T^2,
  // |db_g|^2 |a| T^3 for v, p; with |db_g| = 8e-3, |db_a| = 0.15, |a| ~ 10,
  // T = 1: ~1e-4 rad, ~2e-3 m/s, ~1e-3 m. The bounds are 3x those; the
  // uncorrected errors (~|db| T) are 10-100x larger and would fail.
  const PreintegratedImu pl =
      PreintegrateTwoClock(biased.accel, biased.gyro, kT0, kT1, ImuBias(), ImuNoiseParams());
  SO3d dR;
  Vector3d dv, dp;
  BiasCorrectedDelta<double>(pl, bias.accel, bias.gyro, 0.0, &dR, &dv, &dp);
  EXPECT_LT(RotationError(dR.matrix(), p0.dR.matrix()), 3e-4);
  EXPECT_LT((dv - p0.dv).norm(), 6e-3);
  EXPECT_LT((dp - p0.dp).norm(), 3e-3);
  EXPECT_GT(RotationError(pl.dR.matrix(), p0.dR.matrix()), 5e-3);
  EXPECT_GT((pl.dv - p0.dv).norm(), 6e-2);
}

PreintegratedImu Window(const test::TwoClockStreams& s, int64_t t0, int64_t t1) {
  return PreintegrateTwoClock(s.accel, s.gyro, t0, t1, ImuBias(), ImuNoiseParams());
}

// Tolerances: rot for angles (rad); lin for v, p, Jacobians and td terms.
void ExpectSameIncrements(const PreintegratedImu& a, const PreintegratedImu& b, double rot,
                          double lin) {
  EXPECT_EQ(a.t0_ns, b.t0_ns);
  EXPECT_EQ(a.t1_ns, b.t1_ns);
  EXPECT_NEAR(a.dt_s, b.dt_s, 1e-15);
  EXPECT_LT(RotationError(a.dR.matrix(), b.dR.matrix()), rot);
  EXPECT_LT((a.dv - b.dv).norm(), lin);
  EXPECT_LT((a.dp - b.dp).norm(), lin);
  EXPECT_LT((a.dR_dbg - b.dR_dbg).norm(), lin);
  EXPECT_LT((a.dv_dba - b.dv_dba).norm(), lin);
  EXPECT_LT((a.dv_dbg - b.dv_dbg).norm(), lin);
  EXPECT_LT((a.dp_dba - b.dp_dba).norm(), lin);
  EXPECT_LT((a.dp_dbg - b.dp_dbg).norm(), lin);
  EXPECT_LT((a.dtheta_dtd - b.dtheta_dtd).norm(), lin);
  EXPECT_LT((a.dv_dtd - b.dv_dtd).norm(), lin);
  EXPECT_LT((a.dp_dtd - b.dp_dtd).norm(), lin);
  EXPECT_LT((a.bias_rw_cov - b.bias_rw_cov).norm(), 1e-20);
}

TEST(TwoClock, AdjacentWindowsComposeToTheSpanningWindow) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  const PreintegratedImu direct = Window(s, kT0, kT1);
  {
    // t1 on a sample time: it is a grid point of the spanning window too, so
    // both integrate the same steps. Rounding: ~500 steps of 3x3 products,
    // values O(1..10): 1e-12 is a few hundred eps. Any double-counted or
    // missed time (>= 1 ns) would show as >= |omega| 1e-9 ~ 1e-9.
    const int64_t t1 = s.accel[150].t_ns;
    const PreintegratedImu a = Window(s, kT0, t1), b = Window(s, t1, kT1);
    EXPECT_EQ(a.num_steps + b.num_steps, direct.num_steps);
    ExpectSameIncrements(ComposePreintegrated(a, b), direct, 1e-13, 1e-12);
  }
  {
    // t1 between samples: the spanning window integrates the step [s_a, s_b]
    // around t1 with one midpoint value, the pair with two (each at its own
    // midpoint). The linear interpolant's integral is the same; they differ
    // by the commutator of the two sub-steps, <= d1 d2 (d1 + d2)/4 |w| |w'|
    // <= h^3/16 |w||w'| = 2.6e-7 rad (h = 4.5 ms, |w| < 3 rad/s, |w'| < 15
    // rad/s^2), and for v, p and the Jacobians by that times |dv| ~ 10 plus
    // h^3/16 (|w||a'| + |w'||a|) ~ 2e-6: bound 5e-6. A double-counted or
    // missed time of even 10 us would exceed both.
    const int64_t t1 = 712'345'678;
    const PreintegratedImu a = Window(s, kT0, t1), b = Window(s, t1, kT1);
    EXPECT_EQ(a.num_steps + b.num_steps, direct.num_steps + 1);
    ExpectSameIncrements(ComposePreintegrated(a, b), direct, 2.6e-7, 5e-6);
  }
}

// ---------------------------------------------------------------------------
// Bias Jacobians against numeric differences of re-preintegration.

TEST(TwoClock, BiasJacobiansMatchNumericDifferences) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  ImuBias b0;
  b0.accel = Vector3d(0.05, -0.02, 0.03);
  b0.gyro = Vector3d(0.002, 0.001, -0.003);
  const PreintegratedImu p0 = PreintegrateTwoClock(s.accel, s.gyro, kT0, kT1, b0, {}, false);
  // Central differences, step h: truncation h^2/6 |f'''| with |f'''| <~ T^3
  // |a| ~ 10 (per unit bias^3), i.e. < 2e-8 at h = 1e-4; rounding eps |f|/h
  // ~ 1e-11. Tolerance 1e-7 on Jacobian entries of size up to ~5.
  const double h = 1e-4;
  for (int k = 0; k < 6; ++k) {
    ImuBias bp = b0, bm = b0;
    (k < 3 ? bp.accel[k] : bp.gyro[k - 3]) += h;
    (k < 3 ? bm.accel[k] : bm.gyro[k - 3]) -= h;
    const PreintegratedImu pp = PreintegrateTwoClock(s.accel, s.gyro, kT0, kT1, bp, {}, false);
    const PreintegratedImu pm = PreintegrateTwoClock(s.accel, s.gyro, kT0, kT1, bm, {}, false);
    const Vector3d dth = (pm.dR.inverse() * pp.dR).log() / (2 * h);
    const Vector3d dv = (pp.dv - pm.dv) / (2 * h), dp = (pp.dp - pm.dp) / (2 * h);
    if (k < 3) {
      EXPECT_LT(dth.norm(), 1e-12) << "rotation does not depend on b_a";
      EXPECT_LT((dv - p0.dv_dba.col(k)).norm(), 1e-7) << k;
      EXPECT_LT((dp - p0.dp_dba.col(k)).norm(), 1e-7) << k;
    } else {
      // log(dR(b-h)^-1 dR(b+h)) / 2h vs dR(b0)^-1-frame Jacobian: equal to O(h^2).
      EXPECT_LT((dth - p0.dR_dbg.col(k - 3)).norm(), 1e-7) << k;
      EXPECT_LT((dv - p0.dv_dbg.col(k - 3)).norm(), 1e-7) << k;
      EXPECT_LT((dp - p0.dp_dbg.col(k - 3)).norm(), 1e-7) << k;
    }
  }
  // Sanity: the Jacobians are far from zero (a test of zeros would be vacuous).
  EXPECT_GT(p0.dv_dbg.norm(), 1.0);
  EXPECT_GT(p0.dp_dbg.norm(), 0.3);
}

// ---------------------------------------------------------------------------
// Time-offset derivatives.

TEST(TwoClock, TimeOffsetDerivativeMatchesTruthNumerically) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  const PreintegratedImu pim = Window(s, kT0, kT1);
  // Numeric derivative of the TRUE increments for a shift of both bounds.
  const double t0 = NsToSeconds(kT0), t1 = NsToSeconds(kT1), h = 1e-5;
  Matrix3d Rp, Rm;
  Vector3d vp, vm, pp, pm;
  traj.TrueDelta(t0 + h, t1 + h, &Rp, &vp, &pp);
  traj.TrueDelta(t0 - h, t1 - h, &Rm, &vm, &pm);
  Matrix3d R0;
  Vector3d v0, p0;
  traj.TrueDelta(t0, t1, &R0, &v0, &p0);
  // Right-perturbation numeric derivative of dR: (Log(R0^T Rp) - Log(R0^T Rm)) / 2h.
  const Vector3d dth =
      (SO3d(Matrix3d(R0.transpose() * Rp)).log() - SO3d(Matrix3d(R0.transpose() * Rm)).log()) /
      (2 * h);
  const Vector3d dv = (vp - vm) / (2 * h), dp = (pp - pm) / (2 * h);
  // Our derivative uses the interpolated inputs at the bounds: their error
  // is <= h_s^2/8 max|f''| (h_s = 4.5 ms; |omega''| < 25, |accel''| < 60
  // m/s^4 incl. rotation terms): 6e-5 rad/s, 1.5e-4 m/s^2, plus the
  // increment error (~1e-5) times |omega|; numeric truncation (h = 1e-5)
  // is ~1e-9. Bounds: 2e-4 rad/s, 5e-4 m/s^2, 1e-4 m/s.
  std::printf("td: dtheta %.2e, dv %.2e, dp %.2e (norms %.2f %.2f %.2f)\n",
              (dth - pim.dtheta_dtd).norm(), (dv - pim.dv_dtd).norm(), (dp - pim.dp_dtd).norm(),
              dth.norm(), dv.norm(), dp.norm());
  EXPECT_LT((dth - pim.dtheta_dtd).norm(), 2e-4);
  EXPECT_LT((dv - pim.dv_dtd).norm(), 5e-4);
  EXPECT_LT((dp - pim.dp_dtd).norm(), 1e-4);
  // They are not trivially small (so a zero derivative would fail).
  EXPECT_GT(dth.norm(), 0.1);
  EXPECT_GT(dv.norm(), 0.5);
}

TEST(TwoClock, TimeOffsetDerivativeMatchesShiftedRepreintegration) {
  // Shift both bounds by +-d and re-preintegrate (8x the rate, so the
  // discretisation error of each window, ~4e-7, stays small against d * J).
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6, 8.0);
  const PreintegratedImu pim = Window(s, kT0, kT1);
  const int64_t d = 2'000'000;  // 2 ms
  const PreintegratedImu pp = Window(s, kT0 + d, kT1 + d), pm = Window(s, kT0 - d, kT1 - d);
  const double ds = NsToSeconds(d);
  const Vector3d dth = (pm.dR.inverse() * pp.dR).log() / (2 * ds);
  const Vector3d dv = (pp.dv - pm.dv) / (2 * ds), dp = (pp.dp - pm.dp) / (2 * ds);
  // Central-difference truncation d^2/6 |f'''| (|f'''| ~ 50 for v) ~ 3e-5;
  // discretisation noise 2 * 4e-7 / (2 d) ~ 2e-4. Bounds 1e-3 (rel. ~1e-3).
  EXPECT_LT((dth - pim.dtheta_dtd).norm(), 1e-3);
  EXPECT_LT((dv - pim.dv_dtd).norm(), 1e-3);
  EXPECT_LT((dp - pim.dp_dtd).norm(), 1e-3);
}

// ---------------------------------------------------------------------------
// Residual and its Jacobians.

TEST(Residual, ZeroAtTruthAndPredictInverts) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6, 4.0);
  const PreintegratedImu pim = Window(s, kT0, kT1);
  const double t0 = NsToSeconds(kT0), t1 = NsToSeconds(kT1);
  const SO3d Ri(traj.R(t0)), Rj(traj.R(t1));
  Eigen::Matrix<double, 9, 1> r;
  ASSERT_TRUE(PreintegrationResidual<double>(pim, GravityW(), Ri, traj.p(t0), traj.v(t0), Rj,
                                             traj.p(t1), traj.v(t1), Vector3d::Zero(),
                                             Vector3d::Zero(), 0.0, &r));
  // Discretisation error at 4x238 Hz: < 1e-5 (see the convergence test).
  EXPECT_LT(r.norm(), 1e-5);
  NavState<double> xi;
  xi.R_W_B = Ri;
  xi.p_W_B = traj.p(t0);
  xi.v_W = traj.v(t0);
  const NavState<double> xj =
      PredictState<double>(pim, GravityW(), xi, Vector3d::Zero(), Vector3d::Zero(), 0.0);
  ASSERT_TRUE(PreintegrationResidual<double>(pim, GravityW(), Ri, xi.p_W_B, xi.v_W, xj.R_W_B,
                                             xj.p_W_B, xj.v_W, Vector3d::Zero(), Vector3d::Zero(),
                                             0.0, &r));
  EXPECT_LT(r.norm(), 1e-12);
}

// Numeric Jacobian of the whitened cost by central differences on the
// ambient parameters, against ceres' autodiff of the templated residual.
TEST(Residual, AutodiffJacobiansMatchNumericDifferences) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  ImuBias blin;
  blin.accel = Vector3d(0.02, 0.01, -0.03);
  blin.gyro = Vector3d(0.001, -0.002, 0.0015);
  const int64_t t1 = kT0 + 41'666'667;  // one 24 fps frame interval
  const PreintegratedImu pim = PreintegrateTwoClock(s.accel, s.gyro, kT0, t1, blin, {});
  const double td_lin = 0.004;
  std::unique_ptr<ceres::CostFunction> cost(ImuPreintegrationCost::Create(pim, GravityW(), td_lin));
  // A state away from the truth so that every residual term is active.
  const double ti = NsToSeconds(kT0), tj = NsToSeconds(t1);
  double Ti[7], Tj[7], vi[3], vj[3], bi[6], td[1] = {0.0065};
  auto fill_pose = [](const Matrix3d& R, const Vector3d& p, double* x) {
    const Eigen::Quaterniond q(R);
    x[0] = q.x(), x[1] = q.y(), x[2] = q.z(), x[3] = q.w();
    x[4] = p.x(), x[5] = p.y(), x[6] = p.z();
  };
  fill_pose(traj.R(ti) * SO3d::exp(Vector3d(0.01, -0.02, 0.015)).matrix(),
            traj.p(ti) + Vector3d(0.01, 0.02, -0.01), Ti);
  fill_pose(traj.R(tj), traj.p(tj), Tj);
  for (int k = 0; k < 3; ++k) {
    vi[k] = traj.v(ti)[k] + 0.01 * (k + 1);
    vj[k] = traj.v(tj)[k] - 0.02;
    bi[k] = blin.accel[k] + 0.03;
    bi[3 + k] = blin.gyro[k] - 0.002;
  }
  double* params[6] = {Ti, vi, bi, Tj, vj, td};
  const int sizes[6] = {7, 3, 6, 7, 3, 1};
  std::vector<std::vector<double>> jac(6);
  std::vector<double*> jac_ptr(6);
  for (int b = 0; b < 6; ++b) {
    jac[b].resize(9 * sizes[b]);
    jac_ptr[b] = jac[b].data();
  }
  double r0[9];
  ASSERT_TRUE(cost->Evaluate(params, r0, jac_ptr.data()));
  double max_entry = 0;
  for (int b = 0; b < 6; ++b)
    for (double x : jac[b]) max_entry = std::max(max_entry, std::abs(x));
  // Step 1e-6 on O(1) parameters: truncation h^2 |f'''| and rounding
  // eps |r| / h; relative to the largest entry 1e-6 leaves a wide margin.
  const double h = 1e-6;
  for (int b = 0; b < 6; ++b) {
    for (int c = 0; c < sizes[b]; ++c) {
      const double save = params[b][c];
      double rp[9], rm[9];
      params[b][c] = save + h;
      ASSERT_TRUE(cost->Evaluate(params, rp, nullptr));
      params[b][c] = save - h;
      ASSERT_TRUE(cost->Evaluate(params, rm, nullptr));
      params[b][c] = save;
      for (int r = 0; r < 9; ++r) {
        const double numeric = (rp[r] - rm[r]) / (2 * h);
        EXPECT_NEAR(jac[b][r * sizes[b] + c], numeric, 1e-6 * max_entry)
            << "block " << b << " param " << c << " residual " << r;
      }
    }
  }
  EXPECT_GT(max_entry, 1.0);
}

TEST(Residual, BiasRandomWalkCostWhitens) {
  ImuNoiseParams noise;
  const Eigen::Matrix<double, 6, 6> cov = BiasRandomWalkCovariance(noise, 0.5);
  EXPECT_NEAR(cov(0, 0), 2e-4 * 2e-4 * 0.5, 1e-20);
  EXPECT_NEAR(cov(5, 5), 2e-5 * 2e-5 * 0.5, 1e-22);
  std::unique_ptr<ceres::CostFunction> cost(ImuBiasRandomWalkCost::Create(cov));
  double bi[6] = {0, 0, 0, 0, 0, 0}, bj[6] = {1e-4, 0, 0, 0, 0, 1e-5};
  const double* params[2] = {bi, bj};
  double r[6];
  ASSERT_TRUE(cost->Evaluate(params, r, nullptr));
  EXPECT_NEAR(r[0], 1e-4 / std::sqrt(cov(0, 0)), 1e-9);
  EXPECT_NEAR(r[5], 1e-5 / std::sqrt(cov(5, 5)), 1e-9);
}

// ---------------------------------------------------------------------------
// Preconditions and edge cases.

TEST(TwoClock, BrokenPreconditionsThrow) {
  const AnalyticTrajectory traj;
  auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  EXPECT_THROW(Window(s, kT1, kT0), std::invalid_argument);
  EXPECT_THROW(Window(s, -1, kT1), std::invalid_argument);             // before the first sample
  EXPECT_THROW(Window(s, kT0, 2'000'000'000), std::invalid_argument);  // past the last
  EXPECT_FALSE(CoversWindow(s.accel, s.gyro, kT0, 2'000'000'000));
  EXPECT_TRUE(CoversWindow(s.accel, s.gyro, kT0, kT1));
  s.gyro[200].t_ns = s.gyro[199].t_ns;  // repeated time stamp inside the window
  EXPECT_THROW(Window(s, kT0, kT1), std::invalid_argument);
  ImuNoiseParams bad;
  bad.gyro_noise_density[1] = -1.0;
  EXPECT_THROW(ImuPreintegrator(ImuBias(), bad), std::invalid_argument);
  ImuPreintegrator ok{ImuBias(), ImuNoiseParams()};
  EXPECT_THROW(ok.IntegrateConstant(Vector3d::Zero(), Vector3d::Zero(), 0.0),
               std::invalid_argument);
}

TEST(TwoClock, EmptyWindowIsIdentity) {
  const AnalyticTrajectory traj;
  const auto s = MakeTwoClockStreams(traj, 0.0, 1.6);
  const PreintegratedImu p = Window(s, kT0, kT0);
  EXPECT_EQ(p.num_steps, 0);
  EXPECT_EQ(p.dt_s, 0.0);
  EXPECT_LT(p.dR.log().norm(), 1e-15);
  EXPECT_EQ(p.dv.norm(), 0.0);
  EXPECT_EQ(p.cov.norm(), 0.0);
}

}  // namespace
}  // namespace pt

// The external reference cases of ../shared/reference/gtsam_preintegration_cases.md
// (GTSAM navigation tests), in the constant-sample mode.
//
// Their conventions, mapped here:
//   * navigation frame z DOWN, n_gravity = (0, 0, +10): passed as g_W to the
//     residual / prediction (pupiltrack itself uses GravityW(), z up);
//   * bias order (acc, gyro): our ImuBias has named members;
//   * covariance order [theta, p, v]: ours is [theta, v, p];
//   * GTSAM integrates with Forster's Euler scheme: StepScheme::kEuler;
//   * per-step noise sigma^2 / dt and integrationCovariance * dt on p:
//     ImuNoiseParams::integration_variance;
//   * GTSAM's factor error has the opposite sign to our residual for v
//     (case 5).
// Tolerances: GTSAM's own where a case quotes one (1e-9 default, 1e-7,
// 1e-2, 1e-3); for printed numbers, half a unit of the last printed digit.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "imu/preintegration.h"
#include "lie/so3.h"

namespace pt {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// testing::Params() = MakeSharedD(10).
ImuNoiseParams GtsamParams() {
  ImuNoiseParams p;
  p.gyro_noise_density.setConstant(0.5 * M_PI / 180.0 / 60.0);
  p.accel_noise_density.setConstant(0.1 / 60.0);
  p.integration_variance = 1e-4;
  return p;
}
const Vector3d kGravityDown(0, 0, 10);

Matrix3d Rx(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitX()).toRotationMatrix(); }
Matrix3d Ry(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitY()).toRotationMatrix(); }
Matrix3d Rz(double a) { return Eigen::AngleAxisd(a, Vector3d::UnitZ()).toRotationMatrix(); }

double RotErr(const SO3d& a, const Matrix3d& b) {
  return SO3d(Matrix3d(a.matrix().transpose() * b)).log().norm();
}

// ---------------------------------------------------------------------------
// Case 1: single and double constant step.
TEST(GtsamCases, Case1_PreintegratedMeasurements) {
  for (StepScheme scheme : {StepScheme::kEuler, StepScheme::kExact}) {
    // a parallel to w: Gamma1 a = a, Gamma2 a = a/2, so both schemes agree.
    ImuPreintegrator pre(ImuBias(), GtsamParams(), scheme);
    const Vector3d a(0.1, 0, 0), w(M_PI / 100, 0, 0);
    pre.IntegrateConstant(a, w, 0.5);
    PreintegratedImu p = pre.Get();
    EXPECT_NEAR(p.dR.log().x(), 0.015707963, 5e-10);
    EXPECT_LT((p.dR.log() - Vector3d(M_PI / 200, 0, 0)).norm(), 1e-12);
    EXPECT_LT((p.dp - Vector3d(0.0125, 0, 0)).norm(), 1e-12);
    EXPECT_LT((p.dv - Vector3d(0.05, 0, 0)).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(p.dt_s, 0.5);
    pre.IntegrateConstant(a, w, 0.5);
    p = pre.Get();
    EXPECT_LT((p.dR.log() - Vector3d(M_PI / 100, 0, 0)).norm(), 1e-12);
    EXPECT_LT((p.dp - Vector3d(0.05, 0, 0)).norm(), 1e-12);
    EXPECT_LT((p.dv - Vector3d(0.1, 0, 0)).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(p.dt_s, 1.0);
  }
}

// ---------------------------------------------------------------------------
// Case 2: covariance after one step (GTSAM order theta, p, v -> ours theta, v, p).
TEST(GtsamCases, Case2_CheckCovariance) {
  ImuPreintegrator pre(ImuBias(), GtsamParams(), StepScheme::kEuler);
  pre.IntegrateConstant(Vector3d(0.1, 0, 0), Vector3d(M_PI / 100, 0, 0), 0.5);
  const Matrix9d C = pre.Get().cov;
  // Printed values and half a unit of their last digit. theta-theta also
  // carries Jr Jr^T = diag(1, 1 - theta^2/12, ...) = 1 - 2e-5 on y, z: 2e-13 < 5e-13.
  const Matrix3d I = Matrix3d::Identity();
  EXPECT_LT((C.block<3, 3>(0, 0) - 1.0577e-08 * I).cwiseAbs().maxCoeff(), 5e-13);
  EXPECT_LT((C.block<3, 3>(6, 6) - 5.00868e-05 * I).cwiseAbs().maxCoeff(), 5e-11);
  EXPECT_LT((C.block<3, 3>(6, 3) - 3.47222e-07 * I).cwiseAbs().maxCoeff(), 5e-13);
  EXPECT_LT((C.block<3, 3>(3, 6) - 3.47222e-07 * I).cwiseAbs().maxCoeff(), 5e-13);
  EXPECT_LT((C.block<3, 3>(3, 3) - 1.38889e-06 * I).cwiseAbs().maxCoeff(), 5e-12);
  // Everything else is exactly zero in their matrix.
  EXPECT_LT((C.block<3, 6>(0, 3).cwiseAbs().maxCoeff()), 1e-20);
  for (int blk : {0, 3, 6}) {
    Matrix3d B = C.block<3, 3>(blk, blk);
    B.diagonal().setZero();
    EXPECT_LT(B.cwiseAbs().maxCoeff(), 1e-20) << blk;
  }
}

// ---------------------------------------------------------------------------
// Case 3: gyro-only with bias.
TEST(GtsamCases, Case3_PreintegratedRotationWithBias) {
  ImuBias bias;
  bias.gyro = Vector3d(1, 2, 3);
  ImuPreintegrator pre(bias, GtsamParams(), StepScheme::kEuler);
  pre.IntegrateConstant(Vector3d::Zero(), Vector3d(1.1, 2, 3), 0.5);
  const PreintegratedImu p = pre.Get();
  EXPECT_LT(RotErr(p.dR, Rx(0.05)), 1e-9);
  // delRdelBiasOmega = -Jr(w dt) dt, printed to 9 decimals.
  Matrix3d J;
  J << -0.5, 0, 0, 0, -0.499791693, -0.012497396, 0, 0.012497396, -0.499791693;
  EXPECT_LT((p.dR_dbg - J).cwiseAbs().maxCoeff(), 5e-10);
  EXPECT_LT((p.dR_dbg + SO3d::rightJacobian(Vector3d(0.05, 0, 0)) * 0.5).norm(), 1e-15);
  // Bias correction by (0.05, 0, 0): Roll(0.025); Log(dR^-1 corrected) = (-0.025, 0, 0).
  SO3d dRc;
  Vector3d dv, dp;
  BiasCorrectedDelta<double>(p, Vector3d::Zero(), bias.gyro + Vector3d(0.05, 0, 0), 0.0, &dRc, &dv,
                             &dp);
  EXPECT_LT(RotErr(dRc, Rx(0.025)), 1e-9);
  EXPECT_LT(((p.dR.inverse() * dRc).log() - Vector3d(-0.025, 0, 0)).norm(), 1e-9);
  // CompareWithPreintegratedRotation: acc = 0, so the corrected 9-vector is
  // [Log(Roll(0.025)), 0, 0].
  EXPECT_LT((dRc.log() - Vector3d(0.025, 0, 0)).norm(), 1e-9);
  EXPECT_LT(dv.norm(), 1e-9);
  EXPECT_LT(dp.norm(), 1e-9);
}

TEST(GtsamCases, Case3_PartialDerivativeWrtBias) {
  ImuPreintegrator pre(ImuBias(), GtsamParams(), StepScheme::kEuler);
  pre.IntegrateConstant(Vector3d::Zero(), Vector3d(0.1, 0, 0), 0.5);
  const Matrix3d expect = -SO3d::rightJacobian(Vector3d(0.05, 0, 0)) * 0.5;
  EXPECT_LT((pre.Get().dR_dbg - expect).norm(), 1e-9);
}

// body_P_sensor = Rot3(roll pi): the caller rotates sensor readings (and the
// sensor-frame gyro bias) into B; then the GTSAM expectation must hold.
TEST(GtsamCases, Case4_BodyPSensorNoBiasByRotatingReadings) {
  const Matrix3d R_B_S = Rx(M_PI);
  const Vector3d w_s(0, 0.1, M_PI / 10), a_s(0, 0, -10), bg_s(0, 0.1, 0);
  ImuBias bias;
  bias.gyro = R_B_S * bg_s;
  ImuPreintegrator pre(bias, GtsamParams(), StepScheme::kEuler);
  for (int k = 0; k < 1000; ++k) pre.IntegrateConstant(R_B_S * a_s, R_B_S * w_s, 0.001);
  const PreintegratedImu p = pre.Get();
  NavState<double> x0;
  const NavState<double> x1 =
      PredictState<double>(p, Vector3d(0, 0, -10), x0, Vector3d::Zero(), bias.gyro, 0.0);
  EXPECT_LT(RotErr(x1.R_W_B, Rz(-M_PI / 10)), 1e-9);
  EXPECT_LT(x1.p_W_B.norm(), 1e-9);
  EXPECT_LT(x1.v_W.norm(), 1e-9);
}

// ---------------------------------------------------------------------------
// Case 4: 1000 steps of 1 ms, biasHat acc (0.2, 0, 0), predict with bias 0.
PreintegratedImu LongConstant(const Vector3d& a, const Vector3d& w, double icov) {
  ImuBias hat;
  hat.accel = Vector3d(0.2, 0, 0);
  ImuNoiseParams params = GtsamParams();
  params.integration_variance = icov;
  ImuPreintegrator pre(hat, params, StepScheme::kEuler);
  for (int k = 0; k < 1000; ++k) pre.IntegrateConstant(a, w, 0.001);
  return pre.Get();
}
NavState<double> PredictFromRest(const PreintegratedImu& p) {
  return PredictState<double>(p, kGravityDown, NavState<double>(), Vector3d::Zero(),
                              Vector3d::Zero(), 0.0);
}

TEST(GtsamCases, Case4_PredictPositionAndVelocity) {
  const NavState<double> x =
      PredictFromRest(LongConstant(Vector3d(0, 1, -10), Vector3d::Zero(), 1e-4));
  EXPECT_LT(x.R_W_B.log().norm(), 1e-9);
  EXPECT_LT((x.p_W_B - Vector3d(0, 0.5, 0)).norm(), 1e-9);
  EXPECT_LT((x.v_W - Vector3d(0, 1, 0)).norm(), 1e-9);
}

TEST(GtsamCases, Case4_PredictRotation) {
  const NavState<double> x =
      PredictFromRest(LongConstant(Vector3d(0, 0, -10), Vector3d(0, 0, M_PI / 10), 1e-4));
  EXPECT_LT(RotErr(x.R_W_B, Rz(M_PI / 10)), 1e-9);
  EXPECT_LT(x.p_W_B.norm(), 1e-9);
  EXPECT_LT(x.v_W.norm(), 1e-9);
}

TEST(GtsamCases, Case4_PredictArbitrary) {
  const double c = M_PI / 10;
  const NavState<double> x =
      PredictFromRest(LongConstant(Vector3d(0.1, 0.2, -10), Vector3d(c, c, c), 0.0));
  Matrix3d R;
  R << 0.903715275, -0.250741668, 0.347026393, 0.347026393, 0.903715275, -0.250741668, -0.250741668,
      0.347026393, 0.903715275;
  EXPECT_LT((x.R_W_B.matrix() - R).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_LT((x.p_W_B - Vector3d(-0.516077031, 0.57842919, 0.0876478403)).cwiseAbs().maxCoeff(),
            1e-7);
  EXPECT_LT((x.v_W - Vector3d(-1.62337767, 1.57954409, 0.343833571)).cwiseAbs().maxCoeff(), 1e-7);
}

// ---------------------------------------------------------------------------
// Case 5: factor error.
TEST(GtsamCases, Case5_ErrorAndJacobians) {
  // RzRyRx(x, y, z): roll x, pitch y, yaw z, R = Rz(z) Ry(y) Rx(x).
  const Matrix3d R1 = Rz(M_PI / 4) * Ry(M_PI / 6) * Rx(M_PI / 12);
  const Matrix3d R2 = Rz(M_PI / 4) * Ry(M_PI / 6) * Rx(M_PI / 12 + M_PI / 100);
  const Vector3d p1(5, 1, 0), p2(5.5, 1, 0), v1(0.5, 0, 0), v2(0.5, 0, 0);
  const Vector3d a = R1.transpose() * (-kGravityDown);
  ImuPreintegrator pre(ImuBias(), GtsamParams(), StepScheme::kEuler);
  pre.IntegrateConstant(a, Vector3d(M_PI / 100, 0, 0), 1.0);
  const PreintegratedImu p = pre.Get();
  Eigen::Matrix<double, 9, 1> r;
  const Vector3d z = Vector3d::Zero();
  ASSERT_TRUE(PreintegrationResidual<double>(p, kGravityDown, SO3d(R1), p1, v1, SO3d(R2), p2, v2, z,
                                             z, 0.0, &r));
  EXPECT_LT(r.norm(), 1e-9);
  // predict(state1) == state2.
  NavState<double> x1;
  x1.R_W_B = SO3d(R1);
  x1.p_W_B = p1;
  x1.v_W = v1;
  const NavState<double> x2 = PredictState<double>(p, kGravityDown, x1, z, z, 0.0);
  EXPECT_LT(RotErr(x2.R_W_B, R2), 1e-9);
  EXPECT_LT((x2.p_W_B - p2).norm(), 1e-9);
  EXPECT_LT((x2.v_W - v2).norm(), 1e-9);
  // v2 + (0.1, 0.1, 0.1): GTSAM expects e_v = (-0.0724744871, -0.040715657,
  // -0.151952901) (tol 1e-2). Our r_v = R1^T (v2 + d - ...) - dv has the
  // opposite sign; it is exactly +R1^T d.
  const Vector3d d(0.1, 0.1, 0.1);
  ASSERT_TRUE(PreintegrationResidual<double>(p, kGravityDown, SO3d(R1), p1, v1, SO3d(R2), p2,
                                             Vector3d(v2 + d), z, z, 0.0, &r));
  const Vector3d gtsam_ev(-0.0724744871, -0.040715657, -0.151952901);
  EXPECT_LT((r.segment<3>(3) + gtsam_ev).cwiseAbs().maxCoeff(), 1e-2);
  EXPECT_LT((r.segment<3>(3) - R1.transpose() * d).norm(), 1e-12);
  EXPECT_LT(r.segment<3>(0).norm(), 1e-9);
  EXPECT_LT(r.segment<3>(6).norm(), 1e-9);
}

// ---------------------------------------------------------------------------
// Case 6: bias-Jacobian recipe, numeric derivatives at b = 0.
PreintegratedImu SomeMeasurements(const ImuBias& b, StepScheme scheme) {
  ImuPreintegrator pre(b, GtsamParams(), scheme);
  for (int k = 0; k < 2; ++k)
    pre.IntegrateConstant(Vector3d(0.1, 0, 0), Vector3d(M_PI / 100, 0, 0), 0.01);
  for (int k = 0; k < 99; ++k) {
    pre.IntegrateConstant(Vector3d(0.05, 0.09, 0.01),
                          Vector3d(M_PI / 100, 3 * M_PI / 100, 2 * M_PI / 100), 0.01);
  }
  return pre.Get();
}

TEST(GtsamCases, Case6_BiasJacobiansNumeric) {
  for (StepScheme scheme : {StepScheme::kEuler, StepScheme::kExact}) {
    const PreintegratedImu p0 = SomeMeasurements(ImuBias(), scheme);
    // Central differences, h = 1e-5: truncation ~ h^2 T^3 |w|... < 1e-10,
    // rounding eps/h ~ 2e-11. GTSAM's tolerances are 1e-9 (accel) and 1e-3
    // (gyro, their Jacobians are approximate); ours are exact derivatives of
    // the discrete scheme, so 1e-8 is used for all.
    const double h = 1e-5;
    for (int k = 0; k < 6; ++k) {
      ImuBias bp, bm;
      (k < 3 ? bp.accel[k] : bp.gyro[k - 3]) = h;
      (k < 3 ? bm.accel[k] : bm.gyro[k - 3]) = -h;
      const PreintegratedImu pp = SomeMeasurements(bp, scheme), pm = SomeMeasurements(bm, scheme);
      const Vector3d dth = (pm.dR.inverse() * pp.dR).log() / (2 * h);
      const Vector3d dv = (pp.dv - pm.dv) / (2 * h), dp = (pp.dp - pm.dp) / (2 * h);
      if (k < 3) {
        EXPECT_LT(dth.norm(), 1e-9);
        EXPECT_LT((dv - p0.dv_dba.col(k)).norm(), 1e-8);
        EXPECT_LT((dp - p0.dp_dba.col(k)).norm(), 1e-8);
      } else {
        EXPECT_LT((dth - p0.dR_dbg.col(k - 3)).norm(), 1e-8);
        EXPECT_LT((dv - p0.dv_dbg.col(k - 3)).norm(), 1e-8);
        EXPECT_LT((dp - p0.dp_dbg.col(k - 3)).norm(), 1e-8);
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Case 7: covariance Monte Carlo recipe (testImuFactorCovariance.cpp).
TEST(GtsamCases, Case7_CovarianceMonteCarlo) {
  ImuNoiseParams params;
  params.accel_noise_density = Vector3d(0.02, 0.08, 0.15);
  params.gyro_noise_density = Vector3d(0.01, 0.04, 0.08);
  params.integration_variance = 0.0;
  params.accel_bias_random_walk = Vector3d(0.02, 0.05, 0.10);
  params.gyro_bias_random_walk = Vector3d(0.01, 0.03, 0.06);
  const Vector3d a(0.3, -0.2, 9.7), w(0.15, -0.10, 1.0);
  const int steps = 60;
  const double dt = 0.02;
  auto run = [&](std::mt19937_64* rng) {
    ImuPreintegrator pre(ImuBias(), params, StepScheme::kEuler);
    std::normal_distribution<double> n01;
    for (int k = 0; k < steps; ++k) {
      Vector3d na, ng;
      for (int i = 0; i < 3; ++i) {
        na[i] = rng ? params.accel_noise_density[i] / std::sqrt(dt) * n01(*rng) : 0.0;
        ng[i] = rng ? params.gyro_noise_density[i] / std::sqrt(dt) * n01(*rng) : 0.0;
      }
      pre.IntegrateConstant(a + na, w + ng, dt);
    }
    return pre.Get();
  };
  const PreintegratedImu p0 = run(nullptr);
  std::mt19937_64 rng(2384);
  const int N = 5000;
  Matrix9d S = Matrix9d::Zero();
  for (int m = 0; m < N; ++m) {
    const PreintegratedImu p = run(&rng);
    Eigen::Matrix<double, 9, 1> e;
    e << (p0.dR.inverse() * p.dR).log(), p.dv - p0.dv, p.dp - p0.dp;
    S += e * e.transpose();
  }
  S /= N;
  const double rel = (S - p0.cov).norm() / p0.cov.norm();
  // GTSAM's bound.
  EXPECT_LT(rel, 0.12);
  // Ours: for Gaussian errors E|S - C|_F^2 = (|C|_F^2 + tr(C)^2) / N; 3x the
  // rms is far in the tail of that (concentrated) distribution.
  const double rms =
      std::sqrt((p0.cov.squaredNorm() + std::pow(p0.cov.trace(), 2)) / N) / p0.cov.norm();
  std::printf("case 7: relative Frobenius error %.4f (expected rms %.4f)\n", rel, rms);
  EXPECT_LT(rel, 3 * rms);
  // Combined variant: bias random walk sigma * sqrt(dt) per step over 60 steps.
  const double T = steps * dt;
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(p0.bias_rw_cov(i, i), std::pow(params.accel_bias_random_walk[i], 2) * T,
                1e-10 * p0.bias_rw_cov(i, i));
    EXPECT_NEAR(p0.bias_rw_cov(3 + i, 3 + i), std::pow(params.gyro_bias_random_walk[i], 2) * T,
                1e-10 * p0.bias_rw_cov(3 + i, 3 + i));
  }
}

}  // namespace
}  // namespace pt

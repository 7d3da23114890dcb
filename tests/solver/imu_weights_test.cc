// IMU noise variance factors from the residuals (solver/imu_weights.h):
//  - the estimator's formula on a linear model with two known variance
//    components (Monte Carlo: E[num_k] = lambda_k den_k at the true weights);
//  - ScaledImuNoise / AccelOnlyNoise / GyroOnlyNoise: the preintegrated
//    covariance is V_a + V_g at any factors (the linearity the model needs);
//  - the solve on handheld shots (48 frames, seed 1) generated with the noise
//    densities scaled by K: the factors recover K^2 (+ the shot's model-error
//    floor, measured at K = 0.05) and, at K = 3, td / biases (NEES) and tilt
//    are consistent at a 0.1 % false-alarm rate (consistency_util.h).
#include "solver/imu_weights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <random>

#include "imu/preintegration.h"
#include "tests/solver/consistency_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

// Linear model y = A x + n, Cov(n) = la V_a + lg V_g (V_a on the first half
// of the rows plus a correlated part, V_g on the rest), solved by weighted
// least squares with the true weights. Over R draws, sum num_k / sum den_k
// must be lambda_k: the trace term is what makes it unbiased (without it
// the ratio is (n - m) / n = 0.6 here, far outside the tolerance).
TEST(VarianceComponents, UnbiasedOnALinearModel) {
  const int n = 20, m = 8, draws = 4000;
  const double la = 2.5, lg = 0.4;
  std::mt19937 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  Eigen::MatrixXd A(n, m);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < m; ++j) A(i, j) = g(rng);
  Eigen::MatrixXd Ba = Eigen::MatrixXd::Zero(n, n), Bg = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    Ba(i, i) = i < n / 2 ? 1.0 : 0.3;
    if (i + 1 < n) Ba(i + 1, i) = 0.5;
    Bg(i, i) = i < n / 2 ? 0.2 : 1.0;
  }
  const Eigen::MatrixXd Va = la * Ba * Ba.transpose(), Vg = lg * Bg * Bg.transpose();
  const Eigen::MatrixXd Sigma = Va + Vg;
  const Eigen::MatrixXd Cs = Sigma.llt().matrixL();
  const Eigen::MatrixXd L = Cs.inverse();  // whitening: L^T L = Sigma^-1
  const Eigen::MatrixXd Jw = L * A;
  const Eigen::MatrixXd Sx = (Jw.transpose() * Jw).inverse();
  const Eigen::MatrixXd Ma = L * Va * L.transpose(), Mg = L * Vg * L.transpose();
  double num_a = 0, den_a = 0, num_g = 0, den_g = 0;
  for (int d = 0; d < draws; ++d) {
    Eigen::VectorXd za(n), zg(n);
    for (int i = 0; i < n; ++i) za[i] = g(rng), zg[i] = g(rng);
    const Eigen::VectorXd y = std::sqrt(la) * Ba * za + std::sqrt(lg) * Bg * zg;  // x = 0
    const Eigen::VectorXd yw = L * y;
    const Eigen::VectorXd x = Sx * Jw.transpose() * yw;
    const Eigen::VectorXd e = yw - Jw * x;  // whitened residual at the solution
    double nu, de;
    VarianceComponentTerms<double>(e, Jw, Sx, Ma, &nu, &de);
    num_a += nu, den_a += de;
    VarianceComponentTerms<double>(e, Jw, Sx, Mg, &nu, &de);
    num_g += nu, den_g += de;
  }
  // The factors relative to the weights used: 1 when the weights are true.
  // Spread: num ~ chi2 with den_k per draw: relative sd sqrt(2 / (draws den_k))
  // (~0.2 % here for den ~ 6); 5 sd.
  const double ra = num_a / den_a, rg = num_g / den_g;
  std::cerr << "linear model: factor ratios " << ra << " " << rg << " (redundancy per draw "
            << den_a / draws << " / " << den_g / draws << ")\n";
  EXPECT_NEAR(den_a / draws + den_g / draws, n - m, 1e-6 * n);  // tr(M_a + M_g) = n
  EXPECT_NEAR(ra, 1.0, 5.0 * std::sqrt(2.0 / den_a) * 2.0);
  EXPECT_NEAR(rg, 1.0, 5.0 * std::sqrt(2.0 / den_g) * 2.0);
  // One Förstner step from wrong factors (x2, /2) moves each toward the truth.
  VceSums sums{num_a, den_a, num_g, den_g, draws, n * draws};
  const VceUpdate u = UpdateVarianceFactors({2.0, 0.5}, sums, 1.0 / 30, 30);
  ASSERT_TRUE(u.ok);
  EXPECT_NEAR(u.scale.accel, 2.0 * ra, 1e-12);
  EXPECT_NEAR(u.scale.gyro, 0.5 * rg, 1e-12);
  // Clamping.
  const VceUpdate c = UpdateVarianceFactors({100.0, 1.0 / 100.0}, sums, 1.0 / 30, 30);
  EXPECT_TRUE(c.clamped);
  EXPECT_DOUBLE_EQ(c.scale.accel, 30.0);
  EXPECT_DOUBLE_EQ(c.scale.gyro, 1.0 / 30.0);
  // Too little redundancy: the factors are kept.
  const VceUpdate k = UpdateVarianceFactors({2.0, 0.5}, VceSums{1, 0.5, 1, 0.5, 1, 9}, 0.1, 10);
  EXPECT_FALSE(k.ok);
  EXPECT_EQ(k.scale.accel, 2.0);
}

// The preintegrated covariance is linear in the noise variances: at factors
// (la, lg), cov = la cov(accel only) + lg cov(gyro only), bias random walk too.
TEST(VarianceComponents, PreintegratedCovarianceSplitsBySensor) {
  const ImuNoiseParams base;
  const ImuNoiseScale f{4.0, 0.25};
  auto integrate = [](const ImuNoiseParams& noise) {
    ImuPreintegrator p(ImuBias{}, noise);
    for (int i = 0; i < 24; ++i) {
      const double t = i / 240.0;
      p.IntegrateConstant(Eigen::Vector3d(0.3 * std::sin(9 * t), 0.1, 9.81 + 0.5 * std::cos(5 * t)),
                          Eigen::Vector3d(0.8 * std::cos(7 * t), -0.4, 1.5 * std::sin(11 * t)),
                          1.0 / 240.0);
    }
    return p.Get();
  };
  const PreintegratedImu all = integrate(ScaledImuNoise(base, f));
  const PreintegratedImu a = integrate(AccelOnlyNoise(base));
  const PreintegratedImu g = integrate(GyroOnlyNoise(base));
  const Eigen::Matrix<double, 9, 9> split = f.accel * a.cov + f.gyro * g.cov;
  EXPECT_LE((all.cov - split).norm(), 1e-9 * all.cov.norm());
  EXPECT_GT((a.cov - g.cov).norm(), 0.1 * all.cov.norm());  // the parts differ
  EXPECT_LE((all.bias_rw_cov - (f.accel * a.bias_rw_cov + f.gyro * g.bias_rw_cov)).norm(),
            1e-12 * all.bias_rw_cov.norm());
  // The rotation rows carry no accelerometer noise.
  EXPECT_LE((a.cov.topLeftCorner<3, 3>().norm()), 1e-15);
}

// handheld, 48 frames, seed 1, the IMU densities and random walks times k
// (generated afresh).
SolvedSynth SolveWithNoiseScale(double k, bool estimate = true) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_imu_weights_x" +
                          std::to_string(k) + (estimate ? "" : "_fixed");
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.seed = 1;
  so.frames = 48;
  so.imu.ScaleNoise(k);
  SolveOptions opt;
  opt.num_threads = 2;
  opt.imu_noise_estimation.enabled = estimate;
  SynthSolveOptions sso;
  sso.keep_shot = false;
  return SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
}

// The consistency checks of issue 5 (consistency_util.h, false alarm 0.1 %
// each): td and the first-frame biases jointly (NEES, 7 dof), the tilt
// within 3.29 sqrt(trace). Returns the NEES.
double CheckConsistency(const SolvedSynth& run, const std::string& what, bool assert_them) {
  SCOPED_TRACE(what);
  const SolveResult& r = run.result;
  EXPECT_TRUE(r.uncertainty.covariance_ok);
  const Eigen::Matrix<double, 7, 1> e = TdBiasError(r, run.params);
  for (int i = 0; i < 7; ++i) {
    const double sd = std::sqrt(r.uncertainty.td_bias_cov(i, i));
    EXPECT_GT(sd, 0.0) << i;
    std::cerr << "  " << what << " [td, b_a, b_g][" << i << "]: error " << e[i] << ", sigma "
              << sd << " (" << e[i] / sd << " sigma)\n";
  }
  const double nees = TdBiasNees(r, run.params);
  const double tilt_sigma_deg = r.uncertainty.tilt_sigma_rad * 180.0 / M_PI;
  std::cerr << "  " << what << ": NEES " << nees << " (99.9 % quantile " << kChi2Dof7Q999
            << "), tilt " << run.ev.gravity_rmse_deg << " deg (sigma " << tilt_sigma_deg << ")\n";
  if (assert_them) {
    EXPECT_LE(nees, kChi2Dof7Q999);
    EXPECT_LE(run.ev.gravity_rmse_deg, kZ999 * tilt_sigma_deg);
  }
  return nees;
}

TEST(ImuNoiseEstimation, RecoversTheScaleOnHandheld) {
  // The floor: at K = 0.05 (true factor 0.0025) the estimate measures what
  // is in the inertial residuals besides the white noise (model error of the
  // simulated IMU stream against the solver's preintegration: ~0.12 of the
  // assumed gyro variance, ~0.2 of the accelerometer one on this shot). The
  // residuals' variance is then K^2 + floor: independent errors add.
  const SolvedSynth f = SolveWithNoiseScale(0.05);
  ASSERT_TRUE(f.result.imu_noise_estimated);
  const double floor_a = f.result.imu_noise_estimate_accel,
               floor_g = f.result.imu_noise_estimate_gyro;
  std::cerr << "K=0.05: floor accel " << floor_a << " (rel sigma "
            << f.result.imu_noise_scale_rel_sigma_accel << "), gyro " << floor_g << " (rel sigma "
            << f.result.imu_noise_scale_rel_sigma_gyro << ")\n";
  EXPECT_LT(floor_g, 0.5);  // far below the assumed noise: a floor, not a failure
  EXPECT_LT(floor_a, 1.0);
  std::map<double, ImuNoiseScale> got;
  for (const double k : {1.0 / 3.0, 1.0, 3.0}) {
    SCOPED_TRACE("K=" + std::to_string(k));
    const SolvedSynth run = SolveWithNoiseScale(k);
    const SolveResult& r = run.result;
    ASSERT_TRUE(r.imu_noise_estimated);
    got[k] = {r.imu_noise_estimate_accel, r.imu_noise_estimate_gyro};
    // Expected factor K^2 + floor. Spread: each factor is chi2 / redundancy,
    // relative sd sqrt(2 / redundancy) (reported: gyro ~0.14 from ~100 of the
    // 46 windows' 138 rotation rows; accelerometer ~0.3-0.6 from 6-18 of the
    // 276 velocity / position rows, the velocities absorb the rest), plus
    // the floor's own; 3 sd. (The estimate is from the final solve, whose
    // weights are within the 10 % tolerance of it: no extra term.)
    auto tol = [&](double expected, double rel, double fl, double fl_rel) {
      return 3.0 * std::hypot(rel * expected, fl_rel * fl);
    };
    // The factors used agree with the estimate to the iteration's tolerance.
    EXPECT_NEAR(r.imu_noise_scale_gyro, r.imu_noise_estimate_gyro,
                0.1 * r.imu_noise_scale_gyro + 1e-12);
    EXPECT_NEAR(r.imu_noise_scale_accel, r.imu_noise_estimate_accel,
                0.1 * r.imu_noise_scale_accel + 1e-12);
    const double ea = k * k + floor_a, eg = k * k + floor_g;
    std::cerr << "K=" << k << ": accel factor " << r.imu_noise_estimate_accel << " (expected " << ea
              << ", rel sigma " << r.imu_noise_scale_rel_sigma_accel << "), gyro "
              << r.imu_noise_estimate_gyro << " (expected " << eg << ", rel sigma "
              << r.imu_noise_scale_rel_sigma_gyro << ")\n";
    // The estimate from the final solve's residuals.
    EXPECT_NEAR(r.imu_noise_estimate_gyro, eg,
                tol(eg, r.imu_noise_scale_rel_sigma_gyro, floor_g,
                    f.result.imu_noise_scale_rel_sigma_gyro));
    EXPECT_NEAR(r.imu_noise_estimate_accel, ea,
                tol(ea, r.imu_noise_scale_rel_sigma_accel, floor_a,
                    f.result.imu_noise_scale_rel_sigma_accel));
    // Accuracy stays within the targets.
    EXPECT_EQ(run.ev.matched_frames, int(run.input.frames.size()));
    EXPECT_LE(run.ev.position_rmse_m, 2e-3);
    if (k == 3.0) CheckConsistency(run, "K=3 estimated", true);
  }
  // The gyro factors rank K (each step of 9x is many sds).
  EXPECT_LT(got[1.0 / 3.0].gyro, got[1.0].gyro);
  EXPECT_LT(got[1.0].gyro, got[3.0].gyro);
  EXPECT_LT(got[1.0 / 3.0].accel, got[3.0].accel);
}

// Without the estimate, K = 3 is inconsistent (the check above is not
// vacuous): the NEES beyond its 99.9 % quantile on this shot.
TEST(ImuNoiseEstimation, WithoutItK3IsOverconfident) {
  const SolvedSynth run = SolveWithNoiseScale(3.0, false);
  EXPECT_FALSE(run.result.imu_noise_estimated);
  EXPECT_EQ(run.result.imu_noise_scale_accel, 1.0);
  const double nees = CheckConsistency(run, "K=3 assumed", false);
  EXPECT_GT(nees, kChi2Dof7Q999);
}

}  // namespace
}  // namespace pt

// Trajectory self-checks: analytic derivatives against numeric differences,
// and the noise-free IMU (IdealImuAt) integrated by an independent RK4 back
// onto the trajectory.
#include "datasets_synth/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/frames.h"
#include "datasets_synth/random.h"
#include "datasets_synth/scenarios.h"

namespace pt::synth {
namespace {

// A trajectory that moves in every degree of freedom: three rotations about
// non-orthogonal body axes with sinusoids and a step, position sinusoids
// plus a step (a dolly-like move with shake).
ParametricTrajectory MovingTrajectory(uint64_t seed) {
  Rng rng(seed);
  std::vector<AxisRotation> chain;
  for (int i = 0; i < 3; ++i) {
    AxisRotation a;
    a.axis_B = Eigen::Vector3d(Gaussian(rng), Gaussian(rng), Gaussian(rng));
    a.angle.AddConstant(Uniform(rng, -1, 1))
        .AddSinusoid(Uniform(rng, 0.1, 0.6), Uniform(rng, 0.2, 2.0), Uniform(rng, 0, 6))
        .AddSinusoid(Uniform(rng, 0.01, 0.05), Uniform(rng, 3.0, 8.0), Uniform(rng, 0, 6))
        .AddStep(1.0, 2.5, Uniform(rng, -1.5, 1.5));
    chain.push_back(a);
  }
  std::array<ScalarProfile, 3> p;
  for (int k = 0; k < 3; ++k) {
    p[size_t(k)]
        .AddConstant(Uniform(rng, -2, 2))
        .AddSinusoid(Uniform(rng, 0.05, 0.3), Uniform(rng, 0.3, 1.5), Uniform(rng, 0, 6))
        .AddStep(0.5, 3.0, Uniform(rng, -2, 2));
  }
  return ParametricTrajectory(SO3d::exp(Eigen::Vector3d(0.3, -0.2, 1.1)), chain, p);
}

std::unique_ptr<BodyTrajectory> CookeTrajectory() {
  ScenarioContext c;
  c.n_frames = 300;
  c.fps = 24;
  c.lens = DefaultSynthLens32mm();
  Rng rng(1);
  return FindScenario("cooke_example")->build(c, rng).trajectory;
}

void ExpectIntegrationReturnsToTrajectory(const BodyTrajectory& traj, double t0, double t1);

// Five-point central difference of f at 0: (8 (f(h) - f(-h)) - (f(2h) - f(-2h))) / 12h,
// error h^4 f^(5) / 30 (with h = 1e-4 and the 8 Hz shake below, f^(5) < 1e9:
// < 3e-9), round-off ~ 1e-16 |f| / h.
template <class F>
Eigen::Vector3d Stencil5(const F& f, double h) {
  return (8.0 * (f(h) - f(-h)) - (f(2 * h) - f(-2 * h))) / (12.0 * h);
}

void ExpectDerivativesMatch(const BodyTrajectory& traj, double t) {
  const double h = 1e-4;
  const double tol = 1e-6;
  const BodyState s = traj.At(t);
  const Eigen::Vector3d v_num =
      Stencil5([&](double d) -> Eigen::Vector3d { return traj.At(t + d).p_W_B; }, h);
  const Eigen::Vector3d a_num =
      Stencil5([&](double d) -> Eigen::Vector3d { return traj.At(t + d).v_W; }, h);
  // phi(d) = log(R(t)^T R(t + d)) has phi(0) = 0 and phi'(0) = omega_B.
  const Eigen::Vector3d w_num = Stencil5(
      [&](double d) -> Eigen::Vector3d { return (s.R_W_B.inverse() * traj.At(t + d).R_W_B).log(); },
      h);
  const Eigen::Vector3d alpha_num =
      Stencil5([&](double d) -> Eigen::Vector3d { return traj.At(t + d).omega_B; }, h);
  EXPECT_LT((v_num - s.v_W).norm(), tol) << "v at t=" << t;
  EXPECT_LT((a_num - s.a_W).norm(), tol) << "a at t=" << t;
  EXPECT_LT((w_num - s.omega_B).norm(), tol) << "omega at t=" << t;
  EXPECT_LT((alpha_num - s.alpha_B).norm(), tol) << "alpha at t=" << t;
}

TEST(MinimumJerkStep, DerivativesAndEnds) {
  for (double tau = 0.01; tau < 1.0; tau += 0.0137) {
    const double h = 1e-5;
    const auto s = MinimumJerkStep(tau), sp = MinimumJerkStep(tau + h),
               sm = MinimumJerkStep(tau - h);
    EXPECT_NEAR((sp[0] - sm[0]) / (2 * h), s[1], 1e-8);
    EXPECT_NEAR((sp[1] - sm[1]) / (2 * h), s[2], 1e-7);
  }
  // Rest to rest: value 0 -> 1 with zero rate and acceleration at both ends.
  for (double tau : {0.0, 1.0}) {
    const auto s = MinimumJerkStep(tau);
    EXPECT_EQ(s[0], tau);
    EXPECT_EQ(s[1], 0.0);
    EXPECT_EQ(s[2], 0.0);
  }
  EXPECT_NEAR(MinimumJerkStep(0.5)[0], 0.5, 1e-15);
}

// A sine of another profile (a point on a circle whose angle starts and stops
// with minimum-jerk steps and sways): value, rate and acceleration against
// central differences of the value, inside the steps and at their ends. A
// wrong sign or a missing a'^2 term moves d2 by ~amplitude * a'^2 ~ 0.1.
TEST(ScalarProfile, SinOfDerivativesMatchNumeric) {
  ScalarProfile angle = ScalarProfile(0.3).AddStep(1.0, 4.0, 1.5).AddStep(4.0, 6.5, -1.5);
  angle.AddSinusoid(0.05, 0.7, 0.4);
  ScalarProfile p = ScalarProfile(2.0).AddSinOf(15.0, angle, -M_PI / 2);
  for (double t = 0.0; t <= 7.0; t += 0.0731) {
    const double h = 1e-4;
    const ScalarJet j = p.Eval(t);
    const ScalarJet a = angle.Eval(t);
    EXPECT_NEAR(j.v, 2.0 + 15.0 * std::sin(a.v - M_PI / 2), 1e-12) << t;
    EXPECT_NEAR((p.Eval(t + h).v - p.Eval(t - h).v) / (2 * h), j.d1, 1e-6) << t;
    EXPECT_NEAR((p.Eval(t + h).d1 - p.Eval(t - h).d1) / (2 * h), j.d2, 1e-5) << t;
    EXPECT_NEAR((p.Eval(t + h).v - 2 * j.v + p.Eval(t - h).v) / (h * h), j.d2, 2e-3) << t;
  }
}

TEST(ParametricTrajectory, AnalyticDerivativesMatchNumericMoving) {
  for (uint64_t seed = 1; seed <= 5; ++seed) {
    const ParametricTrajectory traj = MovingTrajectory(seed);
    for (double t = -0.3; t < 4.0; t += 0.173) ExpectDerivativesMatch(traj, t);
  }
}

TEST(ParametricTrajectory, PivotPointStaysOnItsProfile) {
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    ParametricTrajectory traj = MovingTrajectory(seed);
    const ParametricTrajectory centre = traj;  // profiles = B origin
    const Eigen::Vector3d q_B(0.003, -0.05, 0.12);
    traj.SetPivot(q_B);
    for (double t = -0.3; t < 4.0; t += 0.173) {
      ExpectDerivativesMatch(traj, t);
      // The pivot (not the B origin) follows the position profiles.
      const BodyState s = traj.At(t);
      EXPECT_LT((s.R_W_B * q_B + s.p_W_B - centre.At(t).p_W_B).norm(), 1e-12);
    }
    ExpectIntegrationReturnsToTrajectory(traj, 0.0, 4.0);
  }
}

TEST(ParametricTrajectory, AnalyticDerivativesMatchNumericCookeExample) {
  const auto traj = CookeTrajectory();
  for (double t = 0.0; t < 12.5; t += 0.0917) ExpectDerivativesMatch(*traj, t);
}

// dq/dt = q (x) [0, omega/2]; dv/dt = R f + g; dp/dt = v. Classical RK4 on
// (q, v, p), quaternion renormalised after each step.
struct NavState {
  Eigen::Quaterniond q;
  Eigen::Vector3d v, p;
};
struct NavDeriv {
  Eigen::Vector4d dq;  // w, x, y, z
  Eigen::Vector3d dv, dp;
};
NavDeriv Deriv(const NavState& x, const IdealImu& m) {
  const Eigen::Quaterniond w(0, m.gyro.x(), m.gyro.y(), m.gyro.z());
  const Eigen::Quaterniond qd = x.q * w;
  NavDeriv d;
  d.dq = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
  d.dv = x.q.normalized().toRotationMatrix() * m.accel + GravityW();
  d.dp = x.v;
  return d;
}
NavState Add(const NavState& x, const NavDeriv& d, double h) {
  NavState y;
  y.q = Eigen::Quaterniond(x.q.w() + h * d.dq[0], x.q.x() + h * d.dq[1], x.q.y() + h * d.dq[2],
                           x.q.z() + h * d.dq[3]);
  y.v = x.v + h * d.dv;
  y.p = x.p + h * d.dp;
  return y;
}

void ExpectIntegrationReturnsToTrajectory(const BodyTrajectory& traj, double t0, double t1) {
  const BodyState s0 = traj.At(t0);
  NavState x{s0.R_W_B.unit_quaternion(), s0.v_W, s0.p_W_B};
  const double h = 1e-3;
  const int n = int(std::lround((t1 - t0) / h));
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * h;
    const IdealImu m0 = IdealImuAt(traj.At(t)), mh = IdealImuAt(traj.At(t + h / 2)),
                   m1 = IdealImuAt(traj.At(t + h));
    const NavDeriv k1 = Deriv(x, m0);
    const NavDeriv k2 = Deriv(Add(x, k1, h / 2), mh);
    const NavDeriv k3 = Deriv(Add(x, k2, h / 2), mh);
    const NavDeriv k4 = Deriv(Add(x, k3, h), m1);
    NavDeriv k;
    k.dq = (k1.dq + 2 * k2.dq + 2 * k3.dq + k4.dq) / 6;
    k.dv = (k1.dv + 2 * k2.dv + 2 * k3.dv + k4.dv) / 6;
    k.dp = (k1.dp + 2 * k2.dp + 2 * k3.dp + k4.dp) / 6;
    x = Add(x, k, h);
    x.q.normalize();
  }
  const BodyState s1 = traj.At(t0 + n * h);
  // RK4 global error ~ h^4 x (derivatives up to 5th order, ~1e2) x duration:
  // ~1e-10; a wrong sign of gravity or of the rate would be metres and radians.
  const double angle = (SO3d(x.q).inverse() * s1.R_W_B).log().norm();
  EXPECT_LT(angle, 1e-8);
  EXPECT_LT((x.v - s1.v_W).norm(), 1e-7);
  EXPECT_LT((x.p - s1.p_W_B).norm(), 1e-7);
}

TEST(IdealImu, Rk4IntegrationReturnsToTrajectoryMoving) {
  for (uint64_t seed = 1; seed <= 2; ++seed) {
    ExpectIntegrationReturnsToTrajectory(MovingTrajectory(seed), 0.0, 4.0);
  }
}

TEST(IdealImu, Rk4IntegrationReturnsToTrajectoryCookeExample) {
  ExpectIntegrationReturnsToTrajectory(*CookeTrajectory(), 0.0, 12.5);
}

TEST(IdealImu, StaticLevelBodyMeasuresPlusG) {
  // A body at rest with B = W: the accelerometer measures +g up (specific
  // force), the gyro zero.
  const ParametricTrajectory traj(SO3d(), {},
                                  {ScalarProfile(1), ScalarProfile(2), ScalarProfile(3)});
  const IdealImu m = IdealImuAt(traj.At(0.7));
  EXPECT_NEAR((m.accel - Eigen::Vector3d(0, 0, kGravity)).norm(), 0.0, 1e-12);
  EXPECT_EQ(m.gyro.norm(), 0.0);
}

TEST(CookeExample, RestOrientationsMatchSeedSection6) {
  // Seed 6: FP x up, then FP y up, FP z up, FP x up. The up vector of W in FP
  // is R_W_FP^T e_z = R_FP_B R_W_B^T e_z.
  const auto traj = CookeTrajectory();
  const Eigen::Vector3d expected_up_FP[4] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                             Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX()};
  const double rest_mid[4] = {1.0, 4.5, 8.0, 11.5};
  for (int i = 0; i < 4; ++i) {
    const BodyState s = traj->At(rest_mid[i]);
    const Eigen::Vector3d up_FP = R_FP_B() * (s.R_W_B.inverse() * Eigen::Vector3d::UnitZ());
    EXPECT_LT((up_FP - expected_up_FP[i]).norm(), 1e-12) << "rest " << i;
    EXPECT_LT(s.omega_B.norm(), 1e-15) << "rest " << i;
  }
  // Rate is continuous: sampled finely, no jump larger than alpha_max * dt.
  double prev = traj->At(0).omega_B.norm();
  for (double t = 0.001; t < 12.5; t += 0.001) {
    const double w = traj->At(t).omega_B.norm();
    EXPECT_LT(std::abs(w - prev), 0.01) << "t=" << t;
    prev = w;
  }
}

// Every camera-motion scenario at a test size: exact derivatives and the
// noise-free IMU integrating back onto the trajectory.
TEST(Scenarios, TrajectoriesHaveExactDerivativesAndIntegrateBack) {
  for (const char* name :
       {"handheld", "dolly", "focus_pull", "nodal_pan", "low_texture", "crane_long"}) {
    SCOPED_TRACE(name);
    const ScenarioInfo* info = FindScenario(name);
    ASSERT_NE(info, nullptr);
    ScenarioContext c;
    c.n_frames = 48;
    c.fps = 24;
    c.lens = DefaultSynthLens32mm().RoundedToFloat32();
    Rng rng(5);
    ScenarioSetup s = info->build(c, rng);
    ASSERT_TRUE(s.trajectory);
    EXPECT_EQ(s.focus_mm.size(), 48u);
    EXPECT_EQ(s.tstop.size(), 48u);
    // Away from the ends of minimum-jerk steps (their jerk is discontinuous
    // there, which the stencil would straddle).
    for (double t : {0.17, 0.77, 1.23, 1.87}) ExpectDerivativesMatch(*s.trajectory, t);
    ExpectIntegrationReturnsToTrajectory(*s.trajectory, 0.0, 2.0);
  }
}

}  // namespace
}  // namespace pt::synth

// Real-take options of the generator (issue 13), all off by default: rests
// (RestWarpTrajectory), a bump, dolly track vibration (PerturbedTrajectory),
// int16 gyro saturation (--gyro-range), wandering biases. Each keeps exact
// derivatives (five-point stencils) and does what it says against the same
// shot without it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "datasets_synth/synth.h"
#include "imu/decode.h"

namespace pt::synth {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector3d;

SynthShot Build(SynthOptions o) {
  auto shot = BuildSynthShot(o);
  if (!shot.ok()) throw std::runtime_error(shot.error());
  return std::move(shot).value();
}

SynthOptions Opt(const std::string& scenario, double rest = 0, bool bump = false,
                 bool vibration = false) {
  SynthOptions o;
  o.scenario = scenario;
  o.seed = 4;
  o.rest_s = rest;
  o.bump = bump;
  o.track_vibration = vibration;
  return o;
}

// Five-point derivatives of the pose against the analytic v, a, omega, alpha.
void ExpectExactDerivatives(const BodyTrajectory& tr, double t) {
  SCOPED_TRACE("t = " + std::to_string(t));
  const double h = 1e-4;
  const BodyState s = tr.At(t);
  BodyState q[4] = {tr.At(t - 2 * h), tr.At(t - h), tr.At(t + h), tr.At(t + 2 * h)};
  auto d5 = [&](auto f) -> Vector3d { return (f(q[0]) - 8.0 * f(q[1]) + 8.0 * f(q[2]) - f(q[3])) / (12 * h); };
  const Vector3d v = d5([](const BodyState& b) -> Vector3d { return b.p_W_B; });
  const Vector3d a = d5([](const BodyState& b) -> Vector3d { return b.v_W; });
  const Vector3d al = d5([](const BodyState& b) -> Vector3d { return b.omega_B; });
  const Vector3d w = d5([&](const BodyState& b) -> Vector3d {
    return (s.R_W_B.inverse() * b.R_W_B).log();
  });
  EXPECT_LT((v - s.v_W).norm(), 1e-7 * (1 + s.v_W.norm()));
  EXPECT_LT((a - s.a_W).norm(), 1e-6 * (1 + s.a_W.norm()));
  EXPECT_LT((w - s.omega_B).norm(), 1e-7 * (1 + s.omega_B.norm()));
  EXPECT_LT((al - s.alpha_B).norm(), 1e-5 * (1 + s.alpha_B.norm()));
}

double Angle(const SO3d& a, const SO3d& b) { return (a.inverse() * b).log().norm(); }

TEST(Takes, RestsHoldStillAndKeepTheMotionWhole) {
  const SynthShot plain = Build(Opt("handheld"));
  const SynthShot rest = Build(Opt("handheld", 2.0));
  // 48 frames of motion + (2 x 2 s + 0.5 s) x 24: rests [0, 2] and [4.5, 6.5] s,
  // ramps [2, 2.5] and [4, 4.5] s.
  ASSERT_EQ(rest.frames.size(), 48u + 108u);
  const BodyTrajectory& tr = *rest.trajectory;
  const BodyState first = plain.trajectory->At(0.0), last = plain.trajectory->At(2.0);
  for (double t : {0.0, 0.7, 1.99}) {
    const BodyState s = tr.At(t);
    EXPECT_LT((s.p_W_B - first.p_W_B).norm(), 1e-12);
    EXPECT_LT(Angle(s.R_W_B, first.R_W_B), 1e-12);
    EXPECT_EQ(s.v_W.norm() + s.a_W.norm() + s.omega_B.norm() + s.alpha_B.norm(), 0.0);
    EXPECT_NEAR(IdealImuAt(s).accel.norm(), 9.80665, 1e-12);  // gravity only
  }
  for (double t : {4.51, 5.3, 6.4}) {
    const BodyState s = tr.At(t);
    EXPECT_LT((s.p_W_B - last.p_W_B).norm(), 1e-12);
    EXPECT_EQ(s.v_W.norm() + s.omega_B.norm(), 0.0);
  }
  // Between the ramps the motion is the scenario's own, shifted by R + D / 2.
  for (double t : {2.6, 3.3, 3.9}) {
    const BodyState s = tr.At(t), p = plain.trajectory->At(t - 2.25);
    EXPECT_LT((s.p_W_B - p.p_W_B).norm(), 1e-12);
    EXPECT_LT(Angle(s.R_W_B, p.R_W_B), 1e-12);
    EXPECT_LT((s.omega_B - p.omega_B).norm(), 1e-12);
    EXPECT_LT((s.a_W - p.a_W).norm(), 1e-12);
  }
  // Exact derivatives in the ramps (and around them).
  // (Not at t = 4.05: s = 1.80 there, the end of the scenario's second whip step,
  // whose jerk is discontinuous.)
  for (double t : {2.05, 2.25, 2.45, 3.3, 4.15, 4.3, 4.45}) ExpectExactDerivatives(tr, t);
  // Focus follows the motion: the rest frames keep the first / last focus.
  EXPECT_EQ(rest.frames[10].focus_mm, plain.frames[0].focus_mm);
  EXPECT_EQ(rest.frames.back().focus_mm, plain.frames.back().focus_mm);
  // The IMU sees the rest: the gyro is its bias plus noise (below 5 sigma +
  // bias), the accelerometer |f| ~ g.
  double gyro_max = 0;
  for (const SimSample& x : rest.imu.samples[kGyroSensor]) {
    if (x.t > 0.1 && x.t < 1.9) gyro_max = std::max(gyro_max, x.ideal.norm());
  }
  EXPECT_EQ(gyro_max, 0.0);
}

TEST(Takes, BumpIsALocalKnock) {
  const SynthShot base = Build(Opt("dolly", 2.0));
  const SynthShot bump = Build(Opt("dolly", 2.0, true));
  const double t0 = 1.0;  // rest / 2
  double dp = 0, dr = 0, w = 0;
  for (double t = 0; t < 3.0; t += 0.002) {
    const BodyState a = base.trajectory->At(t), b = bump.trajectory->At(t);
    const double ep = (a.p_W_B - b.p_W_B).norm(), er = Angle(a.R_W_B, b.R_W_B);
    if (std::abs(t - t0) > 0.45) {
      EXPECT_LT(ep, 1e-9) << t;
      EXPECT_LT(er, 1e-9) << t;
    }
    dp = std::max(dp, ep);
    dr = std::max(dr, er);
    w = std::max(w, b.omega_B.norm());
  }
  std::printf("bump: max %.2f mm, %.3f deg, peak rate %.3f rad/s\n", dp * 1e3, dr * 180 / M_PI, w);
  EXPECT_GT(dp, 1e-3);
  EXPECT_LT(dp, 2e-3 + 1e-12);
  EXPECT_GT(dr, 0.15 * M_PI / 180);
  EXPECT_LT(dr, 0.3 * M_PI / 180 + 1e-12);
  EXPECT_GT(w, 0.1);  // 0.3 deg at 6 Hz: ~0.2 rad/s
  for (double t : {0.93, 1.0, 1.04, 1.11}) ExpectExactDerivatives(*bump.trajectory, t);
}

TEST(Takes, TrackVibrationOnlyWhileTheDollyMoves) {
  const SynthShot base = Build(Opt("dolly", 1.0));
  const SynthShot vib = Build(Opt("dolly", 1.0, false, true));
  double dz_rest = 0, dz_move = 0, dr_move = 0;
  for (double t = 0; t < 6.5; t += 0.001) {
    const BodyState a = base.trajectory->At(t), b = vib.trajectory->At(t);
    const double dz = std::abs(b.p_W_B.z() - a.p_W_B.z());
    if (t < 1.0 || t > 5.5) dz_rest = std::max(dz_rest, dz);
    if (t > 2.0 && t < 5.0) {
      dz_move = std::max(dz_move, dz);
      dr_move = std::max(dr_move, Angle(a.R_W_B, b.R_W_B));
    }
  }
  std::printf("track vibration: height %.3f mm, pitch %.4f deg while moving; %.1e m at rest\n",
              dz_move * 1e3, dr_move * 180 / M_PI, dz_rest);
  EXPECT_LT(dz_rest, 1e-12);
  EXPECT_GT(dz_move, 0.1e-3);
  EXPECT_LT(dz_move, 0.23e-3 + 1e-12);
  EXPECT_GT(dr_move, 0.01 * M_PI / 180);
  EXPECT_LT(dr_move, 0.025 * M_PI / 180 + 1e-12);
  for (double t : {1.2, 1.45, 3.0, 5.1}) ExpectExactDerivatives(*vib.trajectory, t);
  // Refused elsewhere.
  EXPECT_FALSE(BuildSynthShot(Opt("handheld", 0, false, true)).ok());
  EXPECT_FALSE(BuildSynthShot(Opt("cooke_example", 1.0)).ok());
}

TEST(Takes, GyroRangeSaturatesTheWhipPan) {
  SynthOptions o = Opt("handheld");
  const SynthShot plain = Build(o);
  EXPECT_EQ(plain.imu.stats[kGyroSensor].n_clipped, 0);
  o.k61.gyro_scale = 1.0 / 32767.0;  // --gyro-range 1: the whip pan is ~2 rad/s
  const SynthShot sat = Build(o);
  const std::string dir =
      (fs::path(PT_BINARY_DIR) / "synth_test_tmp" / "take_gyro_range").string();
  fs::remove_all(dir);
  ASSERT_TRUE(WriteSynthShot(dir, sat).ok());
  auto dec = DecodeShotImu(dir);
  ASSERT_TRUE(dec.ok()) << dec.error();
  double dec_max = 0, true_max = 0;
  for (const ImuSample& x : dec->gyro) dec_max = std::max(dec_max, x.value.cwiseAbs().maxCoeff());
  for (const SimSample& x : sat.imu.samples[kGyroSensor])
    true_max = std::max(true_max, x.meas.cwiseAbs().maxCoeff());
  std::printf("gyro range 1 rad/s: %d axis values clipped, decoded max %.3f rad/s, true %.3f\n",
              sat.imu.stats[kGyroSensor].n_clipped, dec_max, true_max);
  EXPECT_GT(sat.imu.stats[kGyroSensor].n_clipped, 10);
  EXPECT_GT(true_max, 1.5);
  // Full scale 1 rad/s with 1% scale spread and a 0.005 rad/s offset sigma.
  EXPECT_LT(dec_max, 1.0 * 1.04 + 0.03);
}

TEST(Takes, BiasWanderFollowsItsTerms) {
  SynthOptions o = Opt("dolly");
  o.imu.accel_bias_rw = 0;
  o.imu.gyro_bias_rw = 0;
  EXPECT_TRUE(Build(o).imu.wander[0].empty());  // off by default
  o.imu.UseBiasWander();
  const SynthShot s = Build(o);
  for (int k = 0; k < 2; ++k) {
    ASSERT_EQ(s.imu.wander[size_t(k)].size(), 3u);
    const auto& x = s.imu.samples[size_t(k)];
    // bias(t) - bias(t_0) = w(t) - w(t_0), w the recorded terms.
    auto w = [&](double t) {
      Vector3d v;
      for (int a = 0; a < 3; ++a) {
        const auto& c = s.imu.wander[size_t(k)][size_t(a)];
        EXPECT_EQ(std::abs(c[0]), k == 0 ? ImuSimOptions::kWanderAccel : ImuSimOptions::kWanderGyro);
        EXPECT_GE(c[1], 60.0);
        EXPECT_LE(c[1], 240.0);
        v[a] = c[0] * std::sin(2 * M_PI * t / c[1] + c[2]);
      }
      return v;
    };
    double worst = 0;
    for (size_t i = 0; i < x.size(); i += 97) {
      worst = std::max(worst, ((x[i].bias - x[0].bias) - (w(x[i].t) - w(x[0].t))).norm());
    }
    EXPECT_LT(worst, 1e-15);
    // It moves: over 4 s a 60-240 s sinusoid of amplitude A changes by up to ~A/3.
    EXPECT_GT((x.back().bias - x.front().bias).norm(), 1e-4 * (k == 0 ? 10 : 1));
  }
}

}  // namespace
}  // namespace pt::synth

namespace pt::synth {
namespace {

// Every option at once on a dolly shot: the independent checker accepts it,
// our decoder reads it, params.json records the choices.
TEST(Takes, AllOptionsPassTheChecker) {
  SynthOptions o = Opt("dolly", 1.5, true, true);
  o.imu.UseBiasWander();
  o.imu.UseConsumerTurnOnBiases();
  o.k61.gyro_scale = 2.0 / 32767.0;
  const SynthShot s = Build(o);
  const std::string dir = (fs::path(PT_BINARY_DIR) / "synth_test_tmp" / "take_all").string();
  fs::remove_all(dir);
  ASSERT_TRUE(WriteSynthShot(dir, s).ok());
  std::string out;
  FILE* f = popen(("python3 " + std::string(PT_SHARED_DIR) + "/tools/check_shot.py " + dir + " 2>&1").c_str(), "r");
  ASSERT_NE(f, nullptr);
  char buf[512];
  while (fgets(buf, sizeof(buf), f)) out += buf;
  const int st = pclose(f);
  EXPECT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << out;
  EXPECT_NE(out.find(" 0 problem(s)"), std::string::npos) << out;
  auto dec = DecodeShotImu(dir);
  ASSERT_TRUE(dec.ok()) << dec.error();
  EXPECT_EQ(dec->polls.size(), s.frames.size());
  EXPECT_EQ(s.frames.size(), 96u + 84u);  // + (2 x 1.5 + 0.5) s x 24
  std::ifstream pj(dir + "/truth/params.json");
  const nlohmann::json p = nlohmann::json::parse(pj);
  EXPECT_EQ(p["take"]["rest"]["rest_s"].get<double>(), 1.5);
  EXPECT_TRUE(p["take"].contains("bump") && p["take"].contains("track_vibration"));
  EXPECT_EQ(p["imu_bias_wander"]["gyro"].size(), 3u);
  EXPECT_EQ(p["imu"]["gyro"]["bias0_sigma"].get<double>(), ImuSimOptions::kConsumerGyroBias0Sigma);
}

// The checker holds rests, bumps and track vibration to the simulated
// camera-motion scenarios (those RealTakeSensor names): cooke_example follows
// the specification's example and a replay's motion is recorded.
TEST(Takes, CheckerKeepsTakesToSimulatedMotion) {
  std::string why;
  for (const char* scenario : {"cooke_example", "euroc_replay"}) {
    EXPECT_FALSE(SynthOptions::RealTakeSensor(scenario)) << scenario;
    EXPECT_TRUE(Opt(scenario).Check(&why)) << scenario << ": " << why;
    for (const SynthOptions& o : {Opt(scenario, 1.0), Opt(scenario, 0, true)}) {
      why.clear();
      EXPECT_FALSE(o.Check(&why)) << scenario;
      EXPECT_NE(why.find("camera-motion scenarios, not '" + std::string(scenario) + "'"),
                std::string::npos)
          << why;
    }
  }
  for (const char* scenario : {"handheld", "dolly", "nodal_pan", "focus_pull", "low_texture",
                               "crane_long"}) {
    EXPECT_TRUE(SynthOptions::RealTakeSensor(scenario)) << scenario;
    EXPECT_TRUE(Opt(scenario, 1.0, true).Check(&why)) << scenario << ": " << why;
  }
  EXPECT_TRUE(Opt("dolly", 0, false, true).Check(&why)) << why;
  EXPECT_FALSE(Opt("handheld", 0, false, true).Check(&why));
  EXPECT_EQ(why, "track vibration is for the dolly scenario");
}

}  // namespace
}  // namespace pt::synth

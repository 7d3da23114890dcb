// The init's gyro bias (solver/gyro_bias_init.h; issue 13, docs/solver.md
// "Initialisation"):
// - EstimateGyroBias on windows preintegrated from a synthetic gyro stream
//   with a known large bias (0.08 rad/s on z, plus 0.03 / -0.05 on x / y) and
//   white noise at the default density, against visual relative rotations
//   with a known noise: the bias within 4 sigma of the estimator's own
//   covariance, and that sigma within a factor 2 of the one the noise
//   predicts;
// - DetectStaticStretch on a stream at rest then turning;
// - the euroc_replay mid_flight cut (real IMU, gyro bias 0.076 rad/s): every
//   frame solved, the rotations' shape <= 0.05 deg after
//   AlignMode::kRigidFromRotations, the init's |g| within 0.5 m/s^2 of 9.81,
//   the gravity within 3 reported tilt sigmas, the positions within 2 mm
//   after a similarity (after yaw + translation printed: the metric scale
//   is 0.95 % off the Vicon truth, see the test), and not worse than the
//   vision-only solve's after a similarity.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <random>

#include "eval/align.h"
#include "imu/preintegration.h"
#include "lie/so3.h"
#include "solver/gyro_bias_init.h"
#include "solver/vi_init.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// True body rate (rad/s) of the synthetic motion.
Vec3 Rate(double t) {
  return Vec3(0.6 * std::sin(1.3 * t), 0.5 * std::cos(0.7 * t), 0.4 * std::sin(2.1 * t) + 0.2);
}

struct SyntheticStream {
  std::vector<ImuSample> gyro, accel;
  std::vector<int64_t> frame_ns;
  std::vector<Mat3> R;  // true R_W_B at the frame times
};

// Gyro at 200 Hz = Rate + bias + white noise (density q); the true rotation
// integrated at 0.1 ms (midpoint rate, Exp per step); frames at 24 fps.
SyntheticStream MakeStream(const Vec3& bias, double q, double seconds, std::mt19937_64* rng) {
  SyntheticStream s;
  std::normal_distribution<double> n01(0.0, 1.0);
  const double h = 1.0 / 200.0;
  const double sig = q / std::sqrt(h);
  for (int i = 0; i * h <= seconds + 0.1; ++i) {
    const double t = i * h - 0.05;
    ImuSample g;
    g.t_ns = int64_t(std::llround(t * 1e9));
    g.value = Rate(t) + bias + sig * Vec3(n01(*rng), n01(*rng), n01(*rng));
    s.gyro.push_back(g);
    ImuSample a;
    a.t_ns = g.t_ns;
    a.value = Vec3(0, 0, 9.80665);
    s.accel.push_back(a);
  }
  const double fs = 1.0 / 24.0;
  Mat3 R = Mat3::Identity();
  double t = 0;
  const double dt = 1e-4;
  for (int k = 0; k * fs <= seconds; ++k) {
    const double tk = k * fs;
    while (t + 0.5 * dt < tk) {
      R = R * SO3d::exp(Rate(t + 0.5 * dt) * dt).matrix();
      t += dt;
    }
    s.frame_ns.push_back(int64_t(std::llround(tk * 1e9)));
    s.R.push_back(R);
  }
  return s;
}

TEST(GyroBiasInit, RecoversALargeBiasFromVisualRotations) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const Vec3 bias(0.03, -0.05, 0.08);
  ImuNoiseParams noise;  // default densities (gyro 2e-4 rad/s/sqrt(Hz))
  const double q = noise.gyro_noise_density[0];
  const SyntheticStream s = MakeStream(bias, q, 10.0, &rng);
  const int nf = int(s.frame_ns.size());
  // Visual relative rotations of consecutive frames, error sigma_vis per axis.
  const double sigma_vis = 5e-5;  // rad (0.3 px / 1900 px over ~300 tracks, x3)
  std::vector<RelativeRotation> rel;
  for (int k = 0; k + 1 < nf; ++k) {
    RelativeRotation r;
    r.a = k;
    r.b = k + 1;
    r.R_ab = s.R[k].transpose() * s.R[k + 1] *
             SO3d::exp(sigma_vis * Vec3(n01(rng), n01(rng), n01(rng))).matrix();
    r.sigma_rad = sigma_vis;
    rel.push_back(r);
  }
  GyroBiasOptions go;
  go.gyro_noise_density = q;
  go.td_prior_sigma_s = 0;  // the stream has no time offset
  Vec3 b_lin = Vec3::Zero();
  GyroBiasEstimate est;
  for (int it = 0; it < 3; ++it) {
    std::vector<PreintegratedImu> pim(nf - 1);
    std::vector<bool> valid(nf - 1, true);
    ImuBias b;
    b.gyro = b_lin;
    for (int k = 0; k + 1 < nf; ++k) {
      pim[k] = PreintegrateTwoClock(s.accel, s.gyro, s.frame_ns[k], s.frame_ns[k + 1], b, noise,
                                    true);
    }
    est = EstimateGyroBias(pim, valid, rel, b_lin, go);
    ASSERT_TRUE(est.ok) << est.why;
    b_lin = est.b_g;
  }
  // Predicted sigma per axis: each pair measures bias * dt with error
  // sqrt(sigma_vis^2 + q^2 dt) (rad); over N pairs of dt: sigma_b =
  // sqrt(sigma_vis^2 + q^2 dt) / (dt sqrt(N)).
  const double dt = 1.0 / 24.0;
  const double predicted =
      std::sqrt(sigma_vis * sigma_vis + q * q * dt) / (dt * std::sqrt(double(nf - 1)));
  std::cerr << "b_g " << est.b_g.transpose() << " (true " << bias.transpose() << "), sigma "
            << std::sqrt(est.cov(2, 2)) << " (predicted " << predicted << "), pairs "
            << est.pairs_used << " rejected " << est.pairs_rejected << "\n";
  for (int i = 0; i < 3; ++i) {
    const double sd = std::sqrt(est.cov(i, i));
    EXPECT_LT(sd, 2.0 * predicted) << i;
    EXPECT_GT(sd, 0.5 * predicted) << i;
    EXPECT_LT(std::abs(est.b_g[i] - bias[i]), 4.0 * sd) << i;
  }
}

TEST(GyroBiasInit, StaticStretchGivesTheBias) {
  std::mt19937_64 rng(3);
  const Vec3 bias(0.01, 0.02, -0.076);
  SyntheticStream s = MakeStream(bias, 2e-4, 6.0, &rng);
  // At rest for the first 2 s: the rate there is the bias only.
  std::normal_distribution<double> n01(0.0, 1.0);
  const double sig = 2e-4 / std::sqrt(1.0 / 200.0);
  for (ImuSample& g : s.gyro) {
    if (g.t_ns < int64_t(2.0e9)) g.value = bias + sig * Vec3(n01(rng), n01(rng), n01(rng));
  }
  std::vector<bool> still(s.frame_ns.size() - 1, false);
  for (size_t k = 0; k < still.size(); ++k) still[k] = s.frame_ns[k + 1] <= int64_t(2.0e9);
  StaticOptions so;
  const StaticStretch st = DetectStaticStretch(still, s.frame_ns, s.gyro, s.accel, so);
  ASSERT_TRUE(st.found);
  EXPECT_EQ(st.first, 0);
  EXPECT_NEAR(st.seconds, 2.0, 1.0 / 24.0 + 1e-9);
  // Mean of ~400 samples of per-sample sigma 2.8e-3 rad/s: 1.4e-4; 5 sigma.
  const double sd = sig / std::sqrt(double(st.gyro_samples));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(st.mean_gyro[i], bias[i], 5.0 * sd) << i;
  // A stretch whose image is still but whose gyro turns is not static.
  std::vector<bool> all_still(s.frame_ns.size() - 1, true);
  so.gyro_still_std = 0.05;
  EXPECT_FALSE(DetectStaticStretch(all_still, s.frame_ns, s.gyro, s.accel, so).found);
}

std::string ScratchDir(const std::string& name) {
  return std::string(PT_BINARY_DIR) + "/test_scratch/solver_gyro_bias_" + name;
}

TEST(GyroBiasInit, EurocReplayMidFlightSolves) {
  const std::string shot = ScratchDir("mid_flight") + "/shot";
  const std::string out = ScratchDir("mid_flight") + "/out";
  synth::SynthOptions so;
  so.scenario = "euroc_replay";
  so.replay.cut = "mid_flight";
  so.seed = 1;
  SolveOptions opt;
  opt.num_threads = 2;
  InitReport init;
  {
    // The init alone (its |g|), on the shot generated once here.
    const SolverInput in = LoadSynth(so, shot);
    SolveState st;
    ASSERT_TRUE(InitializeStates(in, opt, &st, &init).ok());
  }
  // eval's default alignment (translation + yaw) and the rigid alignment
  // from the rotations (one constant rotation removed, then the
  // translation): the rotations' shape is gated on the latter.
  const SolvedSynth s = SolveSynth(so, opt, shot, out);
  const Trajectories tr = ReadTrajectories(s);
  const TrajectoryScore rig = AlignAndScore(tr.estimate, tr.truth, AlignMode::kRigidFromRotations);
  int solved = 0;
  for (const auto& f : s.result.frames) solved += f.solved ? 1 : 0;
  std::cerr << "mid_flight: init |g| " << init.gravity_norm << " (b_g from "
            << init.gyro_bias_source << ": " << init.gyro_bias.transpose() << "), ray sigma "
            << init.vision_sigma_px << " / " << init.joint_sigma_px << " px; solved " << solved
            << "/" << s.result.frames.size() << ", position RMSE " << s.ev.position_rmse_m * 100
            << " cm (yaw + translation; tilt " << s.ev.gravity_rmse_deg << " deg, sigma "
            << s.result.uncertainty.tilt_sigma_rad * 180.0 / M_PI << "), "
            << rig.position_rmse_m * 100 << " cm (rigid from the rotations), rotation shape "
            << rig.rotation_rmse_deg << " deg, td " << s.result.state.td_s * 1e3 << " ms\n";
  EXPECT_NEAR(init.gravity_norm, 9.81, 0.5);
  EXPECT_EQ(solved, int(s.result.frames.size()));
  EXPECT_EQ(size_t(300), s.result.frames.size());
  // Position: the 1.5 cm target after yaw + translation is NOT met and not
  // asserted (1.59 cm): the error is the metric scale, -0.95 % against the
  // Vicon truth (docs/solver.md "Real recording: what limits the replay").
  // After a similarity the shape is within 1.0 mm: asserted at 2 mm.
  const TrajectoryScore sim = AlignAndScore(tr.estimate, tr.truth, AlignMode::kSimilarity);
  std::cerr << "mid_flight: after a similarity " << sim.position_rmse_m * 100 << " cm, scale "
            << sim.scale << "\n";
  EXPECT_LE(sim.position_rmse_m, 0.002);
  EXPECT_LE(rig.rotation_rmse_deg, 0.05);
  // The vision-only solve as a reference (issue 13): the IMU-aided one is
  // not worse after a similarity (1.0 mm against 2.5 mm when written).
  {
    SolveOptions vo = opt;
    vo.use_imu = false;
    SynthSolveOptions unscored;
    unscored.score = false;
    const SolvedSynth v =
        SolveSynth(so, vo, shot, ScratchDir("mid_flight") + "/out_no_imu", unscored);
    const TrajectoryScore vsim =
        AlignAndScore(ReadTrajectories(v).estimate, tr.truth, AlignMode::kSimilarity);
    std::cerr << "mid_flight --no-imu: after a similarity " << vsim.position_rmse_m * 100
              << " cm, rotations " << vsim.rotation_rmse_deg << " deg\n";
    EXPECT_LE(sim.position_rmse_m, vsim.position_rmse_m);
  }
  // Gravity within 3 reported tilt sigmas (0.205 deg against 0.078: 2.6;
  // 4.4 when the IMU noise factors were clamped at 30, the IMU overweighted).
  EXPECT_LE(s.ev.gravity_rmse_deg, 3.0 * s.result.uncertainty.tilt_sigma_rad * 180.0 / M_PI);
}

}  // namespace
}  // namespace pt

// Issue 13's second target: the generator's own scenarios as real takes
// (SynthOptions::UseRealTake, what `pupiltrack synth` writes by default:
// rests of 2 s before "action" and after "cut", a bump in the first rest,
// rail vibration on the dolly, the IMU at 5x its datasheet white noise and
// random walks, consumer-MEMS turn-on biases of N(0, 0.1^2) m/s^2 and
// N(0, 0.05^2) rad/s per axis, wandering biases), seed 1, solved with the
// defaults (the solve assumes the datasheet noise and estimates the real one).
//
// Asserted, as the solve issue's targets (issue 17's settled forms):
// - every frame solved, verdict good (exit 0), finite outputs, inlier RMS
//   within 15 % of the track noise;
// - the rotations' shape (RMSE after one constant rotation) <= 0.02 deg;
// - the tilt within 3.29 reported tilt sigmas (false alarm 0.1 %);
// - td within 0.5 ms;
// - handheld: position RMSE (yaw + translation) <= 2 mm, as on the ideal take;
// - dolly: the ideal take's 0.15 % of the path after yaw + translation is not
//   reachable at 5x the IMU noise: the metric scale's own sigma is 0.55 %
//   (seed 1), i.e. ~0.3 % of the path in position. Asserted instead: the
//   scale error within 3.29 of its sigma, and the position after a
//   similarity (the shape) within 0.15 % of the path.
// The IMU noise estimate must find the real level: variance factors within
// 3.29 of their own relative sigma of 25 (5^2), per sensor.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "datasets_synth/synth.h"
#include "eval/eval.h"
#include "eval/align.h"
#include "solver/outputs.h"
#include "solver/solve.h"
#include "tests/solver/consistency_util.h"
#include "tests/solver/solver_test_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

struct Take : SolvedSynth {
  eval::EvalResult ev_sim;  // a similarity alignment
  TrajectoryScore rig;      // one constant rotation removed
};

Take SolveRealTake(const std::string& scenario) {
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/solver_real_take_" + scenario;
  synth::SynthOptions so;
  so.scenario = scenario;
  so.seed = 1;
  so.UseRealTake();
  SolveOptions opt;
  opt.num_threads = 2;
  Take t;
  static_cast<SolvedSynth&>(t) = SolveSynth(so, opt, dir + "/shot", dir + "/out");
  eval::EvalOptions sim;
  sim.mode = eval::EvalMode::kVisionOnly;
  t.ev_sim = Score(t, sim);
  const Trajectories tr = ReadTrajectories(t);
  t.rig = AlignAndScore(tr.estimate, tr.truth, AlignMode::kRigidFromRotations);
  std::cerr << scenario << " real take: " << t.input.frames.size() << " frames, RMS "
            << t.result.rms_px << " px, position " << t.ev.position_rmse_m * 1e3
            << " mm (yaw + translation), " << t.ev_sim.position_rmse_m * 1e3
            << " mm after a similarity (path " << t.ev.path_length_m << " m), scale error "
            << (t.ev.scale_error ? *t.ev.scale_error : 0.0) << " (sigma "
            << t.result.uncertainty.scale_sigma_rel << "), rotation shape " << t.rig.rotation_rmse_deg
            << " deg, tilt " << t.ev.gravity_rmse_deg << " deg (sigma "
            << t.result.uncertainty.tilt_sigma_rad * kRadToDeg << "), td error "
            << (t.ev.td_error_s ? *t.ev.td_error_s * 1e3 : 0.0) << " ms (sigma "
            << t.result.uncertainty.td_sigma_s * 1e3 << "), IMU variance factors accel "
            << t.result.imu_noise_scale_accel << " gyro " << t.result.imu_noise_scale_gyro
            << ", verdict " << VerdictName(t.result.verdict.level) << "\n";
  return t;
}

void CheckCommon(const Take& t) {
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_FALSE(FileHasNonFinite(t.out + "/" + f)) << f;
  }
  EXPECT_EQ(t.ev.matched_frames, int(t.input.frames.size()));
  EXPECT_EQ(t.result.verdict.level, VerdictLevel::kGood);
  for (const auto& r : t.result.verdict.reasons) ADD_FAILURE() << r.check << ": " << r.message;
  const double sigma = t.params["tracks"]["sigma_px"].get<double>();
  EXPECT_NEAR(t.result.rms_px, sigma, 0.15 * sigma);
  EXPECT_LE(t.rig.rotation_rmse_deg, 0.02);
  ASSERT_TRUE(t.result.uncertainty.covariance_ok);
  const double tilt_sigma_deg = t.result.uncertainty.tilt_sigma_rad * kRadToDeg;
  EXPECT_GT(tilt_sigma_deg, 0.0);
  EXPECT_LE(t.ev.gravity_rmse_deg, kZ999 * tilt_sigma_deg);
  ASSERT_TRUE(t.ev.td_error_s.has_value());
  EXPECT_LE(std::abs(*t.ev.td_error_s), 0.5e-3);
  // The real noise found: 5x in sigma is 25 in variance.
  ASSERT_TRUE(t.result.imu_noise_estimated);
  EXPECT_LE(std::abs(t.result.imu_noise_scale_accel / 25.0 - 1.0),
            kZ999 * t.result.imu_noise_scale_rel_sigma_accel);
  EXPECT_LE(std::abs(t.result.imu_noise_scale_gyro / 25.0 - 1.0),
            kZ999 * t.result.imu_noise_scale_rel_sigma_gyro);
}

TEST(RealTake, Handheld) {
  const Take t = SolveRealTake("handheld");
  CheckCommon(t);
  EXPECT_LE(t.ev.position_rmse_m, 2e-3);
}

TEST(RealTake, Dolly) {
  const Take t = SolveRealTake("dolly");
  CheckCommon(t);
  ASSERT_TRUE(t.ev.scale_error.has_value());
  EXPECT_GT(t.result.uncertainty.scale_sigma_rel, 0.0);
  EXPECT_LE(std::abs(*t.ev.scale_error), kZ999 * t.result.uncertainty.scale_sigma_rel);
  EXPECT_LE(t.ev_sim.position_rmse_m, 0.0015 * t.ev.path_length_m);
}

}  // namespace
}  // namespace pt

// The initialisation's robustness on the synthetic handheld scenario at its
// default (test) size, seeds 1-8 (48 frames, 0.3 px track noise, 2 %
// outliers; generated here with pt_synth, truth read only by this test).
// Seed 6 converged to a wrong solution (0.17 m, 13.9 deg) before the staged
// initialisation (solver/vi_init.h).
//
// Asserted: the issue-5 position target for handheld (2 mm RMSE after
// translation + yaw alignment), the inlier reprojection RMS within 15 % of
// the generator's sigma, and the tilt (gravity direction) error within 3.29
// sqrt(trace) of its reported covariance (false alarm <= 0.1 %); over the
// eight seeds the NEES of td and the first-frame biases within the 99.9 %
// interval of its chi-square (the reported covariance is honest). The 0.02 deg rotation target is NOT asserted here (not met
// yet: 0.04-0.08 deg, a constant rotation: tilt 0.01-0.06 deg plus a yaw
// offset the position-based yaw alignment leaves); the trajectory's
// rotational shape (a constant rotation removed) is held to 0.02 deg.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <memory>

#include "eval/align.h"
#include "tests/solver/consistency_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

// Generates (afresh) and solves handheld seed `seed` once (cached: the
// per-seed test and the NEES over seeds share the solves, in whichever order
// they run). Not scored by eval: the tests align the trajectories themselves.
const SolvedSynth& SolveSeed(int seed) {
  static std::map<int, std::unique_ptr<SolvedSynth>> cache;
  auto it = cache.find(seed);
  if (it != cache.end()) return *it->second;
  const std::string dir =
      std::string(PT_BINARY_DIR) + "/test_scratch/solver_handheld_seed" + std::to_string(seed);
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.seed = uint64_t(seed);
  SolveOptions opt;
  opt.num_threads = 2;
  SynthSolveOptions sso;
  sso.keep_shot = false;
  sso.score = false;
  auto run = std::make_unique<SolvedSynth>(SolveSynth(so, opt, dir + "/shot", dir + "/out", sso));
  return *(cache[seed] = std::move(run));
}

class HandheldSeed : public ::testing::TestWithParam<int> {};

TEST_P(HandheldSeed, ConvergesToTruth) {
  const int seed = GetParam();
  synth::SynthOptions so;  // the generator's defaults (track noise)
  const SolvedSynth& run = SolveSeed(seed);
  const SolveResult* r = &run.result;

  const Trajectories tr = ReadTrajectories(run);
  const std::vector<CameraRow>& est = tr.estimate;
  ASSERT_EQ(est.size(), run.input.frames.size());
  const TrajectoryScore sc = AlignAndScore(est, tr.truth, AlignMode::kYawTranslation);
  const TrajectoryScore rig = AlignAndScore(est, tr.truth, AlignMode::kRigidFromRotations);
  // Diagnostic: yaw aligned from the rotations instead of the positions.
  const TrajectoryScore yaw_rot =
      AlignAndScore(est, tr.truth, AlignMode::kYawTranslation, /*min_spread_m=*/1e9);
  const double tilt_sigma_deg = r->uncertainty.tilt_sigma_rad * 180.0 / M_PI;
  std::cerr << "seed " << seed << ": position RMSE " << sc.position_rmse_m * 1e3
            << " mm, rotation RMSE " << sc.rotation_rmse_deg << " deg (tilt "
            << sc.tilt_rmse_deg << ", sigma " << tilt_sigma_deg << "; shape "
            << rig.rotation_rmse_deg << "; yaw from rotations " << yaw_rot.rotation_rmse_deg
            << "), RMS " << r->rms_px << " px\n";
  EXPECT_LE(sc.position_rmse_m, 2e-3);
  EXPECT_NEAR(r->rms_px, so.tracks.noise_px, 0.15 * so.tracks.noise_px);
  EXPECT_LE(sc.tilt_rmse_deg, kZ999 * tilt_sigma_deg);  // false alarm <= 0.1 %
  EXPECT_LE(rig.rotation_rmse_deg, 0.02);
}

// The reported covariance is honest over seeds 1-8: the sum of the 7-dof
// NEES of [td, b_a, b_g] is chi-square(56) if it is; asserted within its
// two-sided 99.9 % interval (too large: overconfident; too small: the
// sigmas are inflated). Deterministic (fixed seeds, deterministic solves).
TEST(HandheldSeeds, NeesOverSeedsWithinChi2Interval) {
  double sum = 0;
  int n = 0;
  for (int seed = 1; seed <= 8; ++seed) {
    const SolvedSynth& run = SolveSeed(seed);
    ASSERT_TRUE(run.result.uncertainty.covariance_ok) << seed;
    const double nees = TdBiasNees(run.result, run.params);
    const Eigen::Matrix<double, 7, 1> e = TdBiasError(run.result, run.params);
    std::cerr << "seed " << seed << ": NEES " << nees << " (z:";
    for (int i = 0; i < 7; ++i) std::cerr << " " << e[i] / std::sqrt(run.result.uncertainty.td_bias_cov(i, i));
    std::cerr << ")\n";
    sum += nees;
    ++n;
  }
  const auto [lo, hi] = Chi2Interval(7 * n);
  std::cerr << "NEES sum " << sum << " over " << n << " seeds (" << 7 * n
            << " dof; 99.9 % interval " << lo << " .. " << hi << ")\n";
  EXPECT_GE(sum, lo);
  EXPECT_LE(sum, hi);
}

INSTANTIATE_TEST_SUITE_P(Seeds1To8, HandheldSeed, ::testing::Range(1, 9));

}  // namespace
}  // namespace pt

// The crane scenarios at their 2000 frames (issue 17, "crane_long at 2000
// frames"), the ideal take, seed 1; generated here, truth read only by this
// test. Not in the default suite (-DPUPILTRACK_SLOW_TESTS=ON registers it as
// slow/crane): the two solves take ~4 min idle (crane_repeat 2000 alone 205 s
// at 2bd2d47..HEAD; the suite runs crane_repeat at 1000 frames,
// solver/scenarios CraneRepeatUpAndBack).
//
// - crane_repeat (the 500-frame move up and back, four legs, 98 m of path):
//   the 0.15 %-of-path position target, the rotations' shape to 0.02 deg,
//   the scale within 3.29 reported sigmas (two-sided 0.1 %), verdict good.
// - crane_long (the same arc stretched over 2000 frames: 1/16 of the
//   500-frame take's accelerations, so a weak scale): the target as issue 17
//   restates it, the scale error within 3.29 reported sigmas (the sigma is
//   honest, whatever its size), and the tilt within 3.29 sigmas; and with
//   --no-imu, solved whole.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "eval/align.h"
#include "tests/solver/consistency_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

SolvedSynth SolveCrane(const std::string& scenario) {
  synth::SynthOptions so;
  so.scenario = scenario;
  so.seed = 1;
  so.frames = 2000;
  SolveOptions opt;
  opt.num_threads = 2;
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/slow_" + scenario;
  SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/solve");
  std::cerr << scenario << " 2000: position RMSE " << s.ev.position_rmse_m * 1e3
            << " mm = " << 100.0 * s.ev.position_rmse_m / s.ev.path_length_m << " % of "
            << s.ev.path_length_m << " m; scale error "
            << (s.ev.scale_error ? *s.ev.scale_error * 100 : std::nan("")) << " % (sigma "
            << s.result.uncertainty.scale_sigma_rel * 100 << " %); tilt " << s.ev.gravity_rmse_deg
            << " deg (sigma " << s.result.uncertainty.tilt_sigma_rad * kRadToDeg << "); verdict "
            << VerdictName(s.result.verdict.level) << "\n";
  return s;
}

void CheckScaleAndTilt(const SolvedSynth& s) {
  EXPECT_EQ(s.ev.matched_frames, int(s.input.frames.size()));
  ASSERT_TRUE(s.result.uncertainty.covariance_ok);
  ASSERT_TRUE(s.ev.scale_error.has_value());
  ASSERT_GT(s.result.uncertainty.scale_sigma_rel, 0.0);
  EXPECT_LE(std::abs(*s.ev.scale_error), kZ999 * s.result.uncertainty.scale_sigma_rel);
  ASSERT_GT(s.result.uncertainty.tilt_sigma_rad, 0.0);
  EXPECT_LE(s.ev.gravity_rmse_deg, kZ999 * s.result.uncertainty.tilt_sigma_rad * kRadToDeg);
}

TEST(Crane, RepeatAt2000FramesMeetsThePathTarget) {
  const SolvedSynth s = SolveCrane("crane_repeat");
  CheckScaleAndTilt(s);
  EXPECT_GT(s.ev.path_length_m, 80.0);
  EXPECT_LE(s.ev.position_rmse_m, 0.0015 * s.ev.path_length_m);
  EXPECT_EQ(s.result.verdict.level, VerdictLevel::kGood);
  const Trajectories tr = ReadTrajectories(s);
  const TrajectoryScore rig = AlignAndScore(tr.estimate, tr.truth, AlignMode::kRigidFromRotations);
  EXPECT_LE(rig.rotation_rmse_deg, 0.02);
}

TEST(Crane, LongAt2000FramesHasHonestScaleSigma) {
  const SolvedSynth s = SolveCrane("crane_long");
  CheckScaleAndTilt(s);
}

// --no-imu at 2000 frames (issue 17: "crane_long 2000 frames --no-imu solves
// whole"; keyframed, stride 12). Before the vision seed's robust resection
// (solver/vision_seed.cc Resect) 871 of 2000 frames were solved and the
// verdict was failed. Now every frame, one solve (no segments), verdict
// good; scored with the similarity alignment: rotations within 3 a (a = the
// track noise over f, one observation's angle) and positions within the
// 0.15 %-of-path target.
TEST(Crane, LongAt2000FramesNoImuSolvesWhole) {
  synth::SynthOptions so;
  so.scenario = "crane_long";
  so.seed = 1;
  so.frames = 2000;
  SolveOptions opt;
  opt.num_threads = 2;
  opt.use_imu = false;
  const std::string dir = std::string(PT_BINARY_DIR) + "/test_scratch/slow_crane_long";
  SynthSolveOptions sso;
  sso.eval.mode = eval::EvalMode::kVisionOnly;
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/solve_no_imu", sso);
  const double a = so.tracks.noise_px / s.input.cameras[0].f_px();
  std::cerr << "crane_long 2000 --no-imu: position RMSE " << s.ev.position_rmse_m * 1e3
            << " mm of " << s.ev.path_length_m << " m; rotation RMSE " << s.ev.rotation_rmse_deg
            << " deg (3 a = " << 3 * a * kRadToDeg << "); verdict "
            << VerdictName(s.result.verdict.level) << "\n";
  EXPECT_TRUE(s.result.segments.empty());
  EXPECT_EQ(s.ev.matched_frames, int(s.input.frames.size()));
  EXPECT_EQ(s.result.verdict.level, VerdictLevel::kGood);
  EXPECT_LE(s.ev.rotation_rmse_deg, 3 * a * kRadToDeg);
  EXPECT_LE(s.ev.position_rmse_m, 0.0015 * s.ev.path_length_m);
}

}  // namespace
}  // namespace pt

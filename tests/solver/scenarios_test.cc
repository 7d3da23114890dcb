// Issue-5 accuracy targets on the synthetic scenarios other than handheld
// (handheld: handheld_test.cc, handheld_seeds_test.cc), at test size, seed 1,
// the generator's default noise (0.3 px tracks, 2 % outliers, MEMS-class
// IMU). Each shot is generated here with pt_synth and solved once; truth is
// read only by this test, through pt_eval (the scorer of `pupiltrack eval`).
//
// Asserted, per scenario (issue 5 section 4):
// - every frame solved, finite outputs;
// - inlier reprojection RMS within 15 % of the track noise sigma;
// - position RMSE (translation + yaw aligned): focus_pull <= 2 mm, nodal_pan
//   <= 5 mm, dolly <= 0.15 % of the distance travelled;
// - consistency (consistency_util.h, false alarm 0.1 % per gate): td and
//   the first-frame biases jointly (NEES, 7 dof), the scale (where the path
//   spans a plane or a line >= 5 cm) and the tilt;
// - focus_pull: the default at least 2x more accurate in position than
//   --no-pupil-shift and than --fixed-focus;
// - low_texture: through the sparse stretch (frames with fewer than a tenth of
//   the busiest frame's tracks) position within 1 cm and rotation within 0.05
//   deg (rotation: see below).
// Rotation. The 0.02 deg target is read as the orientation error once the
// gauge the solve leaves free (yaw) is removed. That error is then the tilt
// (the gravity direction in the camera), and the accelerometer cannot
// separate tilt from its own horizontal turn-on bias unless the motion turns
// the body against gravity: with the generator's bias (0.02 m/s^2 per axis,
// 0.117 deg of tilt) the solve reports tilt sigmas of 0.10-0.15 deg on dolly
// and focus_pull, where no estimator can reach 0.02 deg (docs/solver.md).
// What is asserted instead: the tilt error within 3.29 reported tilt sigmas, and
// the rotations right to 0.02 deg once one constant rotation is removed
// (AlignMode::kRigidFromRotations: the shape of the rotation track).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "datasets_synth/synth.h"
#include "eval/align.h"
#include "eval/eval.h"
#include "solver/outputs.h"
#include "solver/solve.h"
#include "tests/solver/consistency_util.h"
#include "tests/solver/solver_test_util.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

constexpr double kRadToDeg = 180.0 / M_PI;

struct Solved : SolvedSynth {
  eval::EvalResult ev_rot;  // yaw from the rotations (the rotation figures)
};

std::string ScratchDir(const std::string& name) {
  return std::string(PT_BINARY_DIR) + "/test_scratch/solver_scenario_" + name;
}

// Generates `scenario` with `frames` frames (0: its default) once and solves
// it with the flags applied to `opt` (cached per key).
const Solved& SolveScenario(const std::string& scenario, int frames, const std::string& flag) {
  static std::map<std::string, std::unique_ptr<Solved>> cache;
  const std::string key =
      scenario + "_" + std::to_string(frames) + (flag.empty() ? "" : "_") + flag;
  auto it = cache.find(key);
  if (it != cache.end()) return *it->second;
  auto s = std::make_unique<Solved>();
  synth::SynthOptions so;
  so.scenario = scenario;
  so.seed = 1;
  so.frames = frames;
  SolveOptions opt;
  opt.num_threads = 2;
  if (flag == "no-pupil-shift") opt.input.pupil_shift = false;
  if (flag == "fixed-focus") opt.input.fixed_focus = true;
  if (flag == "keyframes3") opt.keyframes.stride = 3;
  if (flag == "no-imu") opt.use_imu = false;
  static_cast<SolvedSynth&>(*s) =
      SolveSynth(so, opt, ScratchDir(scenario + "_" + std::to_string(frames)) + "/shot",
                 ScratchDir(key) + "/out");
  eval::EvalOptions rot_opt;
  rot_opt.min_spread_m = 1e9;  // AlignAndScore then takes the yaw from the rotations
  s->ev_rot = Score(*s, rot_opt);
  std::cerr << key << ": RMS " << s->result.rms_px << " px, position RMSE "
            << s->ev.position_rmse_m * 1e3 << " mm (path " << s->ev.path_length_m
            << " m), rotation RMSE " << s->ev.rotation_rmse_deg << " deg (yaw from rotations "
            << s->ev_rot.rotation_rmse_deg << "), tilt " << s->ev.gravity_rmse_deg << " deg (sigma "
            << s->result.uncertainty.tilt_sigma_rad * kRadToDeg << ")\n";
  return *(cache[key] = std::move(s));
}

// The checks every IMU-aided default solve must pass.
void CheckCommon(const Solved& s) {
  SCOPED_TRACE(s.shot);
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_FALSE(FileHasNonFinite(s.out + "/" + f)) << f;
  }
  EXPECT_EQ(s.ev.matched_frames, int(s.input.frames.size()));
  const double sigma = s.params["tracks"]["sigma_px"].get<double>();
  EXPECT_NEAR(s.result.rms_px, sigma, 0.15 * sigma);

  // Rotation: the tilt error magnitude within 3.29 sqrt(trace) of its
  // reported covariance (false alarm <= 0.1 %, consistency_util.h); the
  // shape to 0.02 deg.
  const double tilt_sigma_deg = s.result.uncertainty.tilt_sigma_rad * kRadToDeg;
  EXPECT_GT(tilt_sigma_deg, 0.0);
  EXPECT_LE(s.ev.gravity_rmse_deg, kZ999 * tilt_sigma_deg);
  const Trajectories tr = ReadTrajectories(s);
  const TrajectoryScore rig = AlignAndScore(tr.estimate, tr.truth, AlignMode::kRigidFromRotations);
  std::cerr << "  rotation RMSE after removing one constant rotation " << rig.rotation_rmse_deg
            << " deg\n";
  EXPECT_LE(rig.rotation_rmse_deg, 0.02);

  // Consistency with the reported uncertainties: td and the first-frame
  // biases jointly (NEES, 7 dof, below its 99.9 % quantile), the scale
  // within 3.29 sigma (two-sided 0.1 %). The outcome on these fixed seeds is
  // deterministic (issue 12).
  ASSERT_TRUE(s.result.uncertainty.covariance_ok);
  ASSERT_TRUE(s.ev.td_error_s.has_value());
  EXPECT_GT(s.result.uncertainty.td_sigma_s, 0.0);
  if (s.ev.scale_error.has_value()) {
    std::cerr << "  scale error " << *s.ev.scale_error << " (sigma "
              << s.result.uncertainty.scale_sigma_rel << ")\n";
    EXPECT_GT(s.result.uncertainty.scale_sigma_rel, 0.0);
    EXPECT_LE(std::abs(*s.ev.scale_error), kZ999 * s.result.uncertainty.scale_sigma_rel);
  }
  const Eigen::Matrix<double, 7, 1> e = TdBiasError(s.result, s.params);
  static const char* kNames[7] = {"td", "b_a[0]", "b_a[1]", "b_a[2]", "b_g[0]", "b_g[1]", "b_g[2]"};
  for (int i = 0; i < 7; ++i) {
    const double sd = std::sqrt(s.result.uncertainty.td_bias_cov(i, i));
    EXPECT_GT(sd, 0.0) << kNames[i];
    std::cerr << "  " << kNames[i] << " error " << e[i] << " (sigma " << sd << ", " << e[i] / sd
              << " sigma)\n";
  }
  const double nees = TdBiasNees(s.result, s.params);
  std::cerr << "  NEES [td, b_a, b_g] " << nees << " (7 dof, 99.9 % quantile " << kChi2Dof7Q999
            << ")\n";
  EXPECT_LE(nees, kChi2Dof7Q999);
}

// Test sizes: dolly at 48 frames (2 s of its 4; the 96-frame figures are in
// docs/scenario_table.md), the others at their defaults: low_texture needs
// its whole pan onto the wall and back, and focus_pull its whole pull (at 48
// frames, half the pull, --no-pupil-shift is only 1.36x worse: 0.41 against
// 0.55 mm; at 96 frames 2.5x).
TEST(ScenarioSolve, Dolly) {
  const Solved& s = SolveScenario("dolly", 48, "");
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 0.0015 * s.ev.path_length_m);
}

// crane_long at 400 frames (the test size; 2000 in the README's table): more
// than SolveOptions::keyframe_auto_frames, so it is solved on keyframes and
// densified (docs/solver.md "Long shots: keyframes"); the targets are those
// of the full solve.
TEST(ScenarioSolve, CraneLongKeyframed) {
  const Solved& s = SolveScenario("crane_long", 400, "");
  std::cerr << "crane_long 400: keyframe stride " << s.result.keyframe_stride << ", "
            << s.result.keyframes << " keyframes, position RMSE " << s.ev.position_rmse_m * 1e3
            << " mm = " << 100.0 * s.ev.position_rmse_m / s.ev.path_length_m << " % of "
            << s.ev.path_length_m << " m\n";
  EXPECT_GT(s.result.keyframe_stride, 1);
  EXPECT_LT(s.result.keyframes, 400 / 2 + 2);
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 0.0015 * s.ev.path_length_m);
  EXPECT_LE(s.ev_rot.rotation_rmse_deg, 0.02);
}

// crane_repeat (issue 17): crane_long's arc at crane dynamics (the 500-frame
// move up and back, rest to rest), where the 0.15 %-of-path target applies
// again (it does not to crane_long stretched over 2000 frames, whose
// accelerations are 1/16 of these). At 1000 frames here (one leg up, one back
// down: 49 m; 59 s to solve), at its 2000 frames in tests/slow. Keyframed
// like every long shot; the full solve's targets. The take ends where it
// started, so the scale is reported on the farthest frame: on the last one
// (the former rule) the scale sigma was 43 % at 2000 frames and the verdict
// "degraded" for a scale error of 6e-5.
TEST(ScenarioSolve, CraneRepeatUpAndBack) {
  const Solved& s = SolveScenario("crane_repeat", 1000, "");
  std::cerr << "crane_repeat 1000: keyframe stride " << s.result.keyframe_stride << ", "
            << s.result.keyframes << " keyframes, position RMSE " << s.ev.position_rmse_m * 1e3
            << " mm = " << 100.0 * s.ev.position_rmse_m / s.ev.path_length_m << " % of "
            << s.ev.path_length_m << " m, scale sigma "
            << 100 * s.result.uncertainty.scale_sigma_rel << " %, verdict "
            << VerdictName(s.result.verdict.level) << "\n";
  EXPECT_GT(s.result.keyframe_stride, 1);
  EXPECT_GT(s.ev.path_length_m, 40.0);  // two legs of ~22 m
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 0.0015 * s.ev.path_length_m);
  EXPECT_EQ(s.result.verdict.level, VerdictLevel::kGood) << s.result.verdict.reasons.size();
}

// Vision only on the keyframed path: no inertial prediction between the
// keyframes (poses interpolated, then resected); vision-only targets of the
// no_imu test (RMS within 15 % of the track noise, rotation after the
// similarity alignment within 0.02 deg).
TEST(ScenarioSolve, CraneLongKeyframedNoImu) {
  const Solved& s = SolveScenario("crane_long", 400, "no-imu");
  EXPECT_GT(s.result.keyframe_stride, 1);
  EXPECT_EQ(s.ev.matched_frames, int(s.input.frames.size()));
  const double sigma = s.params["tracks"]["sigma_px"].get<double>();
  EXPECT_NEAR(s.result.rms_px, sigma, 0.15 * sigma);
  EXPECT_LE(s.ev.rotation_rmse_deg, 0.02);
  for (const char* f : {"camera.csv", "points.csv", "report.json"}) {
    EXPECT_FALSE(FileHasNonFinite(s.out + "/" + f)) << f;
  }
}

// The keyframed path forced onto handheld (96 frames, every third frame a
// keyframe): a shot that turns and shakes, where the frames between
// keyframes carry most of the motion; the handheld targets must hold.
TEST(ScenarioSolve, HandheldKeyframedStride3) {
  const Solved& s = SolveScenario("handheld", 96, "keyframes3");
  EXPECT_EQ(s.result.keyframe_stride, 3);
  EXPECT_EQ(s.result.keyframes, 33);
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 2e-3);
  EXPECT_LE(s.ev_rot.rotation_rmse_deg, 0.02);
  ASSERT_TRUE(s.ev.td_error_s.has_value());
  EXPECT_LE(std::abs(*s.ev.td_error_s), 0.5e-3);
}

TEST(ScenarioSolve, NodalPan) {
  const Solved& s = SolveScenario("nodal_pan", 0, "");
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 5e-3);
}

TEST(ScenarioSolve, FocusPull) {
  const Solved& s = SolveScenario("focus_pull", 0, "");
  CheckCommon(s);
  EXPECT_LE(s.ev.position_rmse_m, 2e-3);
}

TEST(ScenarioSolve, FocusPullPupilShiftAndFocusPay) {
  const Solved& def = SolveScenario("focus_pull", 0, "");
  const Solved& nps = SolveScenario("focus_pull", 0, "no-pupil-shift");
  const Solved& ff = SolveScenario("focus_pull", 0, "fixed-focus");
  std::cerr << "focus_pull position RMSE: default " << def.ev.position_rmse_m * 1e3
            << " mm, --no-pupil-shift " << nps.ev.position_rmse_m * 1e3 << " mm, --fixed-focus "
            << ff.ev.position_rmse_m * 1e3 << " mm\n";
  EXPECT_LE(2.0 * def.ev.position_rmse_m, nps.ev.position_rmse_m);
  EXPECT_LE(2.0 * def.ev.position_rmse_m, ff.ev.position_rmse_m);
}

TEST(ScenarioSolve, LowTextureSparseStretch) {
  const Solved& s = SolveScenario("low_texture", 0, "");
  CheckCommon(s);
  // The sparse stretch from the shot's own tracks (not truth).
  std::map<long long, int> count;
  for (const auto& o : s.input.observations) ++count[s.input.frames[o.frame_index].frame];
  int busiest = 0;
  for (const auto& [f, n] : count) busiest = std::max(busiest, n);
  int n_sparse = 0;
  double rot_max = 0, pos_max = 0;
  for (const auto& e : s.ev.per_frame) {
    auto it = count.find(e.frame);
    if (it != count.end() && it->second >= 0.1 * busiest) continue;
    ++n_sparse;
    pos_max = std::max(pos_max, e.position_m);
  }
  for (const auto& e : s.ev_rot.per_frame) {
    auto it = count.find(e.frame);
    if (it != count.end() && it->second >= 0.1 * busiest) continue;
    rot_max = std::max(rot_max, e.rotation_deg);
  }
  std::cerr << "low_texture sparse stretch: " << n_sparse << " frames, max rotation error "
            << rot_max << " deg, max position error " << pos_max * 1e3 << " mm\n";
  ASSERT_GE(n_sparse, 10);  // the scenario has a sparse stretch at all
  EXPECT_LE(pos_max, 0.01);
  EXPECT_LE(rot_max, 0.05);
}

// IMU noise mismatch (issue 5 section 2): the shot's accelerometer and gyro
// white-noise densities and bias random walks are K times the MEMS class the
// solve assumes (SolveOptions::imu_noise left at its default). The accuracy
// targets of handheld must hold for K = 3 and 1/3: position RMSE <= 2 mm,
// inlier RMS within 15 % of the track noise, td within 0.5 ms, rotations'
// shape to 0.02 deg. (The reported sigmas assume the default noise, so at K =
// 3 they are too small: the consistency checks are printed, not asserted;
// docs/solver.md.)
class ImuNoiseMismatch : public ::testing::TestWithParam<double> {};

TEST_P(ImuNoiseMismatch, HandheldStaysWithinTargets) {
  const double k = GetParam();
  const std::string dir = ScratchDir("handheld_imu_noise_x" + std::to_string(k));
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.seed = 1;
  so.imu.ScaleNoise(k);
  SolveOptions opt;
  opt.num_threads = 2;
  SynthSolveOptions sso;
  sso.keep_shot = false;  // generated afresh
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
  const SolveResult* r = &s.result;
  const eval::EvalResult* ev = &s.ev;
  const Trajectories tr = ReadTrajectories(s);
  const TrajectoryScore rig = AlignAndScore(tr.estimate, tr.truth, AlignMode::kRigidFromRotations);
  std::cerr << "IMU noise x" << k << ": position RMSE " << ev->position_rmse_m * 1e3
            << " mm, rotation RMSE " << ev->rotation_rmse_deg << " deg (tilt "
            << ev->gravity_rmse_deg << ", sigma " << r->uncertainty.tilt_sigma_rad * kRadToDeg
            << "; shape " << rig.rotation_rmse_deg << "), td error "
            << ev->td_error_s.value_or(0) * 1e3 << " ms (sigma " << r->uncertainty.td_sigma_s * 1e3
            << "), RMS " << r->rms_px << " px\n";
  EXPECT_EQ(ev->matched_frames, int(s.input.frames.size()));
  EXPECT_LE(ev->position_rmse_m, 2e-3);
  EXPECT_NEAR(r->rms_px, so.tracks.noise_px, 0.15 * so.tracks.noise_px);
  ASSERT_TRUE(ev->td_error_s.has_value());
  EXPECT_LE(std::abs(*ev->td_error_s), 0.5e-3);
  EXPECT_LE(rig.rotation_rmse_deg, 0.02);
  // Consistency (issue 5 section 4): with the IMU noise variance factors
  // estimated (solver/imu_weights.h) td and the first-frame biases jointly
  // (NEES, 7 dof, below its 99.9 % quantile) and the tilt (3.29 sqrt(trace))
  // either way (at K = 3 with the assumed noise td was 3.0 sigma and b_a 4.9
  // sigma off).
  std::cerr << "  IMU noise factors: accel " << r->imu_noise_scale_accel << ", gyro "
            << r->imu_noise_scale_gyro << " (true " << k * k << ")\n";
  EXPECT_TRUE(r->imu_noise_estimated);
  ASSERT_TRUE(r->uncertainty.covariance_ok);
  EXPECT_LE(ev->gravity_rmse_deg, kZ999 * r->uncertainty.tilt_sigma_rad * kRadToDeg);
  const Eigen::Matrix<double, 7, 1> e = TdBiasError(s.result, s.params);
  for (int i = 0; i < 7; ++i) {
    std::cerr << "  [td, b_a, b_g][" << i << "] error " << e[i] << " (sigma "
              << std::sqrt(r->uncertainty.td_bias_cov(i, i)) << ")\n";
  }
  const double nees = TdBiasNees(s.result, s.params);
  std::cerr << "  NEES [td, b_a, b_g] " << nees << " (99.9 % quantile " << kChi2Dof7Q999 << ")\n";
  EXPECT_LE(nees, kChi2Dof7Q999);
}

INSTANTIATE_TEST_SUITE_P(ThreeTimesEitherWay, ImuNoiseMismatch, ::testing::Values(3.0, 1.0 / 3.0));

}  // namespace
}  // namespace pt

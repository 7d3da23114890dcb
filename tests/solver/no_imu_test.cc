// The vision-only solve (`pupiltrack solve --no-imu`, SolveOptions::use_imu =
// false) on synthetic shots generated here with pt_synth (default noise and
// outliers; truth read only by this test), scored with the eval library's
// similarity alignment (eval/eval.h).
//
// Before the incremental vision-only seed (solver/vi_init.h, "Vision only")
// the chained frame-to-frame rotations absorbed the translation flow and the
// one ray adjustment from zero positions ended in a wrong basin: handheld
// 3.7 deg / 0.26 m with frames thrown away, dolly 15 deg / 0.14 m.
//
// Bounds from the track noise. One observation's angular noise is
// a = sigma_px / f_px (rad per axis; 0.3 px / ~1940 px = 1.5e-4 rad = 0.009
// deg here). A frame's rotation is fixed by tens of tracks, so its error is a
// fraction of a; the bound allows 3 a (the alignment's own error and the
// structure's correlated error included). Positions: the same angle seen at
// the far end of the scene, 3 a D with D the deepest surface (the room's far
// wall: 7 m handheld, 10 m dolly), i.e. what a 3 a pointing error would move a
// camera that triangulates against that wall. Every frame must be solved.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

struct Case {
  const char* scenario;
  int frames;          // 0: the scenario's default
  double far_depth_m;  // deepest surface of the scenario's scene
};

class NoImuSolve : public ::testing::TestWithParam<Case> {};

TEST_P(NoImuSolve, MatchesTruthToTheNoiseLevel) {
  const Case c = GetParam();
  const std::string dir =
      std::string(PT_BINARY_DIR) + "/test_scratch/solver_no_imu_" + c.scenario;
  synth::SynthOptions so;
  so.scenario = c.scenario;
  so.seed = 1;
  so.frames = c.frames;
  SolveOptions opt;
  opt.use_imu = false;
  opt.num_threads = 2;
  SynthSolveOptions sso;
  sso.keep_shot = false;                        // generated afresh
  sso.eval.mode = eval::EvalMode::kVisionOnly;  // the similarity alignment
  const SolvedSynth s = SolveSynth(so, opt, dir + "/shot", dir + "/out", sso);
  const SolveResult* r = &s.result;
  const eval::EvalResult& e = s.ev;
  EXPECT_EQ(size_t(e.solve_frames), s.input.frames.size()) << "frames thrown away";

  const double a = so.tracks.noise_px / s.input.cameras[0].f_px();
  const double rot_bound_deg = 3.0 * a * 180.0 / M_PI;
  const double pos_bound_m = 3.0 * a * c.far_depth_m;
  std::cerr << c.scenario << ": rotation RMSE " << e.rotation_rmse_deg << " deg (bound "
            << rot_bound_deg << "), position RMSE " << e.position_rmse_m * 1e3 << " mm (bound "
            << pos_bound_m * 1e3 << "), scale " << e.scale << ", RMS " << r->rms_px << " px, "
            << e.matched_frames << " frames\n";
  EXPECT_GT(e.scale, 0.0);
  EXPECT_LE(e.rotation_rmse_deg, rot_bound_deg);
  EXPECT_LE(e.position_rmse_m, pos_bound_m);
}

INSTANTIATE_TEST_SUITE_P(Scenarios, NoImuSolve,
                         ::testing::Values(Case{"handheld", 0, 7.0}, Case{"dolly", 48, 10.0}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                           return std::string(i.param.scenario);
                         });

}  // namespace
}  // namespace pt

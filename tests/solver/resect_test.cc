// Resection of the frames the inertial chain does not reach (solver/resect.h,
// issue 13). On a solved shot, the last frame's pose is moved off by a
// rotation of 3 deg and 10 cm (the init's extrapolation on a fast shot); the
// resection on the solved points brings it back to the solved pose, to the
// precision its ~300 observations give, and leaves every other frame, the
// points and the velocities alone. A frame whose pose is already right is not
// replaced by a worse one, and a frame not asked for is not touched.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "solver/resect.h"
#include "synth_solve_util.h"

namespace pt {
namespace {

const SolvedSynth& Solved() {
  static const SolvedSynth s = [] {
    synth::SynthOptions so;
    so.scenario = "handheld";
    so.frames = 24;
    so.seed = 2;
    const std::string d = std::string(PT_BINARY_DIR) + "/test_scratch/solver_resect";
    return SolveSynth(so, SolveOptions{}, d + "/shot", d + "/out");
  }();
  return s;
}

double AngleDeg(const SE3d& a, const SE3d& b) {
  return (a.so3().inverse() * b.so3()).log().norm() * 180.0 / M_PI;
}

TEST(Resect, BringsAMovedLastFrameBack) {
  const SolvedSynth& s = Solved();
  const int nf = int(s.input.frames.size());
  const int k = nf - 1;
  ASSERT_TRUE(s.result.state.frame_valid[k]);
  SolveState st = s.result.state;
  const SE3d solved = SE3d::FromData(st.T_W_B[k].data());
  const SE3d moved(solved.so3() * SO3d::exp(Eigen::Vector3d(0.03, -0.04, 0.02)),
                   solved.translation() + Eigen::Vector3d(0.06, -0.05, 0.06));
  ASSERT_GT(AngleDeg(moved, solved), 2.5);
  moved.WriteData(st.T_W_B[k].data());
  std::vector<bool> needs(nf, false);
  needs[k] = true;
  const ResectOutcome ro = ResectFrames(s.input, SolveOptions{}, needs, 0.0, &st);
  EXPECT_EQ(ro.frames_tried, 1);
  EXPECT_EQ(ro.frames_replaced, 1);
  const SE3d back = SE3d::FromData(st.T_W_B[k].data());
  // The points are held, so the resected pose differs from the solved one
  // only by what the frame's own noise (0.3 px over ~300 points) allows:
  // ~0.002 deg and ~0.1 mm at this shot's depths; bounds 5x.
  EXPECT_LT(AngleDeg(back, solved), 0.01);
  EXPECT_LT((back.translation() - solved.translation()).norm(), 5e-4);
  for (int f = 0; f < k; ++f) EXPECT_EQ(st.T_W_B[f], s.result.state.T_W_B[f]) << f;
  EXPECT_EQ(st.points, s.result.state.points);
  EXPECT_EQ(st.v_W, s.result.state.v_W);
}

TEST(Resect, KeepsAGoodPoseAndTouchesOnlyWhatIsAsked) {
  const SolvedSynth& s = Solved();
  const int nf = int(s.input.frames.size());
  SolveState st = s.result.state;
  // A middle frame moved, but not asked for: untouched.
  const int m = nf / 2;
  const SE3d solved_m = SE3d::FromData(st.T_W_B[m].data());
  SE3d(solved_m.so3() * SO3d::exp(Eigen::Vector3d(0.02, 0, 0)), solved_m.translation())
      .WriteData(st.T_W_B[m].data());
  const auto moved_m = st.T_W_B[m];
  std::vector<bool> needs(nf, false);
  needs[nf - 1] = true;
  const auto before_last = st.T_W_B[nf - 1];
  ResectFrames(s.input, SolveOptions{}, needs, 0.0, &st);
  EXPECT_EQ(st.T_W_B[m], moved_m);
  // The last frame at its solved pose: whatever the resection did, it did not
  // make it worse than 0.01 deg / 0.5 mm.
  const SE3d a = SE3d::FromData(before_last.data()), b = SE3d::FromData(st.T_W_B[nf - 1].data());
  EXPECT_LT(AngleDeg(a, b), 0.01);
  EXPECT_LT((a.translation() - b.translation()).norm(), 5e-4);
}

}  // namespace
}  // namespace pt

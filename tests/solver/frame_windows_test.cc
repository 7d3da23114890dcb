// The solve's inertial frame windows at the ends of the sample streams
// (issue 13): the last frame's exposure lies td after its poll and no burst
// follows the last poll, so the last window ends after the last sample (by
// the last burst's age + td: 0-38 ms) and was never covered. The streams'
// ends are now held for up to kImuEndHoldIntervals median sample intervals
// (solver/frame_windows.h), which covers the last window when the last burst is
// fresh; further out the frame is resected (solver/resect.h, resect_test).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "solver/frame_windows.h"
#include "tests/solver/synth_solve_util.h"

namespace pt {
namespace {

// The loaded shot only: these tests are of the windows, not of a solve.
SolverInput HandheldInput() {
  synth::SynthOptions so;
  so.scenario = "handheld";
  so.frames = 24;
  so.seed = 3;
  return LoadSynth(so, std::string(PT_BINARY_DIR) + "/test_scratch/solver_frame_windows/shot");
}

double AngleRad(const SO3d& a, const SO3d& b) { return (a.inverse() * b).log().norm(); }

// Streams cut short before the last exposure: within the hold the window is
// covered and equals the full streams' window up to the hold's error (the
// signal's change over the held stretch times its length); beyond it, not
// covered.
TEST(FrameWindows, HeldEndsAgreeWithTheFullStreamAndStopAtTheBound) {
  const SolverInput full = HandheldInput();
  ASSERT_TRUE(full.has_imu);
  const size_t last = full.frames.size() - 2;  // the last window
  const int64_t h_a = MedianSampleIntervalNs(full.imu.accel);
  const int64_t h_g = MedianSampleIntervalNs(full.imu.gyro);
  ASSERT_GT(h_a, 0);
  ASSERT_GT(h_g, 0);
  // A td that puts the last exposure 4 intervals inside the full streams.
  const int64_t t1 =
      std::min(full.imu.accel.back().t_ns, full.imu.gyro.back().t_ns) - 4 * std::max(h_a, h_g);
  const double td_s = double(t1 - full.frames.back().poll_ns) * 1e-9;
  const int64_t td_ns = int64_t(std::llround(td_s * 1e9));
  ASSERT_EQ(full.frames.back().poll_ns + td_ns, t1);
  const FrameWindows wf = PreintegrateFrameWindows(full, ImuNoiseParams{}, td_s);
  ASSERT_TRUE(wf.valid[last]);
  // Cut each stream so that its last sample is `cut` intervals before t1.
  auto cut_input = [&](double cut) {
    SolverInput in = full;
    auto cut_stream = [&](std::vector<ImuSample>* s, int64_t h) {
      const int64_t keep_until = t1 - int64_t(cut * double(h));
      while (!s->empty() && s->back().t_ns > keep_until) s->pop_back();
    };
    cut_stream(&in.imu.accel, h_a);
    cut_stream(&in.imu.gyro, h_g);
    return in;
  };
  for (double cut : {0.5, 1.0, 1.9}) {
    const SolverInput in = cut_input(cut);
    const FrameWindows w = PreintegrateFrameWindows(in, ImuNoiseParams{}, td_s);
    ASSERT_TRUE(w.valid[last]) << "cut " << cut;
    // The hold's rotation error bound: the gyro's largest change from the
    // held sample over the held stretch, times its length (plus the one
    // interval the interpolation spans).
    const ImuSample& held = in.imu.gyro.back();
    double dmax = 0;
    for (const ImuSample& g : full.imu.gyro) {
      if (g.t_ns > held.t_ns && g.t_ns <= t1 + h_g) dmax = std::max(dmax, (g.value - held.value).norm());
    }
    const double hold_s = double(t1 - held.t_ns) * 1e-9 + double(h_g) * 1e-9;
    const double bound = dmax * hold_s;
    EXPECT_LE(AngleRad(w.pim[last].dR, wf.pim[last].dR), bound + 1e-12) << "cut " << cut;
    // Not trivially equal either: the held samples change the result.
    EXPECT_GT(AngleRad(w.pim[last].dR, wf.pim[last].dR), 0.0) << "cut " << cut;
    // Every earlier window is untouched.
    for (size_t k = 0; k + 1 < last; ++k) {
      ASSERT_TRUE(w.valid[k]);
      EXPECT_LT(AngleRad(w.pim[k].dR, wf.pim[k].dR), 1e-12) << "window " << k;
    }
  }
  // Beyond the hold: not covered.
  const FrameWindows w = PreintegrateFrameWindows(cut_input(kImuEndHoldIntervals + 0.6), ImuNoiseParams{}, td_s);
  EXPECT_FALSE(w.valid[last]);
}

// The start: with td < 0 far enough that the first exposure precedes the
// first sample by under the hold, the first window is covered; further, not.
TEST(FrameWindows, FirstWindowHeldBackToTheBound) {
  const SolverInput in = HandheldInput();
  ASSERT_TRUE(in.has_imu);
  const int64_t first = std::max(in.imu.accel.front().t_ns, in.imu.gyro.front().t_ns);
  const int64_t h = std::max(MedianSampleIntervalNs(in.imu.accel), MedianSampleIntervalNs(in.imu.gyro));
  const int64_t t0 = in.frames.front().poll_ns;
  auto td_for = [&](double intervals_before) {
    return double(first - int64_t(intervals_before * double(h)) - t0) * 1e-9;
  };
  EXPECT_TRUE(PreintegrateFrameWindows(in, ImuNoiseParams{}, td_for(1.5)).valid[0]);
  EXPECT_FALSE(PreintegrateFrameWindows(in, ImuNoiseParams{}, td_for(kImuEndHoldIntervals + 0.6)).valid[0]);
}

}  // namespace
}  // namespace pt

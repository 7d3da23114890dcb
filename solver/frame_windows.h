// The inertial windows of a shot, frame to frame (FrameWindows:
// PreintegrateFrameWindows, the streams' ends held) and between consecutive
// solved frames (SolveWindows: frame windows composed), with the biases they
// are linearised at (WindowBiases) and a window's residual / chi-square at a
// state. The initialisation, the bundle adjustment, the rejection of far-off
// windows and the keyframed solve's densify all use them.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "imu/imu_noise.h"
#include "imu/preintegration.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// Frame-to-frame preintegrated windows at the given time offset and per-frame
// linearisation biases (bias[k] for the window starting at frame k; empty:
// zero). Entry k is the window [t_k + td, t_{k+1} + td]; valid[k] false where
// the samples do not cover it (or no inertial stream).
struct FrameWindows {
  std::vector<PreintegratedImu> pim;
  std::vector<bool> valid;
};
// A window over a gap in either sample stream (an interval over 4 median
// intervals: bursts lost with a dropped poll) is not covered (valid false):
// integrated across the gap it is wrong by far more than its covariance says.
// (Tried: integrating across with the covariance inflated by the signal's
// spread near the gap, fully correlated over it: worse, 43 of 48 frames on
// one seed; tests/solver/dropped_polls_test.cc.)
// The streams' ends are held: the last frame's exposure lies td after its
// poll, and no burst follows the last poll, so the last window ends after the
// last sample (and with td < 0 the first starts before the first sample);
// without the hold every shot's last frame had no window and rested on the
// tracks alone (issue 13: the EuRoC whole flight's last frame, 9 cm and 5.6
// deg from its neighbour, ended unsolved). Up to kImuEndHoldIntervals median
// sample intervals beyond an end, the end sample is held (zero-order); the
// hold's error over 2 intervals (8.4 ms at 238 Hz) is the signal's change
// there, ~0.3 mrad in a 10 rad/s^2 whip, under a frame's rotation noise.
// Further out the window is not covered.
constexpr int64_t kImuEndHoldIntervals = 2;
FrameWindows PreintegrateFrameWindows(const SolverInput& input, const ImuNoiseParams& noise,
                                      double td_s,
                                      const std::vector<std::array<double, 6>>& bias = {});
// True if PreintegrateFrameWindows's streams (the ends held as above) cover
// [t0_ns, t1_ns]; gaps and saturation are not looked at.
bool ImuCoversWithHeldEnds(const DecodedImu& imu, int64_t t0_ns, int64_t t1_ns);

// The inertial windows of the solve: between consecutive solved frames
// prev < k, the frame windows prev..k-1 composed (ComposePreintegrated);
// left out when a frame window in between is not covered.
struct SolveWindow {
  int prev = 0, k = 0;
  PreintegratedImu pim;
};
std::vector<SolveWindow> SolveWindows(const SolveState& s, const FrameWindows& win,
                                      bool with_rejected = false);

// The biases the frame windows are preintegrated at: each frame's own; an
// unsolved frame's, those of the frame before it. A solve window composes
// the frame windows from one solved frame to the next (SolveWindows), and
// ComposePreintegrated needs them at one linearisation point: the bundle
// adjustment moves only the solved frames' biases, so a frame that ends
// unsolved keeps the init's (report.json imu_windows threw "different
// linearisation biases" on focus_pull --no-pupil-shift, whose final solve
// leaves a frame out).
std::vector<std::array<double, 6>> WindowBiases(const SolveState& s);

// The raw preintegration residual of window w at the state (false if it
// cannot be evaluated).
bool WindowResidual(const SolveState& s, const SolveWindow& w, Eigen::Matrix<double, 9, 1>* r);

// The window's 9-dof chi-square r^T Sigma^-1 r at the state (false if it
// cannot be evaluated or is not finite).
bool WindowChi2(const SolveState& s, const SolveWindow& w, double* chi2);

}  // namespace pt

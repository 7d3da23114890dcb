// The solve's state and result (docs/solver.md): the estimated blocks
// (SolveState, in the layouts of solver/residuals.h), the camera pose they
// give, and what a solve reports (SolveResult: statistics, the nested
// uncertainty block, timings, warnings, the verdict).
#pragma once

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <string>
#include <vector>

#include "lie/se3.h"
#include "solver/covariance.h"
#include "solver/segments.h"
#include "solver/shot_input.h"
#include "solver/verdict.h"

namespace pt {

// The estimated state, flat blocks in the layouts of solver/residuals.h.
struct SolveState {
  std::vector<std::array<double, 7>> T_W_B;   // per frame [qx,qy,qz,qw,tx,ty,tz]
  std::vector<std::array<double, 3>> v_W;     // per frame, m/s
  std::vector<std::array<double, 6>> bias;    // per frame [b_a; b_g]
  double td_s = 0.0;                          // camera-to-lens-clock offset, s
  std::vector<std::array<double, 3>> points;  // per landmark, W
  std::vector<bool> point_valid;              // landmark solved
  std::vector<bool> frame_valid;              // frame solved
  // Per frame window k -> k + 1: left out of the solve as far off
  // (RejectImuWindows in solver/outliers.cc, issue 13), like a gap; empty: none.
  std::vector<bool> window_rejected;
};

struct FrameReport {
  long long frame = 0;
  int observations = 0, inliers = 0;
  double rms_px = 0;  // per-axis RMS of the inlier residuals, px
  bool solved = false;
  std::string note;  // why not solved
};

struct StageTiming {
  std::string stage;
  double seconds = 0;
};
using SolveClock = std::chrono::steady_clock;
inline double SecondsSince(SolveClock::time_point a) {
  return std::chrono::duration<double>(SolveClock::now() - a).count();
}

// The inertial chi-square of one window between consecutive solved frames at
// the solution, X = r^T Sigma^-1 r (9 dof: the raw preintegration residual
// and its covariance at the final IMU noise); left_out: the window was left
// out as far off (RejectImuWindows in solver/outliers.cc). report.json "imu_windows".
struct ImuWindowReport {
  long long from_frame = 0, to_frame = 0;
  double chi2 = 0;
  bool left_out = false;
};

// The reported uncertainties of a solve, from the marginal covariance at the
// solution (solver/bundle_adjust.cc ReportedUncertainty; all zero / empty
// when not computed). One block, so that a solve's result carries it as a
// whole (the keyframed solve reports its keyframe solve's).
struct SolveUncertainty {
  // 1-sigma (0 when not computed).
  double td_sigma_s = 0;
  std::array<double, 6> bias_sigma{};  // first frame [b_a; b_g]
  double scale_sigma_rel = 0;  // relative 1-sigma of the first frame's distance to the farthest
  // 1-sigma of the gravity direction (tilt of the first frame, the two free
  // directions of the gauge), rad: sqrt(trace) of their 2x2 covariance.
  double tilt_sigma_rad = 0;
  bool covariance_ok = false;
  // Joint covariance of [td (s); first-frame b_a (m/s^2); b_g (rad/s)] from
  // the same marginal (zero when not computed): the consistency tests'
  // normalised errors use it.
  Eigen::Matrix<double, 7, 7> td_bias_cov = Eigen::Matrix<double, 7, 7>::Zero();
  // How well each reported scalar is determined, and the weakest
  // combinations of the prior-bearing ones (solver/covariance.h;
  // report.json "determination").
  std::vector<ParameterDetermination> determination;
  std::vector<WeakDirection> weak_directions;
  int landmarks_left_out = 0;  // structure not determined
};

struct SolveResult {
  SolveState state;
  std::vector<bool> inlier;  // per observation of SolverInput
  std::vector<FrameReport> frames;
  double rms_px = 0;      // per-axis RMS over all inliers, px
  double rms_all_px = 0;  // over all observations that project
  int observations = 0, inliers = 0, rejected = 0;
  double noise_px = 0;           // sigma used in the final solve (given or estimated)
  int landmarks = 0;             // solved landmarks
  SolveUncertainty uncertainty;  // report.json td / biases / gravity_tilt / scale / determination
  // Keyframed solve (long shots): the stride and number of keyframes the
  // solve ran on before densifying (stride 1: every frame, not keyframed).
  int keyframe_stride = 1;
  int keyframes = 0;
  // IMU noise variance factors of the final solve (true / assumed variance;
  // 1 when not estimated) and their relative 1-sigma (~ sqrt(2 / redundancy)).
  bool imu_noise_estimated = false;
  double imu_noise_scale_accel = 1.0, imu_noise_scale_gyro = 1.0;
  // The last estimate (from the final solve's residuals; within the
  // tolerance of the factors used when the iteration settled).
  double imu_noise_estimate_accel = 1.0, imu_noise_estimate_gyro = 1.0;
  double imu_noise_scale_rel_sigma_accel = 0.0, imu_noise_scale_rel_sigma_gyro = 0.0;
  int ceres_iterations = 0;
  double final_cost = 0;
  std::vector<StageTiming> timings;
  std::vector<std::string> warnings;
  // Histogram of the inlier residual norms |r| (px) at the solution: 20 equal
  // bins from 0 to the largest, counts[i] for edges[i] <= |r| < edges[i + 1]
  // (the last bin closed); empty without inliers. report.json
  // "residual_histogram".
  std::vector<double> residual_hist_edges_px;
  std::vector<int> residual_hist_counts;
  // Every inertial window at the solution (empty with --no-imu).
  std::vector<ImuWindowReport> imu_windows;
  // Good / degraded / failed with the reasons (solver/verdict.h), assessed
  // by SolveLoaded on the final result with the default VerdictOptions.
  SolveVerdict verdict;
  // A vision-only shot solved in segments (solver/segments.h): every
  // segment's own solve in frame order, this result being the one of
  // `segment` (its label); empty when the shot was solved whole.
  std::vector<SegmentSolve> segments;
  std::string segment;
};

// Camera pose of frame k: T_W_C = T_W_B(k) T_B_C(k).
SE3d CameraPose(const SolverInput& input, const SolveState& state, int k);

}  // namespace pt

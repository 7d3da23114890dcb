// The solve's options (docs/solver.md; defaults = the CLI's), in groups by
// the stage that reads them: what is loaded (input), the initialisation
// (init), the measurement model and priors every stage shares (model), the
// bundle adjustment (ba, with Ceres' tolerances), the outlier rounds
// (outliers), the IMU noise estimation (imu_noise_estimation) and the
// keyframed solve of long shots (keyframes). Check() tells whether a set of
// options is usable (SolveLoaded refuses one that is not, with its message).
#pragma once

#include <functional>
#include <string>

#include "imu/imu_noise.h"
#include "solver/shot_input.h"

namespace pt {

struct SolveOptions {
  bool use_imu = true;  // false: --no-imu (vision-only bundle adjustment)

  // What is loaded (SolveShot -> SolverInputOptions; --no-imu also leaves
  // kdi.bin unread).
  struct Input {
    bool pupil_shift = true;   // false: --no-pupil-shift (central camera)
    bool fixed_focus = false;  // true: --fixed-focus (first frame's lens everywhere)
    std::string tracks_path;   // tracks.csv to solve from; empty: SHOT/tracks.csv
  } input;

  // Threads of the parts whose results do not depend on the thread count
  // (the covariance's Jacobian, the structure refinement of long shots).
  int num_threads = 2;
  // Ceres' own threads. 1 (default): the solve is deterministic, the same
  // bits run after run and at any num_threads. Ceres 2.1 is not with more:
  // its cost and gradient sums are per-thread partial sums over a dynamic
  // split of the residual blocks, and its Schur eliminator adds the landmark
  // updates into the reduced camera matrix under per-cell locks in arrival
  // order; the last bits then differ from run to run, and on weakly
  // determined shots an outlier decision or an iteration count with them
  // (docs/solver.md "Determinism").
  int ceres_threads = 1;

  // The initialisation (solver/vi_init.h).
  struct Init {
    // The init's check of each gyro step against the tracks' rotation of the
    // pair (init_gyro.cc FlagGyroDisagreement). Off in the keyframe and probe
    // solves of a long shot: over windows of 3-12 frames the visual rotation
    // absorbs the translation flow (EuRoC whole flight, seed 2: 70 windows
    // flagged, none a glitch, 5.3 cm).
    bool gyro_check = true;
    double default_depth_m = 10.0;  // prior depth of points without parallax
    // When no gyro-bias candidate gives a plausible alignment, start again
    // from the vision-only structure's rotations (vi_init.cc
    // VisionStructureStart, issue 13) before going on from the least
    // implausible one.
    bool retry_from_vision_structure = true;
    // The same restart also when the kept candidate is plausible but its
    // joint ray sigma is above restart_above_sigmas x the track sigma (its
    // gyro rotations drift: the bundle adjustment would spend its
    // iterations on the tilt); the restart is kept when plausible and its
    // ray sigma lower. 0: off. At 3: focus_pull (ideal take, 3.3 sigmas)
    // restarts, 99 -> 61 iterations of the adjustment, 37 -> 25 s; handheld
    // (2.2 sigmas) does not: there the restart cost 1.8 s and saved none.
    // (docs/solver.md "Speed of the bundle adjustment")
    double restart_above_sigmas = 3.0;
  } init;

  // The measurement model and the priors (init, bundle adjustment, outliers).
  struct Model {
    double noise_px = 0.0;          // track noise sigma (px per axis); 0: estimated (MAD)
    double initial_noise_px = 0.5;  // sigma used before it is estimated
    // The track noise sigma (px) the solve starts from: noise_px when given
    // (> 0), else initial_noise_px (until the MAD estimate replaces it).
    double StartNoisePx() const { return noise_px > 0 ? noise_px : initial_noise_px; }
    ImuNoiseParams imu_noise;  // documented MEMS class (imu/imu_noise.h)
    // Priors on the first frame's biases, 1 sigma: a factory-calibrated MEMS
    // class (K61 calibration leaves a few mg of accelerometer bias). On a short
    // shot with little rotation the accelerometer bias and the tilt of gravity
    // are one degeneracy (delta tilt ~ b_a / 9.81): this prior then sets the
    // tilt uncertainty (0.03 m/s^2 ~ 0.18 deg); see docs/solver.md.
    double accel_bias_prior_sigma = 0.03;  // m/s^2
    double gyro_bias_prior_sigma = 0.01;   // rad/s
    double td_prior_sigma_s = 0.02;        // td ~ 0 +- 20 ms
  } model;

  // The bundle adjustment (solver/bundle_adjust.h).
  struct BundleAdjustment {
    double huber_sigmas = 2.0;  // Huber loss threshold, in track-noise sigmas
    // A Cauchy loss on each inertial window when > 0: rho(X) = c2 ln(1 + X / c2),
    // X the window's chi-square, c2 this value (chi-square units). 0: none.
    double imu_cauchy_chi2 = 0;
    // imu_cauchy_chi2 of the first solve from the init (issue 13, one window
    // far off: a glitch or saturation on the accelerometer). With a plain
    // quadratic cost the first solve explains a 0.31 m/s velocity step in one
    // window by a tilt of ~1 deg spread over every window (gravity's share of
    // the velocities, g x tilt x shot length), which costs the other windows far
    // less than the step costs its own; every later round starts from that
    // bent solve, where no window stands out. The Cauchy loss caps a window's
    // cost at a logarithm, so keeping the step in its own window is the cheaper
    // solution. 225 = 9 dof x 5^2: windows up to 5x their datasheet sigma (real
    // takes' noise) stay in the loss's quadratic part; above it, as on the EuRoC
    // recording (7-20x), the first solve weighs the windows less, which the
    // noise estimation of the later rounds corrects. The later rounds use no
    // loss: there the far-off windows are left out (RejectImuWindows).
    double first_solve_imu_cauchy_chi2 = 225;
    // Per Ceres solve: the iteration limit and Ceres' convergence tolerances
    // (ceres::Solver::Options function / gradient / parameter_tolerance).
    int max_iterations = 60;
    double function_tolerance = 1e-6;
    double gradient_tolerance = 1e-10;
    double parameter_tolerance = 1e-8;
    bool compute_covariance = true;
  } ba;

  // The outlier rounds (solver/outliers.h) and which frames count as solved
  // (solver/finalize.h).
  struct Outliers {
    // Rejection: observation norm > threshold * sigma_robust, where
    // sigma_robust = 1.4826 MAD of the per-axis residuals. 3.44 = the 99.73%
    // quantile ("3 sigma") of the norm of a 2D Gaussian.
    double threshold = 3.44;
    int rounds = 2;                      // reject + re-solve rounds
    int min_observations_per_frame = 6;  // fewer inliers and no IMU: frame not solved
    // A frame with at least min_observations_per_frame observations of which
    // fewer than this fraction are inliers is not solved; fewer than
    // degraded_inlier_fraction inliers overall: a "solve degraded" warning.
    double min_inlier_fraction = 0.5;
    double degraded_inlier_fraction = 0.8;
  } outliers;

  // IMU noise from the residuals (solver/imu_weights.h; docs/solver.md "IMU
  // noise off by 3x"): variance factors of the accelerometer and gyro noise
  // (white noise and bias random walk) estimated after each outlier round,
  // the noise scaled by them for the next solve; then up to `iterations`
  // more solves until both change by less than `tolerance` (relative).
  // Factors clamped to [scale_min, scale_max].
  // enabled false: --no-imu-noise-estimation (the assumed imu_noise throughout).
  struct ImuNoiseEstimation {
    bool enabled = true;
    int iterations = 3;
    double tolerance = 0.1;
    // Real MEMS units run 5-20x their datasheet density (variance 25-400x;
    // issue 13: EuRoC V1_02), so the upper clamp is far above that.
    double scale_min = 1.0 / 30.0, scale_max = 1e4;
  } imu_noise_estimation;

  // Long shots (docs/solver.md "Long shots: keyframes"; solver/keyframes.h):
  // solved on every stride-th frame, then densified to every frame.
  // stride 0: automatic: a shot of more than auto_frames frames gets the
  // stride at which the median track spans track_span keyframes (median
  // observations per track / span, rounded, within 2..16); shorter shots
  // every frame (stride 1).
  struct Keyframes {
    int stride = 0;
    int auto_frames = 300;
    double track_span = 8.0;
    int densify_rounds = 2;  // structure-only + motion-only rounds, each with rejection
  } keyframes;

  std::function<void(const std::string&)> progress;  // stderr lines from the CLI

  // The loading switches (input, and use_imu: with --no-imu kdi.bin is not
  // read at all) as LoadSolverInput takes them.
  SolverInputOptions LoadOptions() const;

  // True if the options are usable; else false with *why (when given) naming
  // the first field out of range and its value.
  bool Check(std::string* why = nullptr) const;
};

// A progress line (options.progress; none when unset).
inline void Progress(const SolveOptions& o, const std::string& msg) {
  if (o.progress) o.progress(msg);
}

}  // namespace pt

// The verdict on a finished solve (issues 13 and 15): good, degraded or
// failed, with every reason named, per frame where it is per frame.
// `pupiltrack solve` prints the reasons before its "wrote" line, writes them
// to report.json "verdict" and exits with the verdict's code
// (docs/solver.md "Verdict and exit codes"):
//   0  good: every check below passed;
//   2  solved, degraded: the outputs are written and usable with care (the
//      report names what is weak: frames not solved, structure without
//      parallax, an IMU far noisier than its class, ...);
//   3  failed: the outputs are written for inspection but the solve is not a
//      camera (most frames unsolved, most tracks disagreeing, residuals of
//      many pixels, cameras thrown kilometres away);
//   1  (the CLI's own) input or usage error, nothing solved.
//
// The checks, in terms of the result and the input (thresholds in
// VerdictOptions, chosen for a matchmove plate of 0.1-0.5 px track noise):
//  - frames: any frame not solved -> degraded; more than a fifth not
//    solved (or fewer than 2 solved) -> failed.
//  - inliers: fraction of observations kept < degraded_inlier_fraction ->
//    degraded, < failed_inlier_fraction -> failed.
//  - residuals: the inliers' per-axis RMS > degraded_rms_px -> degraded,
//    > failed_rms_px -> failed (random tracks fit at hundreds of px; a real
//    plate at well under 1 px).
//  - jumps: a camera centre that moves between consecutive solved frames by
//    more than jump_factor x the median step and more than jump_min_m ->
//    degraded (named per frame); any step faster than max_speed_mps (the
//    speed of sound: no film camera moves faster) -> failed.
//  - parallax: the median over points of the largest angle between two of
//    a point's rays (camera centre to point) < min_parallax_deg -> the
//    structure (point depths) and, without an IMU, the positions are not
//    determined -> degraded, and the rotations (and td and biases) are what
//    the report should be read for.
//  - depths: points behind a camera that sees them, as a fraction of the
//    solved points > max_bad_point_fraction -> degraded (a sign of a wrong
//    solve). Points with a triangulation angle under depth_undetermined_deg
//    (their depth unknown: seen only while the camera rests, or too far)
//    are counted and listed (track ids) and solve warns, but they do not
//    degrade a solve: a real take's rests before "action" and after "cut"
//    have them by the hundred and the cameras are not the worse for them;
//    when they are the majority, the median parallax is under 0.05 deg and
//    the parallax check below names it.
//  - static: every solved camera within static_rotation_deg and
//    static_position_m of the first -> degraded: td is not determined (at
//    rest the inertial increments change with td only through the sensor
//    noise at the window bounds, so the solve's td sigma is the noise's) and
//    the tilt rests on the accelerometer-bias prior.
//  - consistency: three or more of frames / inliers / residuals / jump at
//    degraded -> failed (together they are not a hard shot but a wrong
//    solution).
//  - uncertainty: with the IMU, the covariance not computed (not positive
//    definite) -> degraded (vision-only solves report no sigmas); with the IMU, the noise estimate (variance components) not
//    settled (the last estimate beyond 3 relative sigmas of the factors the
//    final solve used) or beyond max_imu_variance_factor (the IMU ~30x worse
//    than its class in sigma: the inertial part explains nothing) ->
//    degraded; the metric scale's relative sigma > max_scale_rel_sigma ->
//    degraded.
#pragma once

#include <string>
#include <vector>

#include "solver/shot_input.h"

namespace pt {

struct SolveResult;       // solver/solve.h (which holds a SolveVerdict)
struct SolveUncertainty;  // solver/state.h

struct VerdictOptions {
  double failed_unsolved_fraction = 0.2;
  double degraded_inlier_fraction = 0.8, failed_inlier_fraction = 0.5;
  double degraded_rms_px = 1.5, failed_rms_px = 6.0;
  double jump_factor = 25.0, jump_min_m = 0.5;
  double max_speed_mps = 343.0;
  double min_parallax_deg = 0.5;
  double depth_undetermined_deg = 0.05;
  double max_bad_point_fraction = 0.05;
  double max_imu_variance_factor = 1000.0;
  double max_scale_rel_sigma = 0.05;
  // Static camera: every solved frame within these of the first.
  double static_rotation_deg = 0.05, static_position_m = 0.005;
};

enum class VerdictLevel { kGood = 0, kDegraded = 1, kFailed = 2 };

struct VerdictReason {
  std::string check;    // "frames", "inliers", "residuals", "jump", "parallax", ...
  VerdictLevel level = VerdictLevel::kDegraded;
  std::string message;  // one line, with the figures
  std::vector<long long> frames;  // video frame numbers where it is per frame
};

struct SolveVerdict {
  VerdictLevel level = VerdictLevel::kGood;
  std::vector<VerdictReason> reasons;
  // Figures the checks used (report.json "verdict").
  int frames_total = 0, frames_solved = 0;
  double inlier_fraction = 0, rms_px = 0;
  double median_parallax_deg = 0;  // -1: no point seen from two solved frames
  int points_checked = 0, points_behind = 0, points_depth_undetermined = 0;
  std::vector<long long> depth_undetermined_ids;  // their track ids, ascending
  double path_length_m = 0, max_speed_mps = 0;
  double rotation_span_deg = 0, position_span_m = 0;  // largest from the first solved frame
  bool static_camera = false;
  // Not determined by this shot (named for the report): "positions",
  // "structure", "scale", "td".
  std::vector<std::string> not_determined;
};

// "good", "degraded", "failed".
const char* VerdictName(VerdictLevel level);
// Exit code of `pupiltrack solve` for a verdict: 0 / 2 / 3.
int VerdictExitCode(VerdictLevel level);

SolveVerdict AssessSolve(const SolverInput& input, const SolveResult& result, bool use_imu,
                         const VerdictOptions& options = VerdictOptions());

// The verdict's "not determined" applied to the covariance's statuses
// (uncertainty->determination, report.json "determination"), where the
// covariance alone cannot see it: "td" marks "td_s" not determined (a static
// camera: its covariance sigma is the sensor noise's, not a measurement of
// td), "scale" marks "scale_relative" weak. Each changed entry gets a
// status_note naming the verdict's check. Other entries are left as they are.
void ApplyVerdictToDetermination(const SolveVerdict& verdict, SolveUncertainty* uncertainty);

}  // namespace pt

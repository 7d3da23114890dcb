// Outliers of a solve at its current state: the reprojection residuals,
// the rejection of observations beyond a robust threshold (RejectOutliers),
// and the inertial windows' chi-squares (InertialChi2), the rejection of
// far-off windows (RejectImuWindows) and their report (ReportImuWindows).
// The rounds that call them are solver/solve_frames.cc's and the densify of
// solver/keyframes.cc.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// Residual (pixels) of every observation at the current state; ok[i] false
// when it does not project or its frame / point is not solved.
void ComputeResiduals(const SolverInput& in, const SolveState& s, std::vector<Eigen::Vector2d>* r,
                      std::vector<bool>* ok);

// Outlier rejection at the current state: robust sigma = 1.4826 MAD of the
// per-axis residuals of the observations in use; use[i] = it projects and
// its norm <= outlier_threshold * robust sigma. sigma (in/out) becomes the
// robust sigma unless the noise is given (--noise-px).
void RejectOutliers(const SolverInput& in, const SolveState& s, const SolveOptions& opt,
                    std::vector<bool>* use_io, double* sigma);

// Chi-square of the inertial residuals at the current state, split into the
// rotation rows (gyro noise) and the velocity / position rows (accelerometer
// noise): per window, r = the raw preintegration residual (9), Sigma = its
// covariance, chi2_th = r_th^T Sigma_th^-1 r_th, chi2_vp = r_vp^T Sigma_vp^-1
// r_vp with the marginal blocks (docs/solver.md "IMU noise from the
// residuals").
struct ImuChi2 {
  double th = 0, vp = 0;
  int windows = 0;
};
ImuChi2 InertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s);
// Progress line: the inertial chi-square per window (InertialChi2).
void ProgressInertialChi2(const SolverInput& in, const SolveOptions& opt, const SolveState& s,
                          const std::string& prefix);

// Far-off inertial windows (issue 13: a glitch, a bump the samples alias, a
// saturation the decoder could not see): at the current state, window w's
// chi-square X_w = r^T Sigma^-1 r (9 dof, the raw preintegration residual and
// its covariance at the noise in `opt`) is compared with the median over the
// windows, which is scale-free (the IMU noise may still be off by 5x before
// its estimate). X_w > kWindowRejectFactor x median: left out (window_rejected
// for every frame window it spans), like a gap: the frames either side rest on
// the tracks there, the biases stay linked by their random walk. The factor,
// 20, is not chi-square_9's (5.37 at 1 - 1e-6): the windows' chi-squares are
// far from chi-square_9 (clean windows reach 5.4x on the ideal handheld, 10.3x
// on the real take, 14.1x on the EuRoC cut; docs/solver.md "Far-off inertial
// windows"). Recomputed at every call over all covered windows, the rejected
// ones included (a window comes back when it agrees again). One 20 ms glitch of 2 rad/s and 15
// m/s^2 on a 48-frame handheld: 43/48 frames, 4.9 mm, 1.58 deg (degraded) before; ctest -R
// solver/imu_glitch.
constexpr double kWindowRejectFactor = 20.0;
constexpr int kWindowRejectMinWindows = 8;  // fewer: no median worth the name
struct WindowRejection {
  int rejected = 0, windows = 0;
  double median = 0, largest_kept = 0;  // chi-squares; the largest kept in median units
  std::vector<std::string> lines;       // "frames A-B: chi2 X (F x the median)"
};
WindowRejection RejectImuWindows(const SolverInput& in, const SolveOptions& opt, SolveState* s);
// Progress lines of a window rejection (with `prefix`); returns r.
WindowRejection ProgressWindowRejection(const SolveOptions& opt, WindowRejection r,
                                        const std::string& prefix);
// The warning of a window rejection that left windows out (none otherwise).
void WarnWindowRejection(const WindowRejection& r, const std::string& prefix,
                         std::vector<std::string>* warnings);

// Every covered window's chi-square at the solution, at the final IMU noise
// (SolveResult::imu_windows).
std::vector<ImuWindowReport> ReportImuWindows(const SolverInput& in, const SolveOptions& opt,
                                              const SolveResult& res);

}  // namespace pt

// Batch initialisation of the solve (never reads truth/; docs/solver.md "Init").
//
// 1. Rotations from the gyro: R_G_B(k) = prod dR of the preintegrated
//    windows between consecutive frame times (zero bias), R_G_B(first) = I:
//    a frame G whose yaw is the first body orientation; gravity in G unknown.
//    A frame whose window is not covered by samples keeps the previous
//    frame's angular step.
// 2. With rotations known, the rest is (nearly) LINEAR, solved in one sparse
//    least-squares problem (Ceres, landmarks eliminated first):
//    - every observation, ray (o_C, d_C) of the non-central camera:
//        r = w * (d_G x (P_G - p_k - R_G_B(k) (t_B_C + R_B_C o_C))),
//        d_G = R_G_B(k) R_B_C d_C, w = f_px / (sigma_px * rho) with rho the
//        current point distance (iteratively reweighted: the perpendicular
//        distance of P from the ray over the distance ~ an angle in pixels);
//    - every IMU window k -> k+1 (Forster eq. 33, accel bias first order):
//        R_k^T (v_{k+1} - v_k - g dt) - (dv + dv_dba b_a)
//        R_k^T (p_{k+1} - p_k - v_k dt - g dt^2 / 2) - (dp + dp_dba b_a),
//        whitened by the [dv, dp] block of the preintegrated covariance;
//    - |g_G| = 9.80665 (soft), weak priors b_a ~ 0 and, for each point, a
//      depth of default_depth_m along its first ray with a weight 1e-3 of a
//      measurement, so points without parallax (pure rotation, nodal pans)
//      sit at the default depth instead of being triangulated from noise.
//    p_first = 0 is held (gauge; yaw is held by the fixed rotations). There is
//    no separate 2-point / essential-matrix step: with the gyro rotations the
//    translation-and-structure problem is linear, solved globally over all
//    frames and robustified (Huber) instead of RANSAC.
// 3. W = G rotated so that g_G maps to (0, 0, -9.80665); velocities, points,
//    poses rotated likewise; gyro bias 0, td 0.
#pragma once

#include <string>
#include <vector>

#include "core/result.h"
#include "imu/preintegration.h"
#include "solver/solve.h"

namespace pt {

struct InitReport {
  int imu_windows = 0;        // frame-to-frame windows preintegrated
  int uncovered_windows = 0;  // windows outside the inertial stream
  double gravity_norm = 0;    // |g_G| found (m/s^2)
  double median_depth_m = 0;  // median point distance after the init
  double parallax_deg = 0;    // median ray angle between a point's first and last view
  int irls_passes = 0;
  std::vector<std::string> warnings;
};

// Fills `state` (all frames, all landmarks) from `input`. `usable` (per
// observation) marks observations whose ray could be formed. Requires the
// inertial stream (input.has_imu) for the rotations; fails otherwise.
Status InitializeStates(const SolverInput& input, const SolveOptions& options, SolveState* state,
                        InitReport* report);

// Frame-to-frame preintegrated windows at the given time offset and per-frame
// linearisation biases (bias[k] for the window starting at frame k; empty:
// zero). Entry k is the window [t_k + td, t_{k+1} + td]; valid[k] false where
// the samples do not cover it (or no inertial stream).
struct FrameWindows {
  std::vector<PreintegratedImu> pim;
  std::vector<bool> valid;
};
FrameWindows PreintegrateFrameWindows(const SolverInput& input, const ImuNoiseParams& noise,
                                      double td_s,
                                      const std::vector<std::array<double, 6>>& bias = {});

}  // namespace pt

// Batch initialisation of the solve (never reads truth/; docs/solver.md
// "Initialisation"). Staged so that every stage starts from a well-posed
// point; the earlier one-problem version (all positions at zero, gravity
// guessed) fell into local minima (handheld seed 6: 13 deg tilt, scale 3x).
//
// Inputs per observation: the body-frame ray of its pixel, direction
// d_B = R_B_C d_C and origin o_B = T_B_C o_C (the non-central camera's ray,
// CookeCamera::RayFromPixel, in the frame's own T_B_C).
//
// IMU-aided (options.use_imu):
// 1. Rotations from the gyro: R_G_B(k) = prod dR of the preintegrated windows
//    [t_m, t_{m+1}] at a gyro bias b_g and a time offset td (the vision
//    candidate's estimate, else 0), G = the first body frame.
//    b_g first (solver/gyro_bias_init.h, issue 13): candidates tried in turn,
//    stages 2-4 run from each until the alignment is plausible
//    (PlausibleAlignment: linear |g| within 1 m/s^2 of 9.80665, |b_a| <= 0.5
//    m/s^2, the robust ray sigma of the kept stage <= 4 track-noise sigmas:
//    sqrt(median(e^2) / (2 ln 2)), so a track set's outliers do not count);
//    none: the
//    least implausible (sum of the three ratios to their bounds), warning.
//    a. "vision": the visual relative rotations of the frame pairs (k, k+s),
//       s = 1, 2, 4, 8 (epipolar pose with parallax, Wahba without) against
//       the gyro's, linear least squares in [b_g, td] on dR_dbg and
//       dtheta_dtd, re-preintegrated and solved again twice; used (its b_g
//       and its td) if its 1-sigma is below 0.01 rad/s;
//    b. "static": the mean gyro over the longest static stretch (>= 1 s of
//       frames whose tracks move by a median below 3 sigma / f, the gyro's
//       spread about its mean below 0.1 rad/s);
//    c. "zero": the former init.
//    Order: zero first unless a candidate lies beyond 3 gyro_bias_prior_sigma,
//    then a, b, c (GyroBiasCandidates in init_gyro.h says why).
//    None plausible: another start (VisionStructureStart, issue 13;
//    SolveOptions::init.retry_from_vision_structure): the rotations of the
//    vision-only structure (the --no-imu init below) instead of the gyro
//    chain, the windows at the vision candidate's b_g and td, stages 2-4
//    from there; kept if plausible or less implausible (a 2 s IMU gap on a
//    96-frame handheld: the gyro chain's best |b_a| 0.79 m/s^2 and ray sigma
//    2.15 px, failed; from the structure |b_a| 0.06, 0.38 px, solved at 0.55
//    mm). The same start also when the kept candidate is plausible but its
//    ray sigma is above init.restart_above_sigmas (3) track sigmas, from
//    the kept candidate's b_g and td, kept if plausible and closer to the
//    tracks (the ideal focus_pull: 1.65 -> 0.35 px, the adjustment's
//    iterations 99 -> 61). The stages: solver/init_stages.h.
//    The kept b_g goes into the state (every frame's b_g), and the kept
//    candidate's td (the full solve refines it).
// 2. Vision stage (A): structure and positions up to scale, rotations fixed:
//    points in inverse depth rho (1/m) along their first ray (InitRayCost),
//    p_first = 0, a weak depth prior (log depth ~ ln default_depth_m +- 1)
//    that sets the (arbitrary) scale and holds points without parallax,
//    Huber.
// 3. Inertial alignment (B): scale s, gravity g_G, velocities,
//    accelerometer bias, with the vision positions held by a tie
//      (p_k - s pv_k) / sigma_tie,  sigma_tie = 1e-3 median depth (m),
//    on the frames with at least 8 stage-A observations (others free), the
//    IMU rows of every window (Forster eq. 33, accel bias to first order)
//      R_k^T (v_{k+1} - v_k - g dt) - (dv + dv_dba b_a)
//      R_k^T (p_{k+1} - p_k - v_k dt - g dt^2 / 2) - (dp + dp_dba b_a),
//    whitened by the [dv, dp] block of the window covariance, |g| = 9.80665
//    (soft), s ~ 1 +- 3, b_a ~ 0 +- accel_bias_prior_sigma.
// 4. Joint refinement (C), rotations fixed: rays (InitRayCost) + IMU rows +
//    the priors, from the scaled stage-A / stage-B values. Quality check: the
//    robust ray sigma (px) after C must not exceed 1.5x that after A plus
//    0.5 sigma; otherwise stage B's values are kept (warning).
// 5. W = G rotated so that g_G maps to (0, 0, -9.80665); b_a, b_g and the
//    candidate's td into the state.
//
// Vision only (--no-imu): the gyro is not used.
// 1. Rotation chain: frame-to-frame rotations from the bearings of common
//    tracks (Wahba / Kabsch: R_{k,k+1} maximises sum d_k . R d_{k+1},
//    translation neglected; two reweighting rounds drop bearings beyond 3x
//    the median angle). Only a local guess: it absorbs the translation flow
//    (dolly: 15 deg over the shot), so it seeds relative rotations between
//    nearby frames, never the trajectory.
// 2. Incremental seed (VisionSeed, structure from motion, central
//    approximation in the epipolar step, exact rays elsewhere):
//    a. Pair: frames (a, a + s), s in 1, 2, 3, 5, 8, ... (x1.5), >= 20 common
//       tracks; parallax = median bearing angle left after the pair's Wahba
//       rotation; score = n min(parallax / 2 deg, 1). Below
//       max(20 sigma / f_px, 0.05 deg) there is no parallax to start from
//       (nodal pan): positions seeded at zero (the former seed, warning).
//    b. Relative pose: epipolar residual (EpipolarCost: d_a . (t x R d_b)
//       normalised to an angle; t on the unit sphere; Huber) refined from
//       the chain's and the pair's Wahba rotation and the two rotations of
//       the linear 8-point essential matrix, each with t = the linear
//       solution for that rotation and the three axes; of every refined
//       solution both signs of t are tested for cheirality (>= 90 % of the
//       points in front of both frames); the lowest cost wins. Starting from
//       the chain's rotation alone converged to the wrong sign of t on
//       handheld (the rotation-translation ambiguity).
//    c. Points triangulated (midpoint over the rays of the model's frames,
//       widest ray angle >= max(10 sigma / f_px, 0.1 deg), in front of
//       every ray); bundle adjustment (SeedRayCost: d x normalize(P - o),
//       world points, Huber; frame a fixed).
//    d. Repeatedly the frame seeing the most triangulated points (>= 6) is
//       resected: rotation = nearest model frame's times the chain's
//       relative rotation, position linear given it, then pose refinement;
//       new points triangulated; a bundle adjustment whenever the model grew
//       by a fifth. Frames never reached take the chain's rotation and the
//       nearest model frame's position.
//    e. Into the first body frame, scaled so that the median observation
//       depth is default_depth_m (the depth prior's scale); rho along each
//       track's first ray from its point (1 / default_depth_m if none).
// 3. Stage A with a free rotation correction per frame (R_k Exp(phi_k),
//    phi_first = 0: InitRayRotCost), i.e. a ray bundle adjustment from that
//    seed. W = the first body frame, scale from the depth prior (the final
//    solve holds the distance from the first frame to the farthest).
// Measured (seed 1, default noise, final solve, eval's similarity
// alignment): handheld 0.006 deg / 0.66 mm, dolly 0.003 deg / 0.28 mm,
// focus_pull 0.010 deg / 0.46 mm (was 3.7 deg, 15 deg, 0.008 deg); nodal_pan
// unchanged (rotation-only seed).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/result.h"
#include "imu/preintegration.h"
#include "solver/frame_windows.h"
#include "solver/options.h"
#include "solver/state.h"

namespace pt {

struct InitReport {
  int imu_windows = 0;        // frame-to-frame windows preintegrated
  int uncovered_windows = 0;  // windows outside the inertial stream
  double gravity_norm = 0;    // |g_G| of the unconstrained linear alignment (m/s^2)
  double median_depth_m = 0;  // median point distance after the init
  double parallax_deg = 0;    // median ray angle between a point's first and last view
  // Robust per-axis ray residual sigma (px; the median's, outliers left
  // out: vi_init.cc RayRobustSigmaPx) after stage A, and after stage C (0:
  // not run).
  double vision_sigma_px = 0;
  double joint_sigma_px = 0;
  double scale = 0;           // stage-B scale of the vision positions
  Eigen::Vector3d accel_bias = Eigen::Vector3d::Zero();  // m/s^2, body
  bool joint_rejected = false;  // stage C failed the quality check
  // Gyro bias of the init (solver/gyro_bias_init.h): the one the rotations
  // were integrated with, where it came from ("vision", "static", "zero"),
  // the vision estimate's 1-sigma (rad/s, largest axis) and the pairs it used.
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();
  std::string gyro_bias_source = "zero";
  Eigen::Vector3d gyro_bias_vision = Eigen::Vector3d::Zero();
  double gyro_bias_vision_sigma = 0;
  double td_vision_s = 0;  // td estimated with the vision gyro bias (not carried)
  int gyro_bias_pairs = 0;
  double gyro_bias_rms_rad = 0;  // RMS misfit of the pairs' rotations after the fit
  bool static_found = false;  // a static stretch (frames static_first..static_last)
  long long static_first = 0, static_last = 0;
  Eigen::Vector3d gyro_bias_static = Eigen::Vector3d::Zero();
  bool plausible = true;              // the kept alignment passed PlausibleAlignment
  std::vector<std::string> attempts;  // one line per gyro-bias candidate tried
  std::string vision_seed;       // --no-imu: how the positions were seeded
  std::vector<std::string> warnings;
};

// Fills `state` (all frames, all landmarks) from `input`. IMU-aided when
// options.use_imu (requires input.has_imu), vision only otherwise.
Status InitializeStates(const SolverInput& input, const SolveOptions& options, SolveState* state,
                        InitReport* report);

}  // namespace pt

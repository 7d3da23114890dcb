// Keyframed solve of long shots (docs/solver.md "Long shots: keyframes").
//
// A shot of more than SolveOptions::keyframe_auto_frames frames is solved in
// two levels, because the bundle adjustment's reduced camera system couples
// every pair of frames that share a landmark: with ~60-frame tracks its
// factorisation and Schur complement cost grow with (track length)^2 per
// landmark, and a 500-frame full solve took 2 minutes.
//   1. Keyframes: every stride-th frame plus the last (SelectKeyframes). The
//      whole solve (initialisation, bundle adjustment, outlier rounds,
//      covariance) runs on the keyframe sub-shot (SubsetFrames): the IMU
//      windows are then keyframe to keyframe, tracks cover stride times fewer
//      frames.
//   2. Densify: every frame's state from the keyframes' (PropagateState:
//      IMU prediction from the previous keyframe), then densify_rounds rounds
//      of a motion-only adjustment of all frames (solver/bundle_adjust.h,
//      BundleAdjustConfig::hold_landmarks: every frame's pose, velocity and
//      biases and td are solved; the landmarks are held, IMU-aided up to one
//      similarity of the whole structure, which is then applied to every
//      point) with outlier rejection (observations and far-off IMU windows),
//      then a structure-only refinement of every landmark from all its
//      observations (RefinePoints); a last outlier rejection at the end.
// The reported covariance (td, biases, tilt, scale) is the keyframe solve's.
#pragma once

#include <array>
#include <functional>
#include <vector>

#include "core/result.h"
#include "imu/preintegration.h"
#include "lie/se3.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// Frame indices of the keyframes: 0, stride, 2 stride, ... and the last frame.
// stride <= 1: every frame.
std::vector<int> SelectKeyframes(int num_frames, int stride);

// The sub-shot of the given frames (ascending indices into in.frames): their
// frames and cameras, their observations (frame_index renumbered, landmark
// indices unchanged: the same track_ids), the inertial stream as is.
SolverInput SubsetFrames(const SolverInput& in, const std::vector<int>& frames);

// IMU prediction of the state at the end of a preintegrated window from the
// state at its start (Forster et al. 2017, eq. 26-28, biases at the window's
// linearisation point, g the world gravity):
//   R_j = R_i dR,  v_j = v_i + g dt + R_i dv,  p_j = p_i + v_i dt + g dt^2/2 + R_i dp.
void PropagateState(const PreintegratedImu& pim, const Eigen::Vector3d& g_W, const SE3d& T_i,
                    const Eigen::Vector3d& v_i, SE3d* T_j, Eigen::Vector3d* v_j);

// Structure-only refinement of one landmark p_W (in/out) from its
// observations `obs` (indices into in.observations) with the frames' camera
// poses T_W_C fixed: Levenberg-Marquardt on the whitened reprojection
// residuals (ReprojectionCostAnalytic, sigma_px) with the Huber weight at
// huber_sigmas (IRLS). Returns false when fewer than two observations
// project or the normal equations are singular (the point is then left as it
// was).
bool RefinePoint(const SolverInput& in, const std::vector<SE3d>& T_W_C, const std::vector<int>& obs,
                 double sigma_px, double huber_sigmas, Eigen::Vector3d* p_W);

// Midpoint triangulation of a landmark from the world rays of its
// observations (CookeCamera::RayFromPixel through T_W_C): argmin_P sum |(I -
// d d^T)(P - o)|^2 (TriangulateMidpoint, solver/triangulate.h); false when
// the rays are near parallel (smallest eigenvalue below 1e-6 of the largest)
// or the point is behind a ray origin.
bool TriangulateObservations(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                             const std::vector<int>& obs, Eigen::Vector3d* p_W);

// Structure-only pass over every landmark: its observations i with use[i]
// in frames with frame_ok; from the current point when valid[j] (else
// TriangulateObservations), then RefinePoint. valid[j] is set to whether it
// succeeded (at least two observations project). `threads` workers.
// Returns the number of valid landmarks.
int RefinePoints(const SolverInput& in, const std::vector<SE3d>& T_W_C,
                 const std::vector<bool>& frame_ok, const std::vector<bool>& use, double sigma_px,
                 double huber_sigmas, int threads, std::vector<std::array<double, 3>>* points,
                 std::vector<bool>* valid);

// The keyframe stride of a solve: options.keyframes.stride when > 0, else
// automatic (SolveOptions::keyframe_stride): 1 for a shot of at most
// keyframe_auto_frames frames, else the stride at which the median track spans
// keyframe_track_span keyframes, within 2..16.
int KeyframeStride(const SolveOptions& opt, const SolverInput& in);

// The whole solve of a (sub-)shot, assessed: SolveLoaded (solver/solve.h),
// handed in by it so that this file does not call back into solve.cc.
using CoreSolve = std::function<Result<SolveResult>(const SolverInput&, const SolveOptions&)>;

// The keyframed solve at `stride` (> 1): the whole solve (`solve`) on the
// keyframe sub-shot, after an IMU noise probe on a coarser set when the
// keyframes are too many for the noise estimate (kMaxVceUnknowns), then the
// densify above. The result is not assessed (SolveLoaded does it).
Result<SolveResult> SolveKeyframed(const SolverInput& in, const SolveOptions& opt, int stride,
                                   const CoreSolve& solve);

}  // namespace pt

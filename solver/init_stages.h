// The initialisation's stages A-C (vi_init.h steps 2-4: vision structure,
// inertial alignment, joint refinement) as one pass from given rotations,
// and the ray helpers InitializeStates shares with them. InitializeStates
// (vi_init.cc) runs a pass per gyro-bias candidate, and one from the
// vision-only structure's rotations when none is plausible.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/result.h"
#include "solver/frame_windows.h"
#include "solver/init_costs.h"
#include "solver/init_gyro.h"
#include "solver/init_rays.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/vi_init.h"

namespace pt {

// Observation i usable as a ray constraint against its landmark's first ray
// (a ray of its own, the landmark's first ray in another frame).
bool IsConstraint(const SolverInput& in, const Rays& rays, size_t i);

// The ray pair of observation i and its landmark's first ray, weighted by
// the frame's focal length over sigma_px (a residual in pixels).
RayGeometry Geometry(const SolverInput& in, const Rays& rays, size_t i, double sigma_px);

// Calls fn(i, j, kf, k) for every observation i usable as a ray constraint
// (IsConstraint): landmark j, the frame kf of its first ray, its own frame k.
template <typename Fn>
void ForEachConstraint(const SolverInput& in, const Rays& rays, Fn fn) {
  for (size_t i = 0; i < in.observations.size(); ++i) {
    if (!IsConstraint(in, rays, i)) continue;
    const Observation& o = in.observations[i];
    const int j = o.landmark_index;
    fn(i, j, in.observations[rays.first_obs[j]].frame_index, o.frame_index);
  }
}

// Robust per-axis sigma (px) of the ray residuals of the landmarks in `use`
// (sqrt(median(e^2) / (2 ln 2)); init_stages.cc says why the median).
double RayRobustSigmaPx(const SolverInput& in, const Rays& rays,
                        const std::vector<Eigen::Matrix3d>& R,
                        const std::vector<Eigen::Vector3d>& p, const std::vector<double>& rho,
                        const std::vector<bool>& use);

// The solution of one pass of stages A-C (RunStages), from the rotations in
// R (IMU-aided: the gyro chain of the windows, or the vision-only
// structure's; vision only: the Wahba chain, refined by the seed and stage
// A): rotations, positions, velocities, inverse depths, gravity and
// accelerometer bias, with rep's stage figures and warnings.
struct InitSolution {
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p, v;
  std::vector<double> rho;
  Eigen::Vector3d g_G = Eigen::Vector3d(0, 0, -kGravity), ba = Eigen::Vector3d::Zero(),
                  bg = Eigen::Vector3d::Zero();
  double td_s = 0;  // the windows' time offset (GyroCandidate::td_s)
  InitReport rep;
  // Per frame window: covered but left out as far off (FlagGyroDisagreement,
  // stage B); handed to the solve as SolveState::window_rejected.
  std::vector<bool> window_off;
};

// One pass of stages A-C (vi_init.h steps 2-4) over the landmarks in
// has_point, with nobs_frame their constraints per frame; win and chain the
// IMU windows and their chain (IMU-aided; empty vision only).
Status RunStages(const SolverInput& input, const SolveOptions& options, const Rays& rays,
                 const std::vector<bool>& has_point, const std::vector<int>& nobs_frame,
                 const FrameWindows& win, const GyroChain& chain, InitSolution* sol);

}  // namespace pt

// The solve of a shot on every frame (docs/solver.md): the stages in order,
//   InitializeStates (solver/vi_init.h; --no-imu: solver/vision_seed.h)
//   -> ImuLinked, resection of the frames no window reaches (solver/resect.h)
//   -> the first bundle adjustment (solver/bundle_adjust.h; Cauchy loss on
//      the inertial windows, SolveOptions::first_solve_imu_cauchy_chi2)
//   -> outlier rounds (solver/outliers.h: observations, far-off windows),
//      each re-solved; then the IMU noise re-solves until the variance
//      factors settle (solver/imu_weights.h); covariance from the last
//      outlier round on
//   -> FinalizeResult (solver/finalize.h).
// SolveLoaded (solver/solve.h) dispatches here for short shots and for the
// keyframe sub-shot of a long one (solver/keyframes.h).
#pragma once

#include "core/result.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// The solve above on every frame of `in` (not assessed: no verdict, no
// imu_windows; SolveLoaded adds them).
Result<SolveResult> SolveEveryFrame(const SolverInput& in, const SolveOptions& opt);

}  // namespace pt

// The solve: shot tracks + inertial stream + per-frame Cooke cameras ->
// camera motion (docs/solver.md, ../shared/DESIGN.md, issue 5).
//
//   SolverInput (solver/shot_input.h), SolveOptions (solver/options.h)
//     -> InitializeStates (solver/vi_init.h): gyro rotations, linear
//        visual-inertial structure / velocity / gravity / accel-bias solve
//     -> BundleAdjust (solver/bundle_adjust.h): Ceres, reprojection (robust)
//        + IMU preintegration + bias random walk, one time offset td;
//        relinearised, outliers rejected (solver/outliers.h), re-solved
//     -> SolveResult (solver/state.h; camera.csv, points.csv, report.json:
//        solver/outputs.h)
// The stages run in solver/solve_frames.h, long shots in solver/keyframes.h;
// this file dispatches between the two (docs/solver.md opens with the map).
//
// Time: exposure(frame k) = poll(frame k) + td on the lens clock (ns, zero at
// the first poll). World W: z up, gravity (0, 0, -9.80665) m/s^2, metres;
// origin = the first frame's body position from the initialisation, yaw = the
// gyro's first-frame orientation (both fixed by the gauge).
#pragma once

#include <string>

#include "core/result.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// Runs the whole solve on an input already loaded. Never reads truth/.
Result<SolveResult> SolveLoaded(const SolverInput& input, const SolveOptions& options);

// Loads SHOT (LoadSolverInput with the options' lens and IMU switches) and solves.
Result<SolveResult> SolveShot(const std::string& shot_dir, const SolveOptions& options,
                              SolverInput* input_out = nullptr);

}  // namespace pt

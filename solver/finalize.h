// The end of a solve: which frames the inertial stream links (ImuLinked;
// a linked frame is solved even with few observations), and the result's
// statistics at the final state (FinalizeResult).
#pragma once

#include <vector>

#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// Final statistics of a solve (its residuals at the state, per frame and
// overall; inliers = use): frames / points that are not finite, points with
// fewer than two inliers and frames with too few inliers and no inertial link
// are marked not solved (never written).
void FinalizeResult(const SolverInput& in, const SolveOptions& opt, const std::vector<bool>& linked,
                    const std::vector<bool>& use, SolveResult* result);

// Frames with an inertial window on either side (covered by the stream).
std::vector<bool> ImuLinked(const SolverInput& in, const SolveOptions& opt);

}  // namespace pt

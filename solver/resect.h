// Resection of the frames the inertial chain does not reach (issue 13).
//
// A frame whose preceding inertial window is not covered (the last frame of
// every shot: its exposure lies td after its poll and no burst follows; the
// frames after a gap in the stream, issue 15) gets its initial pose from the
// init's extrapolation: the last covered gyro step repeated, or the visual
// relative rotation of the pair, which absorbs the translation flow (~1 deg a
// frame on the EuRoC flight). On a fast shot the bundle adjustment then ends
// in a wrong minimum: the frame's young points (first seen one or two frames
// earlier) follow its wrong pose, the old ones become outliers, and the frame
// is dropped (whole flight: frame 1932, 190 inliers of 410).
//
// Here each such frame is resected before the bundle adjustment: its pose
// alone is fitted to its observations of the points the init placed from at
// least kResectMinOtherViews other frames (held fixed), with a Huber loss,
// first at a wide scale (kResectWideHuberPx, nearly least squares) and then
// at the solve's (huber_sigmas x initial_noise_px), from the init's pose and
// from the previous frame's. The fitted pose replaces the init's when it has
// more inliers (residual <= outlier_threshold x the larger of
// initial_noise_px and `points_sigma_px`, the init's robust ray sigma: its
// points are only that good) than the init's pose has.
#pragma once

#include <string>
#include <vector>

#include "solver/options.h"
#include "solver/state.h"

namespace pt {

constexpr int kResectMinOtherViews = 2;
constexpr double kResectWideHuberPx = 30.0;

struct ResectOutcome {
  int frames_tried = 0;     // frames without a preceding window, with enough points
  int frames_replaced = 0;  // frames whose pose the resection replaced
  // Per replaced frame: "frame F: I0 -> I1 inliers of N".
  std::vector<std::string> lines;
};

// Frames k > 0 with needs[k] true are resected (see above); state poses are
// replaced in place. Points, other frames, velocities and biases are not
// touched.
ResectOutcome ResectFrames(const SolverInput& in, const SolveOptions& opt,
                           const std::vector<bool>& needs, double points_sigma_px,
                           SolveState* state);

}  // namespace pt

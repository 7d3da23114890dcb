// The bundle adjustment (docs/solver.md "Bundle adjustment"): one Ceres
// problem over the observations in use (reprojection, Huber) and, IMU-aided,
// the inertial windows between consecutive solved frames (preintegration at
// the state's biases / td, bias random walk, the links over gaps), the weak
// priors (first-frame biases, td; vision only: the distance from the first frame to the farthest), in a
// canonical block order (solver/ordering.h); then, on request, the marginal
// covariance (the reported uncertainties) and the IMU noise estimate's sums.
// Modelled on COLMAP's BundleAdjustmentConfig / BundleAdjuster: the config
// says which blocks are held; the set-up is one method per kind of block.
#pragma once

#include <string>
#include <vector>

#include "solver/imu_weights.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/state.h"

namespace pt {

// The IMU noise estimate needs the dense covariance of every non-landmark
// block: up to this many unknowns (15 a frame: pose, velocity, biases).
constexpr int kMaxVceUnknowns = 6000;

// What one adjustment solves and computes besides the state.
struct BundleAdjustConfig {
  // Landmarks held (the densify stage of a keyframed solve, solver/keyframes.h,
  // a motion-only adjustment): every frame's pose, velocity and biases and td
  // are solved; the landmarks up to one similarity sim = [scale, tilt x, tilt y]
  // of the whole structure about the first frame's position when
  // structure_similarity is given (ReprojectionSimilarityCost; IMU-aided
  // solves), fixed otherwise. false: landmarks and frames solved.
  bool hold_landmarks = false;
  double* structure_similarity = nullptr;  // in/out, only with hold_landmarks
  // The marginal covariance at the solution -> BaOutcome::uncertainty.
  bool covariance = false;
  // The sums of the IMU noise estimate at the solution (solver/imu_weights.h;
  // blocks = 0 when not computed); nullptr: not computed.
  VceSums* vce = nullptr;
};

struct BaOutcome {
  int iterations = 0;
  double cost = 0;
  bool usable = false;
  std::string message;
  SolveUncertainty uncertainty;  // when the covariance was computed
};

// One bundle adjustment over the observations with use[i] = true, at the
// state's current biases / td as the preintegration linearisation point
// (only points seen twice in use are adjusted). Ceres settles at opt's
// tolerances and iteration limit. Warnings (windows skipped, covariance not
// computed, noise estimate skipped) are appended to `warnings`.
BaOutcome BundleAdjust(const SolverInput& in, const SolveOptions& opt, double sigma_px,
                       const std::vector<bool>& use, const BundleAdjustConfig& config,
                       SolveState* s, std::vector<std::string>* warnings);

}  // namespace pt

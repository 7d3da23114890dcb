// The landmark subset of the init's IMU-aided stages A-C (solver/vi_init.h;
// speed, issue 17; docs/solver.md "Speed of the init").
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/init_rays.h"
#include "solver/shot_input.h"

namespace pt {

// The landmarks the IMU-aided stages A-C use (speed, issue 17): the
// stages need the shot's geometry, not every track of it, and their cost is
// per observation (the init was 51 % of a 96-frame focus pull's solve, 82k
// observations, ~860 a frame, in two or three passes of A-C). Greedy, longest
// tracks first (ties by landmark index, deterministic): a landmark is taken
// while one of its frames has fewer than kInitPointsPerFrame taken
// landmarks; every frame keeps min(its own, kInitPointsPerFrame) at least.
// The others get their inverse depth from the init's poses afterwards
// (FillUntakenDepths). Shots with fewer than 2x the cap's observations per
// frame are taken whole.
constexpr int kInitPointsPerFrame = 120;

std::vector<bool> InitLandmarkSubset(const SolverInput& input, const Rays& rays,
                                     const std::vector<bool>& has_point);

// Inverse depths of the landmarks the stages did not use (has_point but not
// taken), from the init's poses: the midpoint of their rays (triangulate.h,
// the keyframed pass's conditioning), in front of every ray; else the
// default depth, as the depth prior leaves a point without parallax.
void FillUntakenDepths(const SolverInput& input, const Rays& rays,
                       const std::vector<bool>& has_point, const std::vector<bool>& taken,
                       const std::vector<Eigen::Matrix3d>& R, const std::vector<Eigen::Vector3d>& p,
                       double d0, std::vector<double>* rho);

}  // namespace pt

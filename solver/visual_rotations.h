// The visual relative rotations of nearby frame pairs, the gyro bias's
// evidence (solver/gyro_bias_init.h, EstimateGyroBias; vi_init.h step 1a).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "solver/gyro_bias_init.h"
#include "solver/init_rays.h"
#include "solver/shot_input.h"

namespace pt {

// Visual relative rotations of the frame pairs (k, k + s), s = 1, 2, 4, 8 (gyro_bias_init.h):
// R_ab from the epipolar pose (RefineEpipolarPose, epipolar_pose.h: the
// EpipolarCost residuals, Huber 3, rotation started at the
// gyro's R_guess[a]^T R_guess[b], the baseline at the linear solution for it)
// when the median bearing angle left after the pair's Wahba rotation is at
// least min_parallax_rad, the Wahba rotation (two reweighting rounds, as
// ChainWahba) otherwise. A refined rotation more than 5 deg from the gyro's
// guess is dropped (a wrong basin; a gyro bias cannot do that in 8 frames).
// sigma_rad: Wahba sqrt(2) sigma_ang / sqrt(n), the epipolar pose 3x that
// (the rotation shares the information with the baseline); sigma_ang =
// sigma_px / f_px. frame_still[k]: the median bearing change from k to k+1
// (no rotation removed) is below still_angle_rad.
std::vector<RelativeRotation> VisualRelativeRotations(const SolverInput& in, const Rays& rays,
                                                      const std::vector<Eigen::Matrix3d>& R_guess,
                                                      double sigma_px, double min_parallax_rad,
                                                      double still_angle_rad,
                                                      std::vector<bool>* frame_still);

}  // namespace pt

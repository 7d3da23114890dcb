// The relative pose of a frame pair from its epipolar residuals, by a small
// dedicated Levenberg-Marquardt (speed, issue 17). The init refines one pose
// per frame pair for the gyro bias (visual_rotations.h: ~640 pairs on a
// 160-frame take): one Ceres problem per pair cost ~24 ms, most of it the
// problem's set-up and per-residual machinery around ~300 one-line residuals;
// this solver minimises the same cost in well under a millisecond.
//
// Cost (the one Ceres minimised: EpipolarCost with a Huber loss, init_rays.h):
//   C(phi, t) = 1/2 sum_m rho(r_m^2),  r_m = w_m EpipolarResidual(R0 Exp(phi), t, a_m, b_m),
//   rho(s) = s for s <= delta^2, 2 delta sqrt(s) - delta^2 above (Huber),
// over phi in R^3 (R = R0 Exp(phi), the rotation b -> a) and t on the unit
// sphere (the baseline direction in a; r is invariant to t's scale, so t
// moves in its tangent plane, t <- normalize(t + B dt), B an orthonormal
// basis of t's complement: 5 parameters).
// Step: the Gauss-Newton normal equations with the Huber weights rho'(r^2)
// (iteratively reweighted least squares: at a fixed point the gradient of C
// is zero, the stationary point Ceres finds too), damped by Levenberg-
// Marquardt (H + lambda diag(H)) dx = -g; a step is kept when C decreases,
// lambda shrinks 3x then, else grows 4x. Jacobians: ceres::Jet<double, 5>
// through EpipolarResidual (the model equation stays the one templated
// function). Stops at Ceres' default tolerances: |dC| <= 1e-6 C, max |g| <=
// 1e-10, |dx| <= 1e-8 (|x| + 1e-8); or after max_iterations.
#pragma once

#include <Eigen/Core>
#include <vector>

namespace pt {

struct EpipolarPoseOptions {
  double huber_delta = 3.0;  // in units of r (weighted residual)
  int max_iterations = 30;
};

struct EpipolarPoseSummary {
  bool usable = false;  // finite cost and parameters, the cost not increased
  int iterations = 0;
  double initial_cost = 0, final_cost = 0;
};

// Refines *phi (start: usually 0) and *t (start: any unit vector; returned
// unit) given the bearings a[m] (frame a) and b[m] (frame b) and their
// weights w[m] (all 1 when w is empty). Throws std::invalid_argument when the
// sizes differ.
EpipolarPoseSummary RefineEpipolarPose(const Eigen::Matrix3d& R0,
                                       const std::vector<Eigen::Vector3d>& a,
                                       const std::vector<Eigen::Vector3d>& b,
                                       const std::vector<double>& w, Eigen::Vector3d* phi,
                                       Eigen::Vector3d* t, const EpipolarPoseOptions& options = {});

}  // namespace pt

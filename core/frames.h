// Fixed frames of the lens, seed section 2.2 with ../shared/spec/ERRATA.md.
//
//   FP: focal plane frame. Origin at the centre of the focal plane, x right,
//       y up (towards the top of the focal plane), z backwards (antiparallel
//       to the viewing direction).
//   B:  body (IMU) frame, seed 2.2.2 (all current /i2 primes): origin at
//       (0.003, -0.034, -0.08) m in FP; z_B = -z_FP;
//       y_B = (-0.260188, 0.965558, 0) in FP (normalised here: the printed
//       digits have norm 1 - 1.1e-7); x_B = y_B x z_B.
//   C:  camera frame at the entrance pupil, x right, y DOWN, z FORWARD
//       (seed 13, the computer-vision convention). R_FP_C = diag(1, -1, -1).
//
// Points map as p_FP = R_FP_B p_B + t_FP_B (Sophus-style names).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace pt {

// Body-frame axes expressed in FP (the columns of R_FP_B).
inline Eigen::Vector3d YAxisBInFP() { return Eigen::Vector3d(-0.260188, 0.965558, 0.0).normalized(); }
inline Eigen::Vector3d ZAxisBInFP() { return Eigen::Vector3d(0.0, 0.0, -1.0); }
inline Eigen::Vector3d XAxisBInFP() { return YAxisBInFP().cross(ZAxisBInFP()); }

// Rotation taking B coordinates to FP coordinates.
inline Eigen::Matrix3d R_FP_B() {
  Eigen::Matrix3d R;
  R.col(0) = XAxisBInFP();
  R.col(1) = YAxisBInFP();
  R.col(2) = ZAxisBInFP();
  return R;
}
// Origin of B in FP, metres.
inline Eigen::Vector3d t_FP_B() { return Eigen::Vector3d(0.003, -0.034, -0.08); }

// Rotation taking C (x right, y down, z forward) to FP axes (x right, y up, z back).
inline Eigen::Matrix3d R_FP_C() { return Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal(); }

// Standard gravity in the world frame W (z up), m/s^2.
constexpr double kGravity = 9.80665;
inline Eigen::Vector3d GravityW() { return Eigen::Vector3d(0.0, 0.0, -kGravity); }

}  // namespace pt

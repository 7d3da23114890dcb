// Evaluation helper: score an estimated trajectory (camera.csv rows, read by
// core/camera_csv.h) against the truth after aligning the gauge.
//
// Alignment (frames matched by frame number), centroids a_bar, b_bar of the
// estimated / true camera positions a_i, b_i:
//   kYawTranslation (IMU-aided solves: gravity is observed, position and yaw
//     are the gauge): b ~= Rz(psi) a + t with
//       psi = atan2(N10 - N01, N00 + N11),  N = sum (b_i - b_bar)(a_i - a_bar)^T,
//     the maximiser of sum b_c . Rz a_c (Umeyama restricted to rotations about
//     z), t = b_bar - Rz a_bar. If the positions span less than
//     min_spread_m (a nodal pan), psi comes from the rotations instead:
//     N = sum R_true_i R_est_i^T (chordal mean of the yaw offsets).
//   kSimilarity (--no-imu): b ~= s R a + t, Umeyama 1991 (SVD of the
//     cross-covariance, reflection-corrected), s = trace(D S) / var(a).
// Errors: rotation error of frame i = angle of R_true_i^T (R_align R_est_i)
// (deg), position error |s R a_i + t - b_i| (m); RMSE over matched frames.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/camera_csv.h"

namespace pt {

// kRigidFromRotations: b ~= R a + t with R the chordal mean of R_true_i
// R_est_i^T (polar projection of N = sum R_true_i R_est_i^T), t from the
// centroids: removes a constant rotation error (including a gravity tilt),
// so its rotation RMSE measures the rotational shape of the trajectory.
enum class AlignMode { kYawTranslation, kSimilarity, kRigidFromRotations };

struct TrajectoryScore {
  int matched = 0;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // applied to the estimate
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  double yaw_deg = 0;  // kYawTranslation: psi
  double rotation_rmse_deg = 0;
  // Tilt: angle between the estimated and true world vertical seen in the
  // camera, R_est^T z vs R_true^T z (yaw-invariant; gravity direction error).
  double tilt_rmse_deg = 0;
  double position_rmse_m = 0;
  double position_max_m = 0;
  double path_length_m = 0;  // of the truth, over matched frames
  bool yaw_from_rotations = false;
};

// Throws std::invalid_argument if fewer than 2 frames match (3 for kSimilarity).
TrajectoryScore AlignAndScore(const std::vector<CameraRow>& estimate,
                              const std::vector<CameraRow>& truth, AlignMode mode,
                              double min_spread_m = 0.05);

}  // namespace pt

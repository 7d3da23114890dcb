// Gyro bias before the rotations are trusted (issue 13; docs/solver.md
// "Initialisation"). The idea of VINS-Mono's solveGyroscopeBias (Qin, Li,
// Shen, T-RO 2018, section V-B), written for our preintegration.
//
// Visual relative rotations. For a frame pair (a, b) the body-frame bearings
// d_a, d_b of their common tracks give R_ab = R_a^T R_b (body b -> body a):
//   - with parallax (median bearing angle left after the pair's Wahba
//     rotation above min_parallax): the epipolar relative pose (rotation and
//     the baseline direction; the translation flow is not absorbed into the
//     rotation), refined from the gyro's guess;
//   - without: the Wahba rotation (a pure rotation's bearings).
//   (VisualRelativeRotations, vi_init.cc: it needs the init's rays.)
//
// Bias from the windows. The gyro's rotation over the pair at bias b_g,
// linearised at the windows' b_lin (Forster eq. 44; windows k = a .. b-1
// composed):
//   dR_ab(b_g) ~= dR_ab Exp(J_ab (b_g - b_lin)),
//   dR_ab = prod_k dR_k,  J_ab = sum_k (prod_{m>k} dR_m)^T dR_dbg_k,
// and with the time offset td (both bounds shifted, right perturbation,
// dtheta_dtd composed the same way). The residual against the vision,
//   e_ab = Log(dR_ab^T R_ab) - J_ab db_g - Jt_ab td,
// is linear in x = [db_g; td]; x = argmin sum w_ab |e_ab|^2 + td^2 /
// sigma_td^2 (normal equations), w_ab = 1 / (sigma_vis_ab^2 + sigma_gyro^2
// dt_ab) (the pair's vision sigma and the gyro's angle random walk over the
// pair, rad^2). Two reweighting rounds drop pairs whose |e| exceeds 3.5
// robust sigmas (1.4826 MAD of the whitened norms). The caller re-preintegrates
// at b_lin + db_g and solves again (the Jacobians are first order).
//
// Static stretch (DetectStaticStretch): consecutive frames whose tracks do not
// move (median angle between the bearings of a track in consecutive frames
// below still_angle_rad) and whose gyro samples do not rotate the body
// (spread about their mean below gyro_still_std), at least min_seconds long:
// the mean gyro over it is the bias directly, the mean specific force points
// against gravity (body frame).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "imu/preintegration.h"

namespace pt {

// A visual relative rotation between frames a < b: R_ab = R_W_Ba^T R_W_Bb.
struct RelativeRotation {
  int a = 0, b = 0;
  Eigen::Matrix3d R_ab = Eigen::Matrix3d::Identity();
  double sigma_rad = 1e-3;  // 1-sigma per axis of the rotation's error (rad)
  bool epipolar = false;    // from the epipolar pose (else the Wahba rotation)
};

struct GyroBiasEstimate {
  bool ok = false;
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();  // rad/s (b_lin + db_g)
  double td_s = 0;                                // estimated jointly (s)
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();  // of b_g, (rad/s)^2, from the normal equations
  int pairs_used = 0, pairs_rejected = 0;
  double rms_rad = 0;  // RMS of |e_ab| over the used pairs after the fit
  std::string why;     // when !ok
};

struct GyroBiasOptions {
  double gyro_noise_density = 2e-4;  // rad/s/sqrt(Hz) (ImuNoiseParams)
  double td_prior_sigma_s = 0.02;    // 0: td not estimated
  int min_pairs = 10;
};

// Relative rotation of windows a .. b-1 composed (all valid, else false) and
// its Jacobians: dR_ab, J_ab = d/d b_g, Jt_ab = d/d td (right perturbation).
bool ComposeWindowRotations(const std::vector<PreintegratedImu>& pim,
                            const std::vector<bool>& valid, int a, int b, Eigen::Matrix3d* dR,
                            Eigen::Matrix3d* J_bg, Eigen::Vector3d* J_td, double* dt_s);

// The least squares above. pim / valid: frame-to-frame windows (window k =
// frames k -> k+1), all linearised at the same gyro bias b_lin.
GyroBiasEstimate EstimateGyroBias(const std::vector<PreintegratedImu>& pim,
                                  const std::vector<bool>& valid,
                                  const std::vector<RelativeRotation>& rel,
                                  const Eigen::Vector3d& b_lin, const GyroBiasOptions& options);

struct StaticStretch {
  bool found = false;
  int first = 0, last = 0;  // frames (inclusive)
  double seconds = 0;
  Eigen::Vector3d mean_gyro = Eigen::Vector3d::Zero();   // rad/s: the gyro bias
  Eigen::Vector3d mean_accel = Eigen::Vector3d::Zero();  // m/s^2: -R^T g + b_a
  double gyro_std = 0, accel_std = 0;                    // per-axis RMS spread about the mean
  int gyro_samples = 0;
};

struct StaticOptions {
  double min_seconds = 1.0;
  double still_angle_rad = 0;  // median bearing change per frame (caller: ~3 sigma / f)
  // Spread of the gyro about its mean (rad/s, per-axis RMS) still called
  // static: a vibrating platform at rest (rotors running) is static for the
  // mean; a slow pan with the image below still_angle_rad is not if it turns.
  double gyro_still_std = 0.1;
};

// frame_still[k]: the image did not move between frames k and k+1 (the
// caller's test on the tracks); t_ns[k]: frame times on the lens clock. The
// longest run of still frame intervals that is at least min_seconds long and
// whose gyro spread passes; found = false otherwise.
StaticStretch DetectStaticStretch(const std::vector<bool>& frame_still,
                                  const std::vector<int64_t>& t_ns,
                                  const std::vector<ImuSample>& gyro,
                                  const std::vector<ImuSample>& accel,
                                  const StaticOptions& options);

}  // namespace pt

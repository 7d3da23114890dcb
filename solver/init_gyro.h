// The gyro side of the IMU-aided initialisation (solver/vi_init.h, step 1):
// the rotation chain of the frame windows (ChainGyro), the windows whose gyro
// disagrees with the tracks (FlagGyroDisagreement), the gyro-bias candidates
// tried in turn (GyroBiasCandidates) and the plausibility of the alignment
// each gives (PlausibleAlignment).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "solver/frame_windows.h"
#include "solver/gyro_bias_init.h"
#include "solver/init_rays.h"
#include "solver/options.h"
#include "solver/shot_input.h"
#include "solver/vi_init.h"

namespace pt {

// Gyro chain at the windows' linearisation (vi_init.h, step 1).
struct GyroChain {
  std::vector<Eigen::Matrix3d> R;
  int windows = 0, uncovered = 0;
  Eigen::Vector3d sum_Rdv = Eigen::Vector3d::Zero();
  double sum_dt = 0;
};

// Uncovered windows (a gap in the stream, issue 15) are bridged by the
// visual relative rotation of the two frames when `bridge` has one (pairs
// (k, k + 1)), else by repeating the last covered step.
GyroChain ChainGyro(const FrameWindows& win, int nf,
                    const std::vector<RelativeRotation>* bridge = nullptr);

// The chain's counts and sums (windows, uncovered, sum R_k dv_k, sum dt: stage
// B's first gravity) over the covered windows of `win` with given rotations R
// (ChainGyro's own, or the vision-only structure's: vi_init.cc
// VisionStructureStart).
GyroChain ChainWithRotations(const FrameWindows& win, std::vector<Eigen::Matrix3d> R);

// The frame windows preintegrated at time offset td_s and one constant gyro
// bias b_g (accelerometer bias zero): a gyro-bias candidate's windows.
FrameWindows WindowsAtGyroBias(const SolverInput& input, const ImuNoiseParams& noise, double td_s,
                               const Eigen::Vector3d& b_g);

// Windows whose gyro step disagrees with the visual relative rotation of
// the pair (k, k + 1) far beyond the other pairs (issue 13: a glitch on the
// gyro samples; a bump the samples alias): e_k = |log(R_vis^T dR_k)|, flagged
// when e_k > kGyroDisagreeFactor x median(e) and e_k > kGyroDisagreeFloorRad.
// A flagged window is made not covered (valid false) for the init: the chain
// bridges it with the visual rotation (ChainGyro) and the alignment leaves it
// out. The factor is wide on purpose: the Wahba rotation of a pair absorbs
// the translation flow (~1 deg a frame on the EuRoC flight), and replacing a
// good gyro step by it costs more than it gains; a glitch of 2 rad/s over 20
// ms (2.45 deg) against the handheld's median of 0.11 deg stands far out.
constexpr double kGyroDisagreeFactor = 10.0;
// The floor: what the init's vision stage tolerates in a gyro step. At 0.2
// deg the real handheld take (5x noise, wandering biases) put 9 consecutive
// windows after a whip over both bounds (0.23-0.31 deg, 10-13x its median of
// 0.023 deg), none a glitch; bridging them by the visual rotation cost the
// final solve 2x in position. The glitch of the test is 2.45 deg (23x a
// median of 0.106 deg in a 6.8 deg whip step).
constexpr double kGyroDisagreeFloorRad = 1.0 * M_PI / 180.0;
std::vector<int> FlagGyroDisagreement(const std::vector<RelativeRotation>& rel, FrameWindows* win,
                                      std::vector<std::string>* details = nullptr);

struct GyroCandidate {
  std::string source;
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero();
  // The time offset the windows are preintegrated at: the vision candidate
  // carries the td estimated with its bias (a 2.8 ms offset turns a 2 rad/s
  // whip's rotation by 0.3 deg, ~10 px at f = 2000 px, if left at 0).
  double td_s = 0;
};

// The gyro-bias candidates (gyro_bias_init.h), in the order they are tried:
// 1. "vision": the least squares on the visual relative rotations of
//    the frame pairs (k, k + s), s = 1, 2, 4, 8, linearised at the static estimate (or zero),
//    re-preintegrated at the result and solved again (twice); kept if it
//    solved with at least min_pairs pairs and its 1-sigma (largest axis) is
//    below 0.01 rad/s.
// 2. "static": the mean gyro over the longest static stretch (image still:
//    median bearing change per frame below 3 sigma / f; gyro spread about its
//    mean below 0.1 rad/s; at least 1 s).
// 3. "zero": the former init.
std::vector<GyroCandidate> GyroBiasCandidates(const SolverInput& input, const SolveOptions& options,
                                              const Rays& rays, const FrameWindows& win0,
                                              const GyroChain& chain0, InitReport* report,
                                              std::vector<RelativeRotation>* rel_out);

// The robust ray sigma (px) of an attempt's kept stage: C's, or A's where C
// was rejected (RayRobustSigmaPx).
inline double KeptRaySigmaPx(const InitReport& rep) {
  return rep.joint_rejected || rep.joint_sigma_px <= 0 ? rep.vision_sigma_px : rep.joint_sigma_px;
}

// Plausibility of an inertial alignment (vi_init.h): the unconstrained
// linear |g| within 1 m/s^2 of 9.80665, |b_a| <= 0.5 m/s^2 (beyond a MEMS
// accelerometer's turn-on range), the robust ray sigma of the kept stage
// (C, or A where C was rejected; RayRobustSigmaPx) within 4 track-noise
// sigmas. score: the sum of the
// three ratios to their bounds (the least implausible when none passes).
bool PlausibleAlignment(const InitReport& rep, const Eigen::Vector3d& ba, double sigma,
                        std::string* why, double* score);

}  // namespace pt

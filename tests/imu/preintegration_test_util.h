// Test helpers for the preintegration tests: a smooth analytic trajectory with
// closed-form derivatives, its ideal IMU readings, and jittered sample clocks.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "core/frames.h"
#include "imu/imu_types.h"
#include "imu/preintegration.h"

namespace pt::test {

// Sum of sinusoids x(t) = sum_k A_k sin(w_k t + c_k) with exact derivatives.
struct Sines {
  struct Term {
    double A, w, c;
  };
  std::vector<Term> terms;
  double x(double t) const {
    double s = 0;
    for (const auto& k : terms) s += k.A * std::sin(k.w * t + k.c);
    return s;
  }
  double d1(double t) const {
    double s = 0;
    for (const auto& k : terms) s += k.A * k.w * std::cos(k.w * t + k.c);
    return s;
  }
  double d2(double t) const {
    double s = 0;
    for (const auto& k : terms) s -= k.A * k.w * k.w * std::sin(k.w * t + k.c);
    return s;
  }
};

// p_W(t) sinusoidal; R_W_B(t) = Rz(yaw) Ry(pitch) Rx(roll), sinusoidal angles.
// Ideal IMU: gyro = omega_B = Rx^T Ry^T (0,0,yaw') + Rx^T (0,pitch',0) + (roll',0,0),
// accel = R_W_B^T (a_W - g_W), g_W = GravityW().
struct AnalyticTrajectory {
  Sines px{{{2.0, 0.9, 0.0}, {0.5, 2.3, 0.4}}};
  Sines py{{{1.5, 0.7, 1.5707963267948966}, {-0.3, 3.1, 0.0}}};
  Sines pz{{{0.4, 1.7, 1.0}}};
  Sines yaw{{{0.8, 0.6, 0.0}, {0.3, 2.9, 0.2}}};
  Sines pitch{{{0.4, 1.1, 0.3}}};
  Sines roll{{{0.5, 1.9, 0.7}, {0.2, 4.3, 0.0}}};

  Eigen::Vector3d p(double t) const { return {px.x(t), py.x(t), pz.x(t)}; }
  Eigen::Vector3d v(double t) const { return {px.d1(t), py.d1(t), pz.d1(t)}; }
  Eigen::Vector3d a(double t) const { return {px.d2(t), py.d2(t), pz.d2(t)}; }
  Eigen::Matrix3d R(double t) const {
    return (Eigen::AngleAxisd(yaw.x(t), Eigen::Vector3d::UnitZ()) *
            Eigen::AngleAxisd(pitch.x(t), Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(roll.x(t), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  Eigen::Vector3d omega_B(double t) const {
    const Eigen::Matrix3d Rx =
        Eigen::AngleAxisd(roll.x(t), Eigen::Vector3d::UnitX()).toRotationMatrix();
    const Eigen::Matrix3d Ry =
        Eigen::AngleAxisd(pitch.x(t), Eigen::Vector3d::UnitY()).toRotationMatrix();
    return Rx.transpose() * Ry.transpose() * Eigen::Vector3d(0, 0, yaw.d1(t)) +
           Rx.transpose() * Eigen::Vector3d(0, pitch.d1(t), 0) + Eigen::Vector3d(roll.d1(t), 0, 0);
  }
  Eigen::Vector3d accel_B(double t) const { return R(t).transpose() * (a(t) - GravityW()); }

  // True increments between t0 and t1 (s), pupiltrack gravity.
  void TrueDelta(double t0, double t1, Eigen::Matrix3d* dR, Eigen::Vector3d* dv,
                 Eigen::Vector3d* dp) const {
    const double T = t1 - t0;
    const Eigen::Matrix3d R0 = R(t0);
    const Eigen::Vector3d g = GravityW();
    *dR = R0.transpose() * R(t1);
    *dv = R0.transpose() * (v(t1) - v(t0) - g * T);
    *dp = R0.transpose() * (p(t1) - p(t0) - v(t0) * T - 0.5 * g * T * T);
  }
};

// Sample times on a clock of nominal rate hz whose rate varies by
// rate_var (fraction) sinusoidally at rate_freq Hz, plus uniform jitter of
// +-jitter_frac of a period; from t_start to t_end (s), in ns.
inline std::vector<int64_t> MakeClock(double t_start, double t_end, double hz, double rate_var,
                                      double rate_freq, double phase, double jitter_frac,
                                      uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<int64_t> out;
  double t = t_start;
  const double h = 1.0 / hz;
  while (t < t_end) {
    const double tj = t + jitter_frac * h * u(rng);
    out.push_back(static_cast<int64_t>(std::llround(tj * 1e9)));
    t += h / (1.0 + rate_var * std::sin(2.0 * M_PI * rate_freq * t + phase));
  }
  return out;
}

inline std::vector<ImuSample> SampleGyro(const AnalyticTrajectory& traj,
                                         const std::vector<int64_t>& times,
                                         const Eigen::Vector3d& bias = Eigen::Vector3d::Zero()) {
  std::vector<ImuSample> s(times.size());
  for (size_t n = 0; n < times.size(); ++n) {
    s[n].t_ns = times[n];
    s[n].value = traj.omega_B(NsToSeconds(times[n])) + bias;
  }
  return s;
}

inline std::vector<ImuSample> SampleAccel(const AnalyticTrajectory& traj,
                                          const std::vector<int64_t>& times,
                                          const Eigen::Vector3d& bias = Eigen::Vector3d::Zero()) {
  std::vector<ImuSample> s(times.size());
  for (size_t n = 0; n < times.size(); ++n) {
    s[n].t_ns = times[n];
    s[n].value = traj.accel_B(NsToSeconds(times[n])) + bias;
  }
  return s;
}

// Two independent ~238 Hz clocks (rates differing and varying by a few %)
// over [t_start, t_end] s, scaled by rate_factor (for convergence studies).
struct TwoClockStreams {
  std::vector<ImuSample> accel, gyro;
};
inline TwoClockStreams MakeTwoClockStreams(const AnalyticTrajectory& traj, double t_start,
                                           double t_end, double rate_factor = 1.0,
                                           const ImuBias& bias = ImuBias()) {
  TwoClockStreams s;
  s.accel = SampleAccel(
      traj, MakeClock(t_start, t_end, 238.0 * rate_factor, 0.03, 0.7, 0.3, 0.02, 11), bias.accel);
  s.gyro = SampleGyro(
      traj, MakeClock(t_start + 0.0013, t_end, 236.1 * rate_factor, 0.025, 0.45, 2.0, 0.02, 12),
      bias.gyro);
  return s;
}

// Rotation angle between two rotation matrices, rad.
inline double RotationError(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

}  // namespace pt::test

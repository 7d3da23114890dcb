// Body trajectories with exact derivatives, for the synthetic-shot generator.
//
// A trajectory gives, at any time t (seconds on the lens clock, zero at the
// first Kdi poll), the pose of the body (IMU) frame B in the world W (z up)
// and its exact time derivatives:
//   R_W_B(t), p_W_B(t)           pose (p_W = R_W_B p_B + p_W_B), m
//   v_W = dp/dt, a_W = d2p/dt2   m/s, m/s^2, in W
//   omega_B: dR/dt = R hat(omega_B)   body angular rate, rad/s, in B
//   alpha_B = d omega_B / dt          body angular acceleration, rad/s^2
// The ideal IMU follows from these (IdealImu): gyro = omega_B, accelerometer
// = specific force f_B = R_W_B^T (a_W - g), g = (0, 0, -9.80665) m/s^2.
//
// ParametricTrajectory builds R_W_B from a chain of rotations about fixed
// BODY axes, R_W_B(t) = R_W_B0 Exp(u_1 th_1(t)) ... Exp(u_n th_n(t)), and the
// position from three scalar profiles; every scalar profile is a sum of
// analytic terms (constant, minimum-jerk steps, sinusoids), so all
// derivatives are exact. For that chain (A_i = Exp(u_i th_i), Q_i = A_{i+1}
// ... A_n, Q_n = I):
//   omega_B = sum_i Q_i^T u_i th_i'
//   alpha_B = sum_i Q_i^T u_i th_i'' - w_i x (Q_i^T u_i th_i'),
//   w_i = sum_{j>i} Q_j^T u_j th_j'   (the body rate of Q_i),
// from (Q^T)' = -hat(w) Q^T for Q' = Q hat(w).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <memory>
#include <vector>

#include "core/frames.h"
#include "lie/se3.h"
#include "lie/so3.h"

namespace pt::synth {

// A scalar and its first two time derivatives.
struct ScalarJet {
  double v = 0, d1 = 0, d2 = 0;
};

// Minimum-jerk (quintic) step from 0 to 1 over tau in [0, 1]:
//   s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5, s' = 30 tau^2 (1 - tau)^2,
//   s'' = 60 tau (1 - tau) (1 - 2 tau)   (derivatives with respect to tau).
// Rate and acceleration are zero at both ends, so a chain of steps and rests
// has a continuous angular rate and angular acceleration. Clamped outside
// [0, 1] (s = 0 before, 1 after, derivatives 0). Returns {s, s', s''}.
template <class T>
std::array<T, 3> MinimumJerkStep(const T& tau) {
  if (!(tau > T(0))) return {T(0), T(0), T(0)};
  if (!(tau < T(1))) return {T(1), T(0), T(0)};
  const T t2 = tau * tau, t3 = t2 * tau;
  const T om = T(1) - tau;
  return {t3 * (T(10) - T(15) * tau + T(6) * t2), T(30) * t2 * om * om,
          T(60) * tau * om * (T(1) - T(2) * tau)};
}

// A scalar function of time: a constant plus a ramp plus minimum-jerk steps
// plus sinusoids, each with exact derivatives.
class ScalarProfile {
 public:
  ScalarProfile() = default;
  explicit ScalarProfile(double constant) : constant_(constant) {}

  ScalarProfile& AddConstant(double c);
  // 0 before t0, `amplitude` after t1 (t1 > t0), minimum-jerk in between.
  ScalarProfile& AddStep(double t0, double t1, double amplitude);
  // amplitude * sin(2 pi freq_hz t + phase_rad).
  ScalarProfile& AddSinusoid(double amplitude, double freq_hz, double phase_rad);
  // rate * t (a constant rate, e.g. the angle of a circular arc).
  ScalarProfile& AddRamp(double rate);
  // amplitude * sin(angle(t) + phase_rad), angle another profile (e.g. a
  // point on a circle whose angle starts and stops with minimum-jerk steps):
  //   d/dt   = amplitude cos(a) a'
  //   d2/dt2 = amplitude (cos(a) a'' - sin(a) a'^2),  a = angle(t) + phase.
  ScalarProfile& AddSinOf(double amplitude, const ScalarProfile& angle, double phase_rad);

  ScalarJet Eval(double t) const;

 private:
  struct Step {
    double t0, t1, amplitude;
  };
  struct Sinusoid {
    double amplitude, freq_hz, phase_rad;
  };
  struct SinOf {
    double amplitude, phase_rad;
    std::shared_ptr<const ScalarProfile> angle;
  };
  double constant_ = 0, rate_ = 0;
  std::vector<Step> steps_;
  std::vector<Sinusoid> sinusoids_;
  std::vector<SinOf> sin_ofs_;
};

struct BodyState {
  double t = 0;                                       // s
  SO3d R_W_B;                                         // orientation
  Eigen::Vector3d p_W_B = Eigen::Vector3d::Zero();    // m
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();      // m/s
  Eigen::Vector3d a_W = Eigen::Vector3d::Zero();      // m/s^2
  Eigen::Vector3d omega_B = Eigen::Vector3d::Zero();  // rad/s
  Eigen::Vector3d alpha_B = Eigen::Vector3d::Zero();  // rad/s^2

  SE3d T_W_B() const { return SE3d(R_W_B, p_W_B); }
};

// The abstract trajectory: scenarios implement At().
class BodyTrajectory {
 public:
  virtual ~BodyTrajectory() = default;
  virtual BodyState At(double t) const = 0;
};

// One link of the orientation chain: a rotation of angle(t) rad about a fixed
// unit axis expressed in the body frame B (the lens's own axis).
struct AxisRotation {
  Eigen::Vector3d axis_B = Eigen::Vector3d::UnitZ();
  ScalarProfile angle;
};

class ParametricTrajectory : public BodyTrajectory {
 public:
  // Axes are normalised; a zero axis is a broken precondition (throws).
  ParametricTrajectory(const SO3d& R_W_B0, std::vector<AxisRotation> chain,
                       std::array<ScalarProfile, 3> p_W_B);
  BodyState At(double t) const override;

  // Makes the position profiles describe a body-fixed point q_B (the pivot,
  // e.g. the entrance pupil for a nodal pan) instead of the B origin:
  //   p_W_B = c_W - R q_B,  v_W = c_W' - R (omega x q_B),
  //   a_W = c_W'' - R (alpha x q_B + omega x (omega x q_B)).
  // Default q_B = 0 (the profiles are the B origin).
  ParametricTrajectory& SetPivot(const Eigen::Vector3d& q_B) {
    pivot_B_ = q_B;
    return *this;
  }

 private:
  SO3d R_W_B0_;
  std::vector<AxisRotation> chain_;
  std::array<ScalarProfile, 3> p_W_B_;
  Eigen::Vector3d pivot_B_ = Eigen::Vector3d::Zero();
};

// ---------------------------------------------------------------------------
// Real-take additions to a trajectory (issue 13), off unless asked for
// (pupiltrack synth --rest, --bump, --track-vibration).

// Integral of the minimum-jerk step from 0 to u:
//   I(u) = int_0^u (10 x^3 - 15 x^4 + 6 x^5) dx = 2.5 u^4 - 3 u^5 + u^6,
// I(1) = 1/2; clamped (0 before 0, I(1) + (u - 1) after 1 is NOT applied:
// callers use u in [0, 1]).
template <class T>
T MinimumJerkStepIntegral(const T& u) {
  const T u2 = u * u, u4 = u2 * u2;
  return u4 * (T(2.5) - T(3) * u + u2);
}

// Rests before and after a motion (a take: the camera still before
// "action" and after "cut"). The motion's own time s runs at rate s'(t):
//   t in [0, R]:              s = 0 (at rest in the motion's first pose)
//   t in [R, R + D], u = (t - R) / D:          s = D I(u), s' = m(u)
//   t in [R + D, R + T]:      s = D / 2 + (t - R - D), s' = 1
//   t in [R + T, R + T + D], u = (t - R - T) / D:  s = T - D / 2 + D (u - I(u)), s' = 1 - m(u)
//   t >= R + T + D:           s = T (at rest in the motion's last pose)
// with m the minimum-jerk step (MinimumJerkStep) and I its integral, so the
// motion starts and stops with continuous velocity and acceleration; the
// motion time T is kept whole (the ramps gain D / 2 each); total duration
// T + D + 2 R. Exact derivatives by the chain rule:
//   p = p0(s), v = v0(s) s', a = a0(s) s'^2 + v0(s) s'',
//   R = R0(s), omega = omega0(s) s', alpha = alpha0(s) s'^2 + omega0(s) s''.
class RestWarpTrajectory : public BodyTrajectory {
 public:
  // motion_s >= ramp_s > 0, rest_s >= 0 (throws std::invalid_argument).
  RestWarpTrajectory(std::shared_ptr<const BodyTrajectory> motion, double motion_s, double rest_s,
                     double ramp_s);
  BodyState At(double t) const override;
  // s(t) and its first three derivatives (the third: +-m''(u) / D^2 in the
  // ramps, 0 elsewhere).
  std::array<double, 4> MotionTime(double t) const;
  double total_s() const { return motion_s_ + ramp_s_ + 2 * rest_s_; }

 private:
  std::shared_ptr<const BodyTrajectory> motion_;
  double motion_s_, rest_s_, ramp_s_;
};

// A perturbation of a trajectory by a small body-fixed rotation and a world
// translation, both scalar profiles of time beta(t), gamma(t) (with exact
// derivatives, ScalarJet):
//   R = R_0 Exp(u_B beta),  p = p_0 + d_W gamma,
//   omega = E^T omega_0 + u beta',  E = Exp(u beta),
//   alpha = E^T alpha_0 - (u beta') x (E^T omega_0) + u beta'',
//   v = v_0 + d_W gamma',  a = a_0 + d_W gamma''
// (from R^T R' = E^T hat(omega_0) E + E^T E' = hat(E^T omega_0 + u beta')).
// Several perturbations: one wrapper each.
class PerturbedTrajectory : public BodyTrajectory {
 public:
  using Profile = std::function<ScalarJet(double)>;
  PerturbedTrajectory(std::shared_ptr<const BodyTrajectory> base, const Eigen::Vector3d& axis_B,
                      Profile beta_rad, const Eigen::Vector3d& dir_W, Profile gamma_m);
  BodyState At(double t) const override;

 private:
  std::shared_ptr<const BodyTrajectory> base_;
  Eigen::Vector3d axis_B_, dir_W_;
  Profile beta_, gamma_;
};

// A bump (a knock on the rig): a Gaussian-windowed sinusoid
//   b(t) = A exp(-((t - t0) / w)^2) sin(2 pi f (t - t0)),
// smooth everywhere (no step in any derivative), negligible beyond 3 w.
ScalarJet GaussianBurst(double t, double amplitude, double t0, double width_s, double freq_hz);

// Specific force in B (seed section 2.1: what the accelerometer measures,
// acceleration minus gravity): f_B = R_W_B^T (a_W - g), m/s^2, with
// g = (0, 0, -9.80665) m/s^2 in W (z up). At rest f_B is +9.81 m/s^2 along
// the B-frame up vector.
template <class T>
Eigen::Matrix<T, 3, 1> SpecificForceB(const Eigen::Matrix<T, 3, 3>& R_W_B,
                                      const Eigen::Matrix<T, 3, 1>& a_W) {
  const Eigen::Matrix<T, 3, 1> g_W(T(0), T(0), T(-kGravity));  // core/frames.h
  return R_W_B.transpose() * (a_W - g_W);
}

// The noise-free IMU at a body state: accel = SpecificForceB, gyro = omega_B
// rad/s.
struct IdealImu {
  Eigen::Vector3d accel, gyro;
};
IdealImu IdealImuAt(const BodyState& s);

}  // namespace pt::synth

#include "datasets_synth/trajectory.h"

#include <cmath>
#include <stdexcept>

namespace pt::synth {

ScalarProfile& ScalarProfile::AddConstant(double c) {
  constant_ += c;
  return *this;
}

ScalarProfile& ScalarProfile::AddStep(double t0, double t1, double amplitude) {
  if (!(t1 > t0)) throw std::invalid_argument("ScalarProfile::AddStep: t1 must be > t0");
  steps_.push_back({t0, t1, amplitude});
  return *this;
}

ScalarProfile& ScalarProfile::AddSinusoid(double amplitude, double freq_hz, double phase_rad) {
  sinusoids_.push_back({amplitude, freq_hz, phase_rad});
  return *this;
}

ScalarProfile& ScalarProfile::AddRamp(double rate) {
  rate_ += rate;
  return *this;
}

ScalarProfile& ScalarProfile::AddSinOf(double amplitude, const ScalarProfile& angle,
                                       double phase_rad) {
  sin_ofs_.push_back({amplitude, phase_rad, std::make_shared<const ScalarProfile>(angle)});
  return *this;
}

ScalarJet ScalarProfile::Eval(double t) const {
  ScalarJet j;
  j.v = constant_ + rate_ * t;
  j.d1 = rate_;
  for (const Step& s : steps_) {
    const double T = s.t1 - s.t0;
    const std::array<double, 3> m = MinimumJerkStep((t - s.t0) / T);
    j.v += s.amplitude * m[0];
    j.d1 += s.amplitude * m[1] / T;
    j.d2 += s.amplitude * m[2] / (T * T);
  }
  for (const Sinusoid& s : sinusoids_) {
    const double w = 2.0 * M_PI * s.freq_hz;
    const double ph = w * t + s.phase_rad;
    j.v += s.amplitude * std::sin(ph);
    j.d1 += s.amplitude * w * std::cos(ph);
    j.d2 -= s.amplitude * w * w * std::sin(ph);
  }
  for (const SinOf& s : sin_ofs_) {
    const ScalarJet a = s.angle->Eval(t);
    const double c = std::cos(a.v + s.phase_rad), sn = std::sin(a.v + s.phase_rad);
    j.v += s.amplitude * sn;
    j.d1 += s.amplitude * c * a.d1;
    j.d2 += s.amplitude * (c * a.d2 - sn * a.d1 * a.d1);
  }
  return j;
}

ParametricTrajectory::ParametricTrajectory(const SO3d& R_W_B0, std::vector<AxisRotation> chain,
                                           std::array<ScalarProfile, 3> p_W_B)
    : R_W_B0_(R_W_B0), chain_(std::move(chain)), p_W_B_(std::move(p_W_B)) {
  for (AxisRotation& link : chain_) {
    const double n = link.axis_B.norm();
    if (!(n > 0) || !std::isfinite(n)) {
      throw std::invalid_argument("ParametricTrajectory: rotation axis is zero or not finite");
    }
    link.axis_B /= n;
  }
}

BodyState ParametricTrajectory::At(double t) const {
  BodyState s;
  s.t = t;
  for (int k = 0; k < 3; ++k) {
    const ScalarJet j = p_W_B_[k].Eval(t);
    s.p_W_B[k] = j.v;
    s.v_W[k] = j.d1;
    s.a_W[k] = j.d2;
  }
  // Walk the chain from its last link: Q = A_{i+1} ... A_n, w = body rate of Q.
  Eigen::Matrix3d Q = Eigen::Matrix3d::Identity();
  SO3d Q_rot;
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();
  for (int i = int(chain_.size()) - 1; i >= 0; --i) {
    const AxisRotation& link = chain_[size_t(i)];
    const ScalarJet th = link.angle.Eval(t);
    const Eigen::Vector3d u = Q.transpose() * link.axis_B;  // Q_i^T u_i
    const Eigen::Vector3d rate = u * th.d1;
    alpha += u * th.d2 - w.cross(rate);
    w += rate;
    Q_rot = SO3d::exp(link.axis_B * th.v) * Q_rot;
    Q = Q_rot.matrix();
  }
  s.R_W_B = R_W_B0_ * Q_rot;
  s.omega_B = w;
  s.alpha_B = alpha;
  if (!pivot_B_.isZero(0.0)) {
    const Eigen::Vector3d& q = pivot_B_;
    const Eigen::Vector3d wq = w.cross(q);
    s.p_W_B -= s.R_W_B * q;
    s.v_W -= s.R_W_B * wq;
    s.a_W -= s.R_W_B * (alpha.cross(q) + w.cross(wq));
  }
  return s;
}

RestWarpTrajectory::RestWarpTrajectory(std::shared_ptr<const BodyTrajectory> motion,
                                       double motion_s, double rest_s, double ramp_s)
    : motion_(std::move(motion)), motion_s_(motion_s), rest_s_(rest_s), ramp_s_(ramp_s) {
  if (!motion_ || !(ramp_s > 0) || !(motion_s >= ramp_s) || !(rest_s >= 0) ||
      !std::isfinite(motion_s + rest_s + ramp_s)) {
    throw std::invalid_argument("RestWarpTrajectory: need motion_s >= ramp_s > 0, rest_s >= 0");
  }
}

std::array<double, 4> RestWarpTrajectory::MotionTime(double t) const {
  const double R = rest_s_, D = ramp_s_, T = motion_s_;
  if (t <= R) return {0.0, 0.0, 0.0, 0.0};
  if (t < R + D) {
    const double u = (t - R) / D;
    const std::array<double, 3> m = MinimumJerkStep(u);
    return {D * MinimumJerkStepIntegral(u), m[0], m[1] / D, m[2] / (D * D)};
  }
  if (t <= R + T) return {D / 2 + (t - R - D), 1.0, 0.0, 0.0};
  if (t < R + T + D) {
    const double u = (t - R - T) / D;
    const std::array<double, 3> m = MinimumJerkStep(u);
    return {T - D / 2 + D * (u - MinimumJerkStepIntegral(u)), 1.0 - m[0], -m[1] / D,
            -m[2] / (D * D)};
  }
  return {T, 0.0, 0.0, 0.0};
}

BodyState RestWarpTrajectory::At(double t) const {
  const std::array<double, 4> s = MotionTime(t);
  BodyState b = motion_->At(s[0]);
  const double r = s[1], rd = s[2];
  b.t = t;
  b.a_W = b.a_W * (r * r) + b.v_W * rd;
  b.v_W *= r;
  b.alpha_B = b.alpha_B * (r * r) + b.omega_B * rd;
  b.omega_B *= r;
  return b;
}

PerturbedTrajectory::PerturbedTrajectory(std::shared_ptr<const BodyTrajectory> base,
                                         const Eigen::Vector3d& axis_B, Profile beta_rad,
                                         const Eigen::Vector3d& dir_W, Profile gamma_m)
    : base_(std::move(base)),
      axis_B_(axis_B.normalized()),
      dir_W_(dir_W.normalized()),
      beta_(std::move(beta_rad)),
      gamma_(std::move(gamma_m)) {
  if (!base_ || !beta_ || !gamma_ || !(axis_B.norm() > 0) || !(dir_W.norm() > 0)) {
    throw std::invalid_argument("PerturbedTrajectory: need a base, profiles and non-zero axes");
  }
}

BodyState PerturbedTrajectory::At(double t) const {
  BodyState b = base_->At(t);
  const ScalarJet be = beta_(t), ga = gamma_(t);
  const SO3d E = SO3d::exp(axis_B_ * be.v);
  const Eigen::Matrix3d Et = E.matrix().transpose();
  const Eigen::Vector3d w0 = Et * b.omega_B, ub = axis_B_ * be.d1;
  b.alpha_B = Et * b.alpha_B - ub.cross(w0) + axis_B_ * be.d2;
  b.omega_B = w0 + ub;
  b.R_W_B = b.R_W_B * E;
  b.p_W_B += dir_W_ * ga.v;
  b.v_W += dir_W_ * ga.d1;
  b.a_W += dir_W_ * ga.d2;
  return b;
}

ScalarJet GaussianBurst(double t, double A, double t0, double w, double f) {
  // g = exp(-x^2), x = (t - t0) / w: g' = -2 x g / w, g'' = (4 x^2 - 2) g / w^2;
  // s = sin(W (t - t0)), W = 2 pi f: s' = W cos, s'' = -W^2 s.
  const double x = (t - t0) / w, g = std::exp(-x * x);
  const double g1 = -2 * x * g / w, g2 = (4 * x * x - 2) * g / (w * w);
  const double W = 2 * M_PI * f, sn = std::sin(W * (t - t0)), cs = std::cos(W * (t - t0));
  ScalarJet j;
  j.v = A * g * sn;
  j.d1 = A * (g1 * sn + g * W * cs);
  j.d2 = A * (g2 * sn + 2 * g1 * W * cs - g * W * W * sn);
  return j;
}

IdealImu IdealImuAt(const BodyState& s) {
  IdealImu m;
  m.gyro = s.omega_B;
  m.accel = SpecificForceB<double>(s.R_W_B.matrix(), s.a_W);
  return m;
}

}  // namespace pt::synth

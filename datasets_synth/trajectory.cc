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

IdealImu IdealImuAt(const BodyState& s) {
  IdealImu m;
  m.gyro = s.omega_B;
  m.accel = SpecificForceB<double>(s.R_W_B.matrix(), s.a_W);
  return m;
}

}  // namespace pt::synth

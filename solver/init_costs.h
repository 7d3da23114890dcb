// The cost functions of the initialisation's stages (solver/vi_init.h,
// stages A-C): the angular ray residual against a point in inverse depth
// along its track's first ray, the weak depth prior, the inertial velocity /
// position rows of a window with the rotations fixed, the stage-B scale tie
// and scale prior, |g|, and a zero-mean vector prior.
#pragma once

#include <Eigen/Core>
#include <stdexcept>

#include "ceres/ceres.h"
#include "core/frames.h"
#include "imu/preintegration.h"
#include "imu/preintegration_factor.h"
#include "lie/so3.h"
#include "solver/residuals.h"

namespace pt {

// Angular ray residual of the init (3 values, rank 2; vi_init.h). A point in
// inverse depth rho (1/m) along the first ray of its track (frame f):
//   P = o_f + d_f / rho,  (P - o_k) rho = d_f + rho (o_f - o_k) = m,
//   r = weight * d_k x (m / |m|),
// d = R d_B, o = p + R o_B (world-from-body rotation R and position p of the
// frame, body-frame ray d_B, o_B). |r| / weight is the sine of the angle
// between the observed ray and the direction to the point (rad); with weight
// = f_px / sigma_px it is in track-noise sigmas. Scale-invariant, finite at
// rho = 0 (a point at infinity: pure rotation), and a point cannot collapse
// onto the cameras. Returns false when m vanishes.
template <typename T>
bool RayAngleResidual(const Eigen::Matrix<T, 3, 3>& R_f, const Eigen::Matrix<T, 3, 3>& R_k,
                      const Eigen::Vector3d& d_Bf, const Eigen::Vector3d& o_Bf,
                      const Eigen::Vector3d& d_Bk, const Eigen::Vector3d& o_Bk, const T& rho,
                      const T* p_f, const T* p_k, double weight, T* r) {
  using V = Eigen::Matrix<T, 3, 1>;
  const V d_f = R_f * d_Bf.cast<T>();
  const V d_k = R_k * d_Bk.cast<T>();
  const V b = V(p_f[0] - p_k[0], p_f[1] - p_k[1], p_f[2] - p_k[2]) + R_f * o_Bf.cast<T>() -
              R_k * o_Bk.cast<T>();
  const V m = d_f + rho * b;
  const T n = m.norm();
  if (!(n > T(1e-12))) return false;
  const V c = d_k.cross(m) / n;
  for (int i = 0; i < 3; ++i) r[i] = T(weight) * c[i];
  return true;
}

struct RayGeometry {
  Eigen::Vector3d d_Bf, o_Bf, d_Bk, o_Bk;
  double weight = 1;
};

// Rotations fixed (stage A IMU-aided, stage C). Blocks: rho (1), p_f (3), p_k (3).
struct InitRayCost {
  RayGeometry g;
  Eigen::Matrix3d R_f, R_k;
  template <typename T>
  bool operator()(const T* rho, const T* p_f, const T* p_k, T* r) const {
    return RayAngleResidual<T>(R_f.cast<T>(), R_k.cast<T>(), g.d_Bf, g.o_Bf, g.d_Bk, g.o_Bk, rho[0],
                               p_f, p_k, g.weight, r);
  }
};

// The ray residual's linearisation shared by the analytic costs below, at
// rotations R_f, R_k (d = R d_B, b = p_f - p_k + R_f o_Bf - R_k o_Bk,
// m = d_f + rho b, u = m / |m|): A = dr/dm = weight [d_k]_x (I - u u^T) / |m|,
// and the rows of rho and the positions into J[0..2] where asked,
//   dr/drho = A b,   dr/dp_f = rho A,   dr/dp_k = -rho A.
struct RayLinearisation {
  Eigen::Matrix3d A;
  Eigen::Vector3d u;
};
inline RayLinearisation RayDepthPositionJacobians(const Eigen::Matrix3d& R_f,
                                                  const Eigen::Matrix3d& R_k, const RayGeometry& g,
                                                  double rho, const double* p_f, const double* p_k,
                                                  double** J) {
  const Eigen::Vector3d d_f = R_f * g.d_Bf, d_k = R_k * g.d_Bk;
  const Eigen::Vector3d b = Eigen::Map<const Eigen::Vector3d>(p_f) -
                            Eigen::Map<const Eigen::Vector3d>(p_k) + R_f * g.o_Bf - R_k * g.o_Bk;
  const Eigen::Vector3d m = d_f + rho * b;
  const double n = m.norm();
  RayLinearisation l;
  l.u = m / n;
  l.A = (g.weight / n) * SO3d::hat(d_k) * (Eigen::Matrix3d::Identity() - l.u * l.u.transpose());
  using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
  if (J[0]) {
    Eigen::Map<Eigen::Vector3d> J_rho(J[0]);
    J_rho = l.A * b;
  }
  if (J[1]) {
    Eigen::Map<RowMat3> J_pf(J[1]);
    J_pf = rho * l.A;
  }
  if (J[2]) {
    Eigen::Map<RowMat3> J_pk(J[2]);
    J_pk = -rho * l.A;
  }
  return l;
}

// InitRayCost with its Jacobian by hand (speed, issue 17: the autodiff
// version was a quarter of the init's time on a focus pull). The residual is
// RayAngleResidual<double>, the same function autodiff differentiates; with
// the rotations fixed, m = d_f + rho b, b = p_f - p_k + R_f o_Bf - R_k o_Bk,
// u = m / |m|:
//   dr/dm    = weight [d_k]_x (I - u u^T) / |m|   (=: A),
//   dr/drho  = A b,   dr/dp_f = rho A,   dr/dp_k = -rho A.
// Tested against AutoDiffCostFunction<InitRayCost> (tests/solver/init_costs_test.cc).
class InitRayCostAnalytic : public ceres::SizedCostFunction<3, 1, 3, 3> {
 public:
  explicit InitRayCostAnalytic(const InitRayCost& c) : c_(c) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const RayGeometry& g = c_.g;
    const double rho = x[0][0];
    if (!RayAngleResidual<double>(c_.R_f, c_.R_k, g.d_Bf, g.o_Bf, g.d_Bk, g.o_Bk, rho, x[1], x[2],
                                  g.weight, r)) {
      return false;
    }
    if (J == nullptr) return true;
    RayDepthPositionJacobians(c_.R_f, c_.R_k, g, rho, x[1], x[2], J);
    return true;
  }

 private:
  InitRayCost c_;
};

// Stage A, vision only: a free rotation correction per frame, R' = R
// Exp(phi). Blocks: rho (1), p_f (3), p_k (3), phi_f (3), phi_k (3).
struct InitRayRotCost {
  RayGeometry g;
  Eigen::Matrix3d R_f, R_k;
  template <typename T>
  bool operator()(const T* rho, const T* p_f, const T* p_k, const T* phi_f, const T* phi_k,
                  T* r) const {
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Matrix<T, 3, 3> Rf =
        R_f.cast<T>() * SO3<T>::exp(V(phi_f[0], phi_f[1], phi_f[2])).matrix();
    const Eigen::Matrix<T, 3, 3> Rk =
        R_k.cast<T>() * SO3<T>::exp(V(phi_k[0], phi_k[1], phi_k[2])).matrix();
    return RayAngleResidual<T>(Rf, Rk, g.d_Bf, g.o_Bf, g.d_Bk, g.o_Bk, rho[0], p_f, p_k, g.weight,
                               r);
  }
};

// InitRayRotCost with its Jacobian by hand (speed, issue 17: the autodiff
// version was ~80 % of the vision-only stage A, the init's vision-structure
// restart, on a 48-frame handheld). The residual is RayAngleResidual<double>
// at R_f' = R_f Exp(phi_f), R_k' = R_k Exp(phi_k), the same function autodiff
// differentiates. With the right perturbation R Exp(phi + e) ~ R Exp(phi)
// Exp(Jr(phi) e) (lie/so3.h), d(R' v)/dphi = -R' [v]_x Jr(phi); with m, b, u
// and A as in InitRayCostAnalytic (R' in place of R) and d_k = R_k' d_Bk:
//   dr/drho = A b,  dr/dp_f = rho A,  dr/dp_k = -rho A,
//   dr/dphi_f = -A R_f' [d_Bf + rho o_Bf]_x Jr(phi_f),
//   dr/dphi_k = (rho A R_k' [o_Bk]_x + weight [u]_x R_k' [d_Bk]_x) Jr(phi_k)
// (the last term from r = weight d_k x u: dr = -weight [u]_x dd_k).
// Tested against AutoDiffCostFunction<InitRayRotCost>
// (tests/solver/init_costs_test.cc).
class InitRayRotCostAnalytic : public ceres::SizedCostFunction<3, 1, 3, 3, 3, 3> {
 public:
  explicit InitRayRotCostAnalytic(const InitRayRotCost& c) : c_(c) {}
  bool Evaluate(double const* const* x, double* r, double** J) const override {
    const RayGeometry& g = c_.g;
    const double rho = x[0][0];
    const Eigen::Map<const Eigen::Vector3d> phi_f(x[3]), phi_k(x[4]);
    const Eigen::Matrix3d Rf = c_.R_f * SO3d::exp(phi_f).matrix();
    const Eigen::Matrix3d Rk = c_.R_k * SO3d::exp(phi_k).matrix();
    if (!RayAngleResidual<double>(Rf, Rk, g.d_Bf, g.o_Bf, g.d_Bk, g.o_Bk, rho, x[1], x[2], g.weight,
                                  r)) {
      return false;
    }
    if (J == nullptr) return true;
    const RayLinearisation l = RayDepthPositionJacobians(Rf, Rk, g, rho, x[1], x[2], J);
    const Eigen::Matrix3d& A = l.A;
    using RowMat3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    if (J[3]) {
      Eigen::Map<RowMat3> J_phif(J[3]);
      J_phif = -A * Rf * SO3d::hat(g.d_Bf + rho * g.o_Bf) * SO3d::rightJacobian(phi_f);
    }
    if (J[4]) {
      Eigen::Map<RowMat3> J_phik(J[4]);
      J_phik =
          (rho * A * Rk * SO3d::hat(g.o_Bk) + g.weight * SO3d::hat(l.u) * Rk * SO3d::hat(g.d_Bk)) *
          SO3d::rightJacobian(phi_k);
    }
    return true;
  }

 private:
  InitRayRotCost c_;
};

// Weak depth prior, in log depth so that it does not saturate as a point
// recedes (an inverse-depth prior is bounded as rho -> 0 and let the scale
// of the vision stage run away): r = ln(rho d0) / sigma_ln, sigma_ln = 1
// (a factor e either way of the default depth d0, m).
struct InitDepthPrior {
  double d0;
  template <typename T>
  bool operator()(const T* rho, T* r) const {
    r[0] = ceres::log(rho[0] * T(d0));
    return true;
  }
};

// IMU velocity / position rows (vi_init.h; Forster et al. 2017 eq. 33, the
// accelerometer bias to first order, gyro bias at the linearisation point).
// Blocks: p0, v0, p1, v1 (m, m/s, G), g (m/s^2, G), ba (m/s^2, body).
struct InitImuCost {
  Eigen::Matrix3d R_G_Bk;  // rotation of frame k (fixed)
  Eigen::Vector3d dv, dp;
  Eigen::Matrix3d dv_dba, dp_dba;
  double dt;
  Eigen::Matrix<double, 6, 6> sqrt_info;
  template <typename T>
  bool operator()(const T* p0, const T* v0, const T* p1, const T* v1, const T* g, const T* ba,
                  T* r) const {
    using V = Eigen::Matrix<T, 3, 1>;
    const Eigen::Map<const V> P0(p0), V0(v0), P1(p1), V1(v1), G(g), BA(ba);
    const Eigen::Matrix<T, 3, 3> Rt = R_G_Bk.transpose().cast<T>();
    const T dtt(dt);
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = Rt * (V1 - V0 - G * dtt) - (dv.cast<T>() + dv_dba.cast<T>() * BA);
    e.template tail<3>() =
        Rt * (P1 - P0 - V0 * dtt - T(0.5) * G * dtt * dtt) - (dp.cast<T>() + dp_dba.cast<T>() * BA);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = sqrt_info.cast<T>() * e;
    return true;
  }
};

// The inertial residual of window k, frame k's rotation R fixed, weighted by
// the window's (v, p) covariance; nullptr when that covariance cannot be
// inverted (the window is then left out). Blocks: p_k, v_k, p_k+1, v_k+1, g, b_a.
inline ceres::CostFunction* MakeInitImuCost(const Eigen::Matrix3d& R, const PreintegratedImu& m) {
  auto* c = new InitImuCost{
      R, m.dv, m.dp, m.dv_dba, m.dp_dba, m.dt_s, Eigen::Matrix<double, 6, 6>::Identity()};
  try {
    c->sqrt_info = SqrtInformation<6>(Eigen::Matrix<double, 6, 6>(m.cov.block<6, 6>(3, 3)));
  } catch (const std::exception&) {
    delete c;
    return nullptr;
  }
  return new ceres::AutoDiffCostFunction<InitImuCost, 6, 3, 3, 3, 3, 3, 3>(c);
}

// Stage B tie of a position to its (up-to-scale) vision value pv (m):
// r = (p - s pv) / sigma, linear in p and the scale s. Blocks: p (3), s (1).
struct InitScaleTieCost {
  Eigen::Vector3d pv;
  double inv_sigma;
  template <typename T>
  bool operator()(const T* p, const T* scale, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (p[i] - scale[0] * T(pv[i])) * T(inv_sigma);
    return true;
  }
};

// Weak prior on the stage-B scale: s = 1 +- 3 (the vision scale is set by
// the depth prior; the IMU rows override it whenever the motion shows it).
struct ScalePrior {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[0] - T(1)) / T(3);
    return true;
  }
};

// |g| = 9.80665 m/s^2, sigma 1e-3 m/s^2.
struct GravityNormCost {
  template <typename T>
  bool operator()(const T* g, T* r) const {
    r[0] = (ceres::sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]) - T(kGravity)) / T(1e-3);
    return true;
  }
};

// Zero-mean prior on an N-vector, one sigma per component.
template <int N>
struct VectorPrior {
  Eigen::Matrix<double, N, 1> inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) r[i] = x[i] * T(inv_sigma[i]);
    return true;
  }
};

}  // namespace pt

// Cost functions and the gauge manifold of the visual-inertial bundle
// adjustment (docs/solver.md; ../shared/DESIGN.md "State and residuals").
//
// Parameter blocks (flat layouts of lie/manifold.h):
//   T_W_B (7): [qx, qy, qz, qw, tx, ty, tz], pose of the body B in the world W
//              (p_W = T_W_B p_B), metres; pt::SE3Manifold (right perturbation),
//              or FirstPoseGaugeManifold for the first frame.
//   p_W   (3): a landmark in W, metres.
// The IMU residuals are imu/preintegration_factor.h's ImuPreintegrationCost
// and ImuBiasRandomWalkCost.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "ceres/autodiff_cost_function.h"
#include "ceres/autodiff_manifold.h"
#include "ceres/sized_cost_function.h"
#include "ceres/solver.h"
#include "lensmodel/camera.h"
#include "lie/se3.h"
#include "lie/so3.h"

namespace pt {

// Reprojection residual of one track observation, whitened by the track
// noise (pixels / sigma_px, 2 values, x then y):
//   p_C = T_C_B (T_W_B^-1 p_W),   r = (Project_k(p_C) - uv_measured) / sigma_px,
// where Project_k is the frame's own non-central CookeCamera (focus-dependent
// intrinsics and distortion, entrance-pupil shift S1 r^2 + S2 r^4; seed
// sections 13-17, ERRATA) and T_C_B = T_B_C(k)^-1 from the frame's pupil
// position and lens centre. The camera must outlive the cost function.
// Returns false (Ceres: evaluation failure) when the point does not project
// (behind the ray origin, outside the valid region).
struct ReprojectionResidual {
  ReprojectionResidual(const CookeCamera* camera, const SE3d& T_C_B, const Eigen::Vector2d& uv,
                       double sigma_px)
      : camera_(camera), T_C_B_(T_C_B), uv_(uv), inv_sigma_(1.0 / sigma_px) {}

  template <typename T>
  bool operator()(const T* T_W_B, const T* p_W, T* residual) const {
    using Vec3 = Eigen::Matrix<T, 3, 1>;
    const SE3<T> T_W_B_ = SE3<T>::FromData(T_W_B);
    const Vec3 p_B = T_W_B_.inverse() * Vec3(p_W[0], p_W[1], p_W[2]);
    const Vec3 p_C = T_C_B_.cast<T>() * p_B;
    T uv[2];
    if (!camera_->Project(p_C.data(), uv)) return false;
    residual[0] = (uv[0] - T(uv_.x())) * T(inv_sigma_);
    residual[1] = (uv[1] - T(uv_.y())) * T(inv_sigma_);
    return true;
  }

  static ceres::CostFunction* CreateAutoDiff(const CookeCamera* camera, const SE3d& T_C_B,
                                             const Eigen::Vector2d& uv, double sigma_px) {
    return new ceres::AutoDiffCostFunction<ReprojectionResidual, 2, 7, 3>(
        new ReprojectionResidual(camera, T_C_B, uv, sigma_px));
  }

  const CookeCamera* camera_;
  SE3d T_C_B_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

// The same residual with analytic Jacobians (the solver's default: about 3x
// faster than autodiff, which re-runs the projection's Newton step on Jets).
// With p_B = R^T (p_W - t), p_C = R_C_B p_B + t_C_B and J = d uv / d p_C
// (CookeCamera::Project, implicit-function theorem):
//   d r / d p_W              = J R_C_B R^T / sigma
//   d r / d upsilon          = -J R_C_B / sigma          (right perturbation
//   d r / d omega            =  J R_C_B [p_B]x / sigma    T_W_B exp([upsilon; omega]))
// The tangent Jacobian J_tan (2 x 6) is returned to Ceres as the ambient
// 2 x 7 Jacobian J_tan * MinusJacobian(T_W_B), so that Ceres' product with the
// SE3Manifold PlusJacobian gives back J_tan (MinusJacobian * PlusJacobian = I).
// Tested against ReprojectionResidual (autodiff) in tests/solver.
class ReprojectionCostAnalytic final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionCostAnalytic(const CookeCamera* camera, const SE3d& T_C_B, const Eigen::Vector2d& uv,
                           double sigma_px)
      : camera_(camera), T_C_B_(T_C_B), uv_(uv), inv_sigma_(1.0 / sigma_px) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  const CookeCamera* camera_;
  SE3d T_C_B_;
  Eigen::Vector2d uv_;
  double inv_sigma_;
};

// A landmark held fixed up to one similarity of the whole structure about a
// centre c (the densify stage of a keyframed solve, solver/keyframes.h: the
// keyframe solve's structure, rescaled and re-tilted by all frames' inertial
// data). x = [s, a, b] (scale, tilt about world x and y, rad):
//   p'(x) = c + s Exp([a, b, 0]) (p - c).
template <typename T>
Eigen::Matrix<T, 3, 1> SimilarityTransformPoint(const T* x, const Eigen::Vector3d& c,
                                                const Eigen::Vector3d& p) {
  const Eigen::Matrix<T, 3, 1> w(x[1], x[2], T(0));
  return c.cast<T>() + x[0] * (SO3<T>::exp(w) * (p - c).cast<T>());
}

// Autodiff twin (tests): ReprojectionResidual of p'(x). Blocks T_W_B (7), x (3).
struct ReprojectionSimilarityResidual {
  ReprojectionSimilarityResidual(const CookeCamera* camera, const SE3d& T_C_B,
                                 const Eigen::Vector2d& uv, double sigma_px,
                                 const Eigen::Vector3d& p_W, const Eigen::Vector3d& centre)
      : inner(camera, T_C_B, uv, sigma_px), p(p_W), c(centre) {}
  template <typename T>
  bool operator()(const T* T_W_B, const T* x, T* residual) const {
    const Eigen::Matrix<T, 3, 1> q = SimilarityTransformPoint(x, c, p);
    return inner(T_W_B, q.data(), residual);
  }
  ReprojectionResidual inner;
  Eigen::Vector3d p, c;
};

// The same with analytic Jacobians, by the chain rule through
// ReprojectionCostAnalytic's d r / d p_W (= G):
//   d r / d s      = G Exp(w) (p - c)
//   d r / d [a, b] = -G [s Exp(w) (p - c)]x Jl(w)[:, 0:2],   w = [a, b, 0]
// (d Exp(w) v / d w = -[Exp(w) v]x Jl(w), Jl the SO(3) left Jacobian).
// Tested against ReprojectionSimilarityResidual in tests/solver.
class ReprojectionSimilarityCost final : public ceres::SizedCostFunction<2, 7, 3> {
 public:
  ReprojectionSimilarityCost(const CookeCamera* camera, const SE3d& T_C_B,
                             const Eigen::Vector2d& uv, double sigma_px, const Eigen::Vector3d& p_W,
                             const Eigen::Vector3d& centre)
      : inner_(camera, T_C_B, uv, sigma_px), p_(p_W), c_(centre) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  ReprojectionCostAnalytic inner_;
  Eigen::Vector3d p_, c_;
};

// Gauge of an IMU-aided solve: the first frame's position and its yaw are
// fixed, nothing else. Chart around a fixed reference pose (R_ref, t_ref):
//   R(h) = Exp([h_x, h_y, 0]) R_ref,   t = t_ref,
// h in R^2 (rad): a rotation of the reference about a HORIZONTAL world axis
// (a pure "swing"; its twist about world z, the yaw, is exactly zero), so the
// first frame can tilt freely (roll and pitch against gravity) but neither
// turn about the vertical nor move.
//   Plus(x, d):  h(x) = xy of Log(R_x R_ref^T);  R' = Exp([h + d, 0]) R_ref.
//   Minus(y, x) = h(y) - h(x).
// Valid for |h| < pi (tilts of less than 180 degrees from the reference).
struct FirstPoseGaugeChart {
  FirstPoseGaugeChart() = default;
  FirstPoseGaugeChart(const Eigen::Quaterniond& q_ref, const Eigen::Vector3d& t_ref)
      : q_ref_(q_ref.normalized()), t_ref_(t_ref) {}

  template <typename T>
  void Swing(const T* x, T* h) const {
    const SO3<T> R = SO3<T>::FromData(x);
    const SO3<T> R_ref(q_ref_.cast<T>());
    const Eigen::Matrix<T, 3, 1> w = (R * R_ref.inverse()).log();
    h[0] = w[0];
    h[1] = w[1];
  }

  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    T h[2];
    Swing(x, h);
    const Eigen::Matrix<T, 3, 1> w(h[0] + delta[0], h[1] + delta[1], T(0));
    const SO3<T> R = SO3<T>::exp(w) * SO3<T>(q_ref_.cast<T>());
    for (int i = 0; i < 4; ++i) x_plus_delta[i] = R.data()[i];
    for (int i = 0; i < 3; ++i) x_plus_delta[4 + i] = T(t_ref_[i]);
    return true;
  }

  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    T hy[2], hx[2];
    Swing(y, hy);
    Swing(x, hx);
    y_minus_x[0] = hy[0] - hx[0];
    y_minus_x[1] = hy[1] - hx[1];
    return true;
  }

  Eigen::Quaterniond q_ref_ = Eigen::Quaterniond::Identity();
  Eigen::Vector3d t_ref_ = Eigen::Vector3d::Zero();
};

using FirstPoseGaugeManifold = ceres::AutoDiffManifold<FirstPoseGaugeChart, 7, 2>;

// Twist angle (rad) of rotation q about world z in its swing-twist
// decomposition q = swing * twist_z: 2 atan2(q_z, q_w). The gauge keeps the
// twist of R_W_B(first) R_ref^T at zero.
inline double TwistAboutZ(const Eigen::Quaterniond& q) { return 2.0 * std::atan2(q.z(), q.w()); }

// Weak prior on a 6-vector bias block [b_a; b_g]: r = (b - b0) / sigma,
// per-component sigma (m/s^2, rad/s). Keeps the biases of a short or
// unexciting shot at the documented MEMS-class magnitude.
struct BiasPriorResidual {
  BiasPriorResidual(const Eigen::Matrix<double, 6, 1>& b0, const Eigen::Matrix<double, 6, 1>& sigma)
      : b0_(b0), inv_sigma_(sigma.cwiseInverse()) {}
  template <typename T>
  bool operator()(const T* b, T* r) const {
    for (int i = 0; i < 6; ++i) r[i] = (b[i] - T(b0_[i])) * T(inv_sigma_[i]);
    return true;
  }
  Eigen::Matrix<double, 6, 1> b0_, inv_sigma_;
};

// Gauge of an IMU-aided bundle adjustment held by a prior instead of a
// manifold (solver/bundle_adjust.cc): the first pose keeps the full 6-dim
// SE3 tangent, so every pose block in the landmarks' rows has the same size
// and Ceres uses its fixed-size <2,3,6> Schur eliminator (issue 17: 2.3x
// faster per linear solve than the generic one the 2-dim FirstPoseGaugeChart
// forces). With (R, t) the first pose and (R_ref, t_ref) the reference:
//   r = [ twist_z(R R_ref^T) / sigma_rad ;  (t - t_ref) / sigma_m ]   (4)
//   twist_z(q) = 2 atan2(s q_z, s q_w),  s = sign(q_w)
// (the twist about world z of the swing-twist decomposition, TwistAboutZ, with
// q and -q the same rotation). The rest of the cost is invariant to a rotation
// about world z and a translation of the whole solution (the points are free,
// gravity is along z), so the prior only picks the gauge: it is zero at the
// start and its gradient along every other direction vanishes to first order;
// the solution is the gauge manifold's up to round-off (tests
// solver/residuals: SyntheticBa.ConvergesFromPerturbedStartWithGaugeHeld,
// Gauge.PriorMeasuresTwistAndTranslationOnly).
struct GaugePriorResidual {
  GaugePriorResidual(const Eigen::Quaterniond& q_ref, const Eigen::Vector3d& t_ref,
                     double sigma_rad, double sigma_m)
      : q_ref_(q_ref.normalized()),
        t_ref_(t_ref),
        inv_sigma_rad_(1.0 / sigma_rad),
        inv_sigma_m_(1.0 / sigma_m) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    using std::atan2;
    const SO3<T> R = SO3<T>::FromData(x);
    const SO3<T> R_ref(q_ref_.cast<T>());
    const Eigen::Quaternion<T> q = (R * R_ref.inverse()).unit_quaternion();
    const T s = q.w() < T(0) ? T(-1) : T(1);
    r[0] = T(2) * atan2(s * q.z(), s * q.w()) * T(inv_sigma_rad_);
    for (int i = 0; i < 3; ++i) r[1 + i] = (x[4 + i] - T(t_ref_[i])) * T(inv_sigma_m_);
    return true;
  }
  Eigen::Quaterniond q_ref_;
  Eigen::Vector3d t_ref_;
  double inv_sigma_rad_, inv_sigma_m_;
};

// Weak prior on a scalar block (the time offset td): r = (x - x0) * inv_sigma.
struct ScalarPriorResidual {
  double x0, inv_sigma;
  template <typename T>
  bool operator()(const T* x, T* r) const {
    r[0] = (x[0] - T(x0)) * T(inv_sigma);
    return true;
  }
};

// Scale anchor of a vision-only (--no-imu) solve: r = (|t_b - t_a| - s0) /
// sigma, t the translations of two T_W_B blocks (metres). Fixes the one
// remaining gauge freedom (scale) once the first pose is held constant.
struct DistancePriorResidual {
  DistancePriorResidual(double s0, double sigma) : s0_(s0), inv_sigma_(1.0 / sigma) {}
  template <typename T>
  bool operator()(const T* Ta, const T* Tb, T* r) const {
    const T dx = Tb[4] - Ta[4], dy = Tb[5] - Ta[5], dz = Tb[6] - Ta[6];
    r[0] = (ceres::sqrt(dx * dx + dy * dy + dz * dz + T(1e-18)) - T(s0_)) * T(inv_sigma_);
    return true;
  }
  double s0_, inv_sigma_;
};

// Prints a Ceres run's full report to stderr, prefixed by `stage`, when the
// environment variable PUPILTRACK_CERES_REPORT is set (profiling aid; see
// docs/solver.md "Speed").
void LogCeresSummary(const char* stage, const ceres::Solver::Summary& summary);

}  // namespace pt

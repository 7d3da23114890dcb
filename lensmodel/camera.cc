#include "lensmodel/camera.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "core/frames.h"

namespace pt {

namespace {

bool AllFinite(const LensParams& p) {
  const double v[] = {p.d_n, p.f_mm, p.cx_mm, p.cy_mm, p.K1,   p.K2,
                      p.K3,  p.P1,   p.P2,    p.S1_mm, p.S2_mm};
  for (double x : v) {
    if (!std::isfinite(x)) return false;
  }
  return true;
}

double RayAngle(const CameraRay& a, const CameraRay& b) {
  return std::atan2(a.direction_C.cross(b.direction_C).norm(), a.direction_C.dot(b.direction_C));
}

}  // namespace

CookeCamera::CookeCamera(int width, int height, double pixel_pitch_mm, double a_nom_mm,
                         const LensParams& params, double entrance_pupil_mm,
                         const CameraOptions& options)
    : width_(width),
      height_(height),
      pitch_mm_(pixel_pitch_mm),
      a_nom_mm_(a_nom_mm),
      params_(params),
      entrance_pupil_mm_(entrance_pupil_mm),
      options_(options) {
  if (width <= 0 || height <= 0) {
    throw std::invalid_argument("CookeCamera: image size must be positive, got " +
                                std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(pixel_pitch_mm > 0.0) || !std::isfinite(pixel_pitch_mm)) {
    throw std::invalid_argument("CookeCamera: pixel pitch must be > 0 mm");
  }
  if (!(a_nom_mm > 0.0) || !std::isfinite(a_nom_mm)) {
    throw std::invalid_argument("CookeCamera: a_nom must be > 0 mm");
  }
  if (!AllFinite(params) || !std::isfinite(entrance_pupil_mm)) {
    throw std::invalid_argument("CookeCamera: lens parameters must be finite");
  }
  if (!(params.f_mm > 0.0)) {
    throw std::invalid_argument("CookeCamera: f must be > 0 mm, got " +
                                std::to_string(params.f_mm));
  }
  if (!(options.max_radius_d > 0.0) || options.max_iterations < 1) {
    throw std::invalid_argument("CookeCamera: max_radius_d must be > 0, max_iterations >= 1");
  }
  if (!options_.pupil_shift) {
    params_.S1_mm = 0.0;
    params_.S2_mm = 0.0;
  }
  coeffs_.K1 = params_.K1;
  coeffs_.K2 = params_.K2;
  coeffs_.K3 = params_.K3;
  coeffs_.P1 = params_.P1;
  coeffs_.P2 = params_.P2;
  valid_radius_d_ = ValidRadius(coeffs_, options_.max_radius_d);
  d_to_px_ = 0.5 * a_nom_mm_ / pitch_mm_;
  centre_px_ = Eigen::Vector2d(0.5 * (width_ - 1) + params_.cx_mm / pitch_mm_,
                               0.5 * (height_ - 1) + params_.cy_mm / pitch_mm_);
  k_ = 2.0 * params_.f_mm / a_nom_mm_;
}

Eigen::Vector2d CookeCamera::PixelToD(const Eigen::Vector2d& uv) const {
  // X_mm = (u - (W-1)/2) pitch; x = (X_mm - cx) / (a_nom / 2).
  const double X_mm = (uv.x() - 0.5 * (width_ - 1)) * pitch_mm_;
  const double Y_mm = (uv.y() - 0.5 * (height_ - 1)) * pitch_mm_;
  const double half = 0.5 * a_nom_mm_;
  return Eigen::Vector2d((X_mm - params_.cx_mm) / half, (Y_mm - params_.cy_mm) / half);
}

Eigen::Vector2d CookeCamera::DToPixel(const Eigen::Vector2d& d) const {
  Eigen::Vector2d uv;
  DToPixel(d.data(), uv.data());
  return uv;
}

Eigen::Vector2d CookeCamera::Correct(const Eigen::Vector2d& d) const {
  Eigen::Vector2d u;
  CorrectDistortion(d.x(), d.y(), coeffs_, &u.x(), &u.y());
  return u;
}

bool CookeCamera::Distort(const Eigen::Vector2d& d_undistorted, Eigen::Vector2d* d_distorted,
                          const Eigen::Vector2d* d_start) const {
  InvertOptions io;
  io.max_iterations = options_.max_iterations;
  io.start = d_start;
  return InvertCorrection(d_undistorted, coeffs_, valid_radius_d_, d_distorted, io);
}

Eigen::Vector2d CookeCamera::UndistortPixel(const Eigen::Vector2d& uv) const {
  return DToPixel(Correct(PixelToD(uv)));
}

bool CookeCamera::DistortPixel(const Eigen::Vector2d& uv_undistorted, Eigen::Vector2d* uv_distorted,
                               const Eigen::Vector2d* uv_start) const {
  Eigen::Vector2d d, d_start;
  if (uv_start) d_start = PixelToD(*uv_start);
  const bool ok = Distort(PixelToD(uv_undistorted), &d, uv_start ? &d_start : nullptr);
  *uv_distorted = DToPixel(d);
  return ok;
}

double CookeCamera::PupilShiftAtDMm(const Eigen::Vector2d& d) const {
  return PupilShiftMm(d.squaredNorm(), params_.S1_mm, params_.S2_mm);
}

CameraRay CookeCamera::RayFromD(const Eigen::Vector2d& d) const {
  const Eigen::Vector2d u = Correct(d);
  const double half = 0.5 * a_nom_mm_;
  CameraRay ray;
  ray.origin_C = Eigen::Vector3d(0.0, 0.0, 1e-3 * PupilShiftAtDMm(d));
  ray.direction_C = Eigen::Vector3d(u.x() * half, u.y() * half, params_.f_mm).normalized();
  return ray;
}

CameraRay CookeCamera::RayFromPixel(const Eigen::Vector2d& uv) const {
  return RayFromD(PixelToD(uv));
}

bool CookeCamera::SolveProjection(const Eigen::Vector3d& p, Eigen::Vector2d* d_out,
                                  Eigen::Matrix2d* dG_dd) const {
  if (!(p.z() > 0.0) || !p.allFinite()) return false;
  const double S1 = params_.S1_mm * 1e-3, S2 = params_.S2_mm * 1e-3;  // metres
  const double r_cap2 = 4.0 * valid_radius_d_ * valid_radius_d_;
  Eigen::Vector2d d = k_ * p.head<2>() / p.z();  // pinhole guess (z0 = 0, no distortion)
  bool small_step = false;
  for (int it = 0; it <= options_.max_iterations; ++it) {
    Eigen::Vector2d c;
    const Eigen::Matrix2d Jc = CorrectDistortionJacobian(d, coeffs_, &c);
    const double r2 = d.squaredNorm();
    const double w = p.z() - r2 * (S1 + r2 * S2);
    if (!(w > 0.0)) return false;
    const double inv_w = 1.0 / w;
    // G = C(d) - k q / w;  dG/dd = Jc - (k / w^2) q grad(z0)^T,
    // grad(z0) = (2 S1 + 4 S2 r^2) d.
    const Eigen::Vector2d kq_w = k_ * inv_w * p.head<2>();
    const Eigen::Vector2d G = c - kq_w;
    const Eigen::Vector2d grad_z0 = (2.0 * S1 + 4.0 * S2 * r2) * d;
    const Eigen::Matrix2d J = Jc - (kq_w * inv_w) * grad_z0.transpose();
    if (small_step) {  // converged: d and J are consistent for the IFT
      if (!(r2 <= valid_radius_d_ * valid_radius_d_ * (1.0 + 1e-12)) || !(Jc.determinant() > 0.0))
        return false;
      *d_out = d;
      if (dG_dd) *dG_dd = J;
      return true;
    }
    if (it == options_.max_iterations) break;
    const double det = J.determinant();
    if (!(std::abs(det) > 0.0)) return false;
    const Eigen::Vector2d step((J(1, 1) * G.x() - J(0, 1) * G.y()) / det,
                               (-J(1, 0) * G.x() + J(0, 0) * G.y()) / det);
    d -= step;
    if (!(d.squaredNorm() <= r_cap2)) return false;
    small_step = step.norm() < 1e-12;
  }
  return false;
}

bool CookeCamera::Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv,
                          Eigen::Matrix<double, 2, 3>* J_uv_p, Eigen::Vector2d* d_out) const {
  Eigen::Vector2d d;
  Eigen::Matrix2d J;
  if (!SolveProjection(p_C, &d, J_uv_p ? &J : nullptr)) return false;
  *uv = DToPixel(d);
  if (d_out) *d_out = d;
  if (J_uv_p) {
    const double S1 = params_.S1_mm * 1e-3, S2 = params_.S2_mm * 1e-3;
    const double r2 = d.squaredNorm();
    const double inv_w = 1.0 / (p_C.z() - r2 * (S1 + r2 * S2));
    // dG/dp = [-k/w, 0, k px/w^2; 0, -k/w, k py/w^2].
    Eigen::Matrix<double, 2, 3> dG_dp;
    dG_dp << -k_ * inv_w, 0.0, k_ * p_C.x() * inv_w * inv_w, 0.0, -k_ * inv_w,
        k_ * p_C.y() * inv_w * inv_w;
    *J_uv_p = -d_to_px_ * (J.inverse() * dG_dp);
  }
  return true;
}

Eigen::Isometry3d CameraPoseInFocalPlane(double cx_mm, double cy_mm, double entrance_pupil_mm) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R_FP_C();
  T.translation() = 1e-3 * Eigen::Vector3d(cx_mm, -cy_mm, -entrance_pupil_mm);
  return T;
}

Eigen::Isometry3d CameraPoseInBody(double cx_mm, double cy_mm, double entrance_pupil_mm) {
  Eigen::Isometry3d T_FP_B = Eigen::Isometry3d::Identity();
  T_FP_B.linear() = R_FP_B();
  T_FP_B.translation() = t_FP_B();
  return T_FP_B.inverse() * CameraPoseInFocalPlane(cx_mm, cy_mm, entrance_pupil_mm);
}

Eigen::Isometry3d CookeCamera::T_FP_C() const {
  return CameraPoseInFocalPlane(params_.cx_mm, params_.cy_mm, entrance_pupil_mm_);
}

Eigen::Isometry3d CookeCamera::T_B_C() const {
  return CameraPoseInBody(params_.cx_mm, params_.cy_mm, entrance_pupil_mm_);
}

double CookeCamera::HorizontalFovRad() const {
  const double v = 0.5 * (height_ - 1);
  return RayAngle(RayFromPixel({-0.5, v}), RayFromPixel({width_ - 0.5, v}));
}

double CookeCamera::VerticalFovRad() const {
  const double u = 0.5 * (width_ - 1);
  return RayAngle(RayFromPixel({u, -0.5}), RayFromPixel({u, height_ - 0.5}));
}

double CookeCamera::DiagonalFovRad() const {
  return RayAngle(RayFromPixel({-0.5, -0.5}), RayFromPixel({width_ - 0.5, height_ - 0.5}));
}

}  // namespace pt

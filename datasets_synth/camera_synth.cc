#include "datasets_synth/camera_synth.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace pt::synth {

SynthCameraParams SynthCameraAtFocus(const SynthLens& lens, double focus_mm, int width, int height,
                                     double pixel_pitch_mm) {
  SynthCameraParams c;
  c.width = width;
  c.height = height;
  c.pixel_pitch_mm = pixel_pitch_mm;
  c.a_nom_mm = lens.a_nom_mm;
  c.f_mm = lens.Param(kF, focus_mm);
  c.cx_mm = lens.Param(kCx, focus_mm);
  c.cy_mm = lens.Param(kCy, focus_mm);
  c.K1 = lens.Param(kK1, focus_mm);
  c.K2 = lens.Param(kK2, focus_mm);
  c.K3 = lens.Param(kK3, focus_mm);
  c.P1 = lens.Param(kP1, focus_mm);
  c.P2 = lens.Param(kP2, focus_mm);
  c.S1_mm = lens.Param(kS1, focus_mm);
  c.S2_mm = lens.Param(kS2, focus_mm);
  return c;
}

SynthCamera::SynthCamera(const SynthCameraParams& params) : p_(params) {
  if (!(p_.width > 0 && p_.height > 0 && p_.pixel_pitch_mm > 0 && p_.a_nom_mm > 0 && p_.f_mm > 0)) {
    throw std::invalid_argument("SynthCamera: image size, pitch, a_nom and f must be > 0");
  }
  centre_u_ = (p_.width - 1) / 2.0;
  centre_v_ = (p_.height - 1) / 2.0;
}

Eigen::Vector2d SynthCamera::PixelToD(const Eigen::Vector2d& uv) const {
  const double half = p_.a_nom_mm / 2;
  return {((uv.x() - centre_u_) * p_.pixel_pitch_mm - p_.cx_mm) / half,
          ((uv.y() - centre_v_) * p_.pixel_pitch_mm - p_.cy_mm) / half};
}

Eigen::Vector2d SynthCamera::DToPixel(const Eigen::Vector2d& d) const {
  const double half = p_.a_nom_mm / 2;
  return {(d.x() * half + p_.cx_mm) / p_.pixel_pitch_mm + centre_u_,
          (d.y() * half + p_.cy_mm) / p_.pixel_pitch_mm + centre_v_};
}

void SynthCamera::PixelRay(double u, double v, Eigen::Vector3d* origin_C,
                           Eigen::Vector3d* dir_C) const {
  const Eigen::Vector2d d = PixelToD({u, v});
  double xu, yu;
  SynthCorrect(p_, d.x(), d.y(), &xu, &yu);
  const double half = p_.a_nom_mm / 2;
  *origin_C = Eigen::Vector3d(0, 0, SynthPupilShiftMm(p_, d.squaredNorm()) * 1e-3);
  *dir_C = Eigen::Vector3d(xu * half, yu * half, p_.f_mm).normalized();
}

bool SynthCamera::Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv) const {
  if (!(p_C.z() > 0) || !p_C.allFinite()) return false;
  using J = ceres::Jet<double, 2>;
  const double half = p_.a_nom_mm / 2;
  Eigen::Vector2d d(p_.f_mm * p_C.x() / p_C.z() / half, p_.f_mm * p_C.y() / p_C.z() / half);
  // G scales with f * depth (mm^2): converge on the relative size.
  const double scale = p_.f_mm * p_C.norm() * 1e3;
  bool converged = false;
  for (int it = 0; it < 50; ++it) {
    J dj[2] = {J(d.x(), 0), J(d.y(), 1)};
    J G[2];
    SynthProjectionResidual(p_, dj, p_C, G);
    Eigen::Matrix2d A;
    A << G[0].v[0], G[0].v[1], G[1].v[0], G[1].v[1];
    const Eigen::Vector2d g(G[0].a, G[1].a);
    if (g.norm() <= 1e-14 * scale) {
      converged = true;
      break;
    }
    const double det = A.determinant();
    if (!(std::abs(det) > 0)) return false;
    Eigen::Vector2d step = A.inverse() * g;
    // Cap the step: the correction is only one-to-one near the image circle.
    const double n = step.norm();
    if (n > 0.2) step *= 0.2 / n;
    d -= step;
    if (!(d.norm() < 2 * max_radius_d)) return false;
  }
  if (!converged) return false;
  if (d.norm() > max_radius_d) return false;
  // One-to-one: det of the correction's Jacobian at d positive.
  {
    J x(d.x(), 0), y(d.y(), 1), xu, yu;
    SynthCorrect(p_, x, y, &xu, &yu);
    if (!(xu.v[0] * yu.v[1] - xu.v[1] * yu.v[0] > 0)) return false;
    // In front of the ray origin.
    if (!(p_C.z() * 1e3 - SynthPupilShiftMm(p_, d.squaredNorm()) > 0)) return false;
  }
  *uv = DToPixel(d);
  return true;
}

bool SynthCamera::InImage(const Eigen::Vector2d& uv, double margin_px) const {
  return uv.x() >= margin_px && uv.x() <= p_.width - 1 - margin_px && uv.y() >= margin_px &&
         uv.y() <= p_.height - 1 - margin_px;
}

}  // namespace pt::synth

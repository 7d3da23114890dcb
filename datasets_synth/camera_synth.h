// The generator's own exact non-central camera (seed sections 13-17 with
// ERRATA), independent of lensmodel/ (DESIGN.md): tracks.csv and the
// rendered images are both made through it.
//
//   pixel (u, v) -> sensor mm: X = (u - (W-1)/2) pitch, Y = (v - (H-1)/2) pitch
//   sensor mm -> D (measured, distorted): x = (X - cx) / (a_nom/2), y = (Y - cy) / (a_nom/2)
//   correction (seed 15, ERRATA 1), r^2 = x^2 + y^2, k = 1 + K1 r^2 + K2 r^4 + K3 r^6:
//     x' = x k + P1 (r^2 + 2 x^2) + 2 P2 x y
//     y' = y k + 2 P1 x y + P2 (r^2 + 2 y^2)
//   ray in C (x right, y down, z forward; mm): origin o = (0, 0, S1 r^2 + S2 r^4)
//     (seed 16: r of the MEASURED point), direction q = (x' a_nom/2, y' a_nom/2, f).
//
// Projection of a point p_C (m): the measured D point d whose ray passes
// through p_C, i.e. the zero of (SynthProjectionResidual)
//   G(d) = (q_x (p_z - o_z) - q_z p_x,  q_y (p_z - o_z) - q_z p_y)   (mm^2)
// (the ray direction parallel to p - o; with q_z = f > 0 and p_z - o_z > 0
// it also lies in front). Newton on G with its Jacobian from ceres::Jet
// (autodiff, no hand-written derivative), from the pinhole guess
// d0 = (f p_x / p_z, f p_y / p_z) / (a_nom/2).
#pragma once

#include <ceres/jet.h>

#include <Eigen/Core>

#include "datasets_synth/lens_synth.h"
#include "lie/se3.h"

namespace pt::synth {

// One frame's camera: every parameter in its file units (mm).
struct SynthCameraParams {
  int width = 1920, height = 1080;
  double pixel_pitch_mm = 0.0165;
  double a_nom_mm = 45.4;
  double f_mm = 32, cx_mm = 0, cy_mm = 0;
  double K1 = 0, K2 = 0, K3 = 0, P1 = 0, P2 = 0;
  double S1_mm = 0, S2_mm = 0;
};

// The lens parameters of `lens` at `focus_mm` (d_n = S_min / focus).
SynthCameraParams SynthCameraAtFocus(const SynthLens& lens, double focus_mm, int width, int height,
                                     double pixel_pitch_mm);

// Seed 15 + ERRATA 1: measured (distorted) D point -> corrected D point.
template <class T>
void SynthCorrect(const SynthCameraParams& c, const T& x, const T& y, T* xu, T* yu) {
  const T r2 = x * x + y * y;
  const T k = T(1) + r2 * (T(c.K1) + r2 * (T(c.K2) + r2 * T(c.K3)));
  *xu = x * k + T(c.P1) * (r2 + T(2) * x * x) + T(2 * c.P2) * x * y;
  *yu = y * k + T(2 * c.P1) * x * y + T(c.P2) * (r2 + T(2) * y * y);
}

// Seed 16: pupil shift along C z (mm) for a measured D point of radius^2 r2.
template <class T>
T SynthPupilShiftMm(const SynthCameraParams& c, const T& r2) {
  return r2 * (T(c.S1_mm) + T(c.S2_mm) * r2);
}

// The projection residual G(d; p_C) above, mm^2; p_C in metres.
template <class T>
void SynthProjectionResidual(const SynthCameraParams& c, const T* d, const Eigen::Vector3d& p_C,
                             T* G) {
  T xu, yu;
  SynthCorrect(c, d[0], d[1], &xu, &yu);
  const T half(c.a_nom_mm / 2);
  const T qx = xu * half, qy = yu * half, qz(c.f_mm);
  const T oz = SynthPupilShiftMm(c, d[0] * d[0] + d[1] * d[1]);
  const T pz = T(p_C.z() * 1e3) - oz;
  G[0] = qx * pz - qz * T(p_C.x() * 1e3);
  G[1] = qy * pz - qz * T(p_C.y() * 1e3);
}

class SynthCamera {
 public:
  explicit SynthCamera(const SynthCameraParams& params);
  const SynthCameraParams& params() const { return p_; }

  Eigen::Vector2d PixelToD(const Eigen::Vector2d& uv) const;
  Eigen::Vector2d DToPixel(const Eigen::Vector2d& d) const;

  // The ray of a measured pixel in C, metres: origin and UNIT direction.
  void PixelRay(double u, double v, Eigen::Vector3d* origin_C, Eigen::Vector3d* dir_C) const;

  // Projects p_C (m) to the measured pixel. False when p_C is not in front of
  // its ray origin, Newton does not converge to |G| < 1e-10 mm^2 within 50
  // iterations, or the solution leaves the region where the correction is
  // one-to-one (|d| > max_radius_d, or det dC/dd <= 0).
  bool Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv) const;

  // Inside the image: u in [0, W-1], v in [0, H-1] (pixel centres).
  bool InImage(const Eigen::Vector2d& uv, double margin_px = 0) const;

  double max_radius_d = 1.3;

 private:
  SynthCameraParams p_;
  double centre_u_, centre_v_;
};

}  // namespace pt::synth

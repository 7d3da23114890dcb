// The per-frame Cooke camera: pixel <-> D mapping, distortion correction and
// its inverse, the non-central ray of a measured pixel, projection of a 3D
// point, and the camera pose in the body frame T_B_C.
//
// Seed sections 13-17 with ../shared/spec/ERRATA.md.
//
// Frames and units:
//   P (pixels): origin at the centre of the top-left pixel, x right, y down.
//   Sensor mm: (X_mm, Y_mm) relative to the PL mount centre = image centre
//     ((W-1)/2, (H-1)/2):  X_mm = (u - (W-1)/2) pitch,  Y_mm = (v - (H-1)/2) pitch.
//   D: x = (X_mm - cx) / (a_nom/2),  y = (Y_mm - cy) / (a_nom/2).
//   C: camera frame, origin at the (paraxial) entrance pupil, x right, y down,
//     z forward; metres.
//
// Ray of a measured (distorted) pixel (ERRATA): d = D(pixel), r = |d|,
// (x', y') = CorrectDistortion(d); direction (x' a_nom/2, y' a_nom/2, f) in C
// (mm, normalised on output); origin (0, 0, z), z = (S1 r^2 + S2 r^4) mm
// converted to metres. The camera is non-central.
//
// Projection of p_C (metres): the distorted d whose ray passes through p_C,
// i.e. the zero of the 2D residual
//   G(d, p) = C(d) - k (p_x, p_y) / (p_z - z0(d)),   k = 2 f / a_nom,
//   z0(d) = (S1 |d|^2 + S2 |d|^4) / 1000 m,
// solved by a capped Newton iteration (analytic dG/dd) from the pinhole
// guess d0 = k (p_x, p_y) / p_z. It fails (returns false) for p_z - z0 <= 0
// (behind the ray origin), no convergence, or |d| > valid_radius_d().
//
// T_B_C (ERRATA): T_B_C = T_B_FP T_FP_C with R_FP_C = diag(1, -1, -1) and the
// C origin in FP = (cx, -cy, -entrance_pupil) mm -> metres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lensmodel/distortion.h"
#include "lensmodel/lens_data.h"

namespace pt {

// Scalar part of a double or a ceres::Jet (anything with a member `a`).
inline double ScalarPart(double v) { return v; }
template <typename J>
double ScalarPart(const J& v) {
  return ScalarPart(v.a);
}

struct CameraOptions {
  // false: S1 = S2 = 0, a central camera (the solver's --no-pupil-shift).
  bool pupil_shift = true;
  // Cap on the valid radius in D units (see distortion.h).
  double max_radius_d = kDefaultMaxRadiusD;
  int max_iterations = 20;  // Newton cap for projection and for the inverse
};

// A ray in C: points origin_C + t direction_C (t >= 0), metres; unit direction.
struct CameraRay {
  Eigen::Vector3d origin_C;
  Eigen::Vector3d direction_C;
};

class CookeCamera {
 public:
  // Preconditions (throw std::invalid_argument): width, height > 0,
  // pixel_pitch_mm > 0, a_nom_mm > 0, params.f_mm > 0, all finite.
  CookeCamera(int width, int height, double pixel_pitch_mm, double a_nom_mm,
              const LensParams& params, double entrance_pupil_mm,
              const CameraOptions& options = CameraOptions());

  int width() const { return width_; }
  int height() const { return height_; }
  double pixel_pitch_mm() const { return pitch_mm_; }
  double a_nom_mm() const { return a_nom_mm_; }
  // The parameters in use (S1 = S2 = 0 here when options.pupil_shift is false).
  const LensParams& params() const { return params_; }
  const DistortionCoeffs& distortion() const { return coeffs_; }
  double entrance_pupil_mm() const { return entrance_pupil_mm_; }
  const CameraOptions& options() const { return options_; }
  double valid_radius_d() const { return valid_radius_d_; }
  // Principal distance in pixels, f / pitch.
  double f_px() const { return params_.f_mm / pitch_mm_; }
  // Lens centre (origin of D) in pixels.
  Eigen::Vector2d lens_centre_px() const { return DToPixel(Eigen::Vector2d::Zero()); }

  // Pixel frame <-> D (affine; no distortion involved).
  Eigen::Vector2d PixelToD(const Eigen::Vector2d& uv) const;
  Eigen::Vector2d DToPixel(const Eigen::Vector2d& d) const;
  template <typename T>
  void DToPixel(const T* d, T* uv) const {
    uv[0] = d[0] * T(d_to_px_) + T(centre_px_.x());
    uv[1] = d[1] * T(d_to_px_) + T(centre_px_.y());
  }

  // D distorted -> D undistorted (the seed's correction).
  Eigen::Vector2d Correct(const Eigen::Vector2d& d_distorted) const;
  // D undistorted -> D distorted (Newton inverse); false outside the valid region.
  // d_start: where Newton starts (a distorted D point, e.g. a neighbour's
  // solution); nullptr: the undistorted point.
  bool Distort(const Eigen::Vector2d& d_undistorted, Eigen::Vector2d* d_distorted,
               const Eigen::Vector2d* d_start = nullptr) const;

  // Pixel-level versions, for ST maps: the undistorted image is the pinhole
  // image with the same pixel grid, lens centre and principal distance, i.e.
  // the undistorted D point mapped through DToPixel.
  Eigen::Vector2d UndistortPixel(const Eigen::Vector2d& uv_distorted) const;
  // uv_start: a guess of the distorted pixel (e.g. the previous pixel's result).
  bool DistortPixel(const Eigen::Vector2d& uv_undistorted, Eigen::Vector2d* uv_distorted,
                    const Eigen::Vector2d* uv_start = nullptr) const;

  // Pupil shift z0 (mm, along C z) for a measured D point.
  double PupilShiftAtDMm(const Eigen::Vector2d& d_distorted) const;

  // The non-central ray of a measured pixel / measured D point.
  CameraRay RayFromPixel(const Eigen::Vector2d& uv) const;
  CameraRay RayFromD(const Eigen::Vector2d& d_distorted) const;

  // Projects p_C (metres) to the measured pixel. J_uv_p (optional): d uv / d p_C,
  // 2x3, pixels per metre (implicit-function theorem on G). d_distorted
  // (optional): the distorted D point. Returns false on failure (see top).
  bool Project(const Eigen::Vector3d& p_C, Eigen::Vector2d* uv,
               Eigen::Matrix<double, 2, 3>* J_uv_p = nullptr,
               Eigen::Vector2d* d_distorted = nullptr) const;

  // Templated projection for ceres autodiff (T = double or ceres::Jet). Solves
  // in double on the scalar parts, then applies one Newton correction in T,
  //   d(p) = d* - (dG/dd)^-1 G(d*, p),
  // whose derivative w.r.t. p is exactly the implicit-function-theorem
  // derivative -(dG/dd)^-1 dG/dp (d* held constant), so Jet derivatives with
  // respect to p_C (and to anything upstream of it, e.g. the pose) are exact.
  template <typename T>
  bool Project(const T* p_C, T* uv) const;

  // The 2D projection residual G(d, p) (see top); templated for the IFT step.
  template <typename T>
  void ProjectionResidual(const T* d, const T* p_C, T* G) const;

  // Solves G(d, p) = 0 in double; on success returns d and dG/dd at d.
  bool SolveProjection(const Eigen::Vector3d& p_C, Eigen::Vector2d* d,
                       Eigen::Matrix2d* dG_dd) const;

  // Pose of C in the body frame B (p_B = T_B_C p_C) and in FP, metres.
  Eigen::Isometry3d T_FP_C() const;
  Eigen::Isometry3d T_B_C() const;

  // Field of view, radians: angle between the rays of the pixels at the
  // image edges (pixel edges, u = -0.5 and u = W - 0.5) through the image
  // centre row (horizontal), centre column (vertical), and the two opposite
  // corners (-0.5, -0.5), (W-0.5, H-0.5) (diagonal).
  double HorizontalFovRad() const;
  double VerticalFovRad() const;
  double DiagonalFovRad() const;

 private:
  int width_, height_;
  double pitch_mm_, a_nom_mm_;
  LensParams params_;
  DistortionCoeffs coeffs_;
  double entrance_pupil_mm_;
  CameraOptions options_;
  double valid_radius_d_;
  double d_to_px_;             // (a_nom / 2) / pitch: pixels per D unit
  Eigen::Vector2d centre_px_;  // lens centre in pixels
  double k_;                   // 2 f / a_nom
};

// Pose of C in B from the fixed body offset (core/frames.h) and this frame's
// lens centre (mm) and entrance pupil (mm). Metres.
Eigen::Isometry3d CameraPoseInFocalPlane(double cx_mm, double cy_mm, double entrance_pupil_mm);
Eigen::Isometry3d CameraPoseInBody(double cx_mm, double cy_mm, double entrance_pupil_mm);

// ---------------------------------------------------------------------------
// Template definitions.

template <typename T>
void CookeCamera::ProjectionResidual(const T* d, const T* p_C, T* G) const {
  T xu, yu;
  CorrectDistortion(d[0], d[1], coeffs_, &xu, &yu);
  const T r2 = d[0] * d[0] + d[1] * d[1];
  const T z0_m = PupilShiftMm(r2, params_.S1_mm, params_.S2_mm) * T(1e-3);
  const T w = p_C[2] - z0_m;
  G[0] = xu - T(k_) * p_C[0] / w;
  G[1] = yu - T(k_) * p_C[1] / w;
}

template <typename T>
bool CookeCamera::Project(const T* p_C, T* uv) const {
  const Eigen::Vector3d p(ScalarPart(p_C[0]), ScalarPart(p_C[1]), ScalarPart(p_C[2]));
  Eigen::Vector2d d_star;
  Eigen::Matrix2d J;
  if (!SolveProjection(p, &d_star, &J)) return false;
  const Eigen::Matrix2d Ji = J.inverse();
  const T d_const[2] = {T(d_star.x()), T(d_star.y())};
  T G[2];
  ProjectionResidual(d_const, p_C, G);
  const T d[2] = {d_const[0] - (T(Ji(0, 0)) * G[0] + T(Ji(0, 1)) * G[1]),
                  d_const[1] - (T(Ji(1, 0)) * G[0] + T(Ji(1, 1)) * G[1])};
  DToPixel(d, uv);
  return true;
}

}  // namespace pt

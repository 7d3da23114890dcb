// Brown-Conrady distortion CORRECTION of the Cooke model and its inverse, and
// the entrance pupil off-axis shift. Seed sections 15-16 with
// ../shared/spec/ERRATA.md (error 1: y' uses y).
//
// All 2D points here are in diagonally normalised coordinates D: origin at
// the lens centre, x right, y down, unit = nominal image circle RADIUS
// (a_nom / 2), so the nominal image circle has diameter 2.
//
// Correction (measured = distorted (x, y) -> corrected = undistorted (x', y')):
//   r^2 = x^2 + y^2,  g = 1 + K1 r^2 + K2 r^4 + K3 r^6
//   x' = x g + P1 (r^2 + 2 x^2) + 2 P2 x y
//   y' = y g + 2 P1 x y + P2 (r^2 + 2 y^2)
// The inverse (undistorted -> distorted, needed for projection) has no closed
// form: InvertCorrection() runs a capped Newton iteration on the analytic
// Jacobian below (tested against ceres::Jet autodiff of CorrectDistortion).
//
// Valid region: the disc |d| <= ValidRadius(), d the DISTORTED point, where
// the correction is a diffeomorphism close to the identity: the smallest of
// (a) the cap passed in (default kDefaultMaxRadiusD = 1.5, i.e. 1.5 x the
// nominal image circle radius; a 16:9 sensor inside the circle has its
// corners near 0.8) and (b) the first radius where the Jacobian determinant
// of the correction falls to kMinJacobianDet, sampled on a polar grid
// (kValidRadiusAngles angles x kValidRadiusStep radial steps, then bisected).
// Inside it the radial map r g(r) is monotone and Newton is well posed.
//
// Pupil shift (seed 16): z = S1 r^2 + S2 r^4 (mm), r = |d| of the MEASURED
// (distorted) point: the ray origin moves to (0, 0, z) in C.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>

namespace pt {

// The five distortion coefficients of one frame (dimensionless, D units).
struct DistortionCoeffs {
  double K1 = 0, K2 = 0, K3 = 0;  // radial
  double P1 = 0, P2 = 0;          // decentering (seed naming; OpenCV p2 = P1, p1 = P2)
};

constexpr double kDefaultMaxRadiusD = 1.5;
constexpr double kMinJacobianDet = 0.05;
constexpr int kValidRadiusAngles = 32;
constexpr double kValidRadiusStep = 0.01;

// Seed 15 (ERRATA 1): the correction distorted (x, y) -> undistorted
// (xu, yu), D units. One templated function for double and ceres::Jet.
template <typename T>
void CorrectDistortion(const T& x, const T& y, const DistortionCoeffs& k, T* xu, T* yu) {
  const T x2 = x * x, y2 = y * y, xy = x * y;
  const T r2 = x2 + y2;
  const T g = T(1.0) + r2 * (T(k.K1) + r2 * (T(k.K2) + r2 * T(k.K3)));
  *xu = x * g + T(k.P1) * (r2 + T(2.0) * x2) + T(2.0 * k.P2) * xy;
  *yu = y * g + T(2.0 * k.P1) * xy + T(k.P2) * (r2 + T(2.0) * y2);
}

// Analytic Jacobian d(xu, yu) / d(x, y) of CorrectDistortion (row-major 2x2:
// row = output xu/yu, column = input x/y), with the corrected point.
inline Eigen::Matrix2d CorrectDistortionJacobian(const Eigen::Vector2d& d,
                                                 const DistortionCoeffs& k,
                                                 Eigen::Vector2d* corrected = nullptr) {
  const double x = d.x(), y = d.y();
  const double r2 = x * x + y * y;
  const double g = 1.0 + r2 * (k.K1 + r2 * (k.K2 + r2 * k.K3));
  const double dg_dr2 = k.K1 + r2 * (2.0 * k.K2 + r2 * 3.0 * k.K3);
  if (corrected) {
    corrected->x() = x * g + k.P1 * (r2 + 2.0 * x * x) + 2.0 * k.P2 * x * y;
    corrected->y() = y * g + 2.0 * k.P1 * x * y + k.P2 * (r2 + 2.0 * y * y);
  }
  Eigen::Matrix2d J;
  // dg/dx = dg_dr2 * 2x; d(r^2)/dx = 2x.
  J(0, 0) = g + 2.0 * x * x * dg_dr2 + 6.0 * k.P1 * x + 2.0 * k.P2 * y;
  J(0, 1) = 2.0 * x * y * dg_dr2 + 2.0 * k.P1 * y + 2.0 * k.P2 * x;
  J(1, 0) = 2.0 * x * y * dg_dr2 + 2.0 * k.P1 * y + 2.0 * k.P2 * x;
  J(1, 1) = g + 2.0 * y * y * dg_dr2 + 2.0 * k.P1 * x + 6.0 * k.P2 * y;
  return J;
}

// Seed 16: pupil shift z = S1 r^2 + S2 r^4 in mm, r^2 of the measured point.
template <typename T>
T PupilShiftMm(const T& r2, double S1_mm, double S2_mm) {
  return r2 * (T(S1_mm) + r2 * T(S2_mm));
}

// Valid radius (D units) of the correction with coefficients k, capped at
// `cap` (see the header comment).
double ValidRadius(const DistortionCoeffs& k, double cap = kDefaultMaxRadiusD);

struct InvertOptions {
  int max_iterations = 20;
  // Newton stops once |step| (D units) falls below this: convergence is
  // quadratic, so the error left after that step is rounding only.
  double step_tolerance = 1e-12;
  // Where Newton starts (a distorted D point), e.g. the solution at a
  // neighbouring pixel; nullptr: the undistorted point itself.
  const Eigen::Vector2d* start = nullptr;
};

// Inverse of the correction: finds the distorted d with
// CorrectDistortion(d) = undistorted, by Newton from d0 = undistorted
// (or options.start).
// Returns false (leaving *distorted at the last iterate) when it does not
// converge within max_iterations, when an iterate goes beyond 2 x
// valid_radius (divergence), when the solution lies outside
// |d| <= valid_radius (with a relative slack of 5e-13 for rounding), or when the Jacobian
// determinant there is not positive.
bool InvertCorrection(const Eigen::Vector2d& undistorted, const DistortionCoeffs& k,
                      double valid_radius, Eigen::Vector2d* distorted,
                      const InvertOptions& options = InvertOptions());

}  // namespace pt
